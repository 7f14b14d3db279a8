"""State directory: atomic writes, round trips, and corrupt files → warning + defaults."""

from __future__ import annotations

import json
import math

from mission.mavlink_items import item_from_wire
from quadsitl.params import ParamTable
from quadsitl.runtime.persistence import MISSION_FILE, PARAMS_FILE, StateStore


def _items():
    return tuple(
        item_from_wire(seq=i, frame=6, command=16, param1=0.0, param2=1.0, param3=0.0, param4=math.nan,
                       x=473977420 + 100 * i, y=85455940, z=10.0 + i, int_encoded=True)
        for i in range(3)
    )


def test_params_and_mission_round_trip_atomically(tmp_path):
    store = StateStore(tmp_path)
    t = ParamTable()
    t.set("MIS_TAKEOFF_ALT", 7.5)
    t.set("QS_CTRL", 2)
    store.save_params(t)
    store.save_mission(_items())
    assert sorted(p.name for p in tmp_path.iterdir()) == [MISSION_FILE, PARAMS_FILE]  # no temp files left
    t2 = ParamTable()
    assert store.load_params(t2) == []
    assert t2.get("MIS_TAKEOFF_ALT") == 7.5 and t2.get_int("QS_CTRL") == 2
    items, warnings = store.load_mission()
    assert warnings == [] and items == _items()


def test_corrupt_files_give_warnings_and_defaults(tmp_path):
    (tmp_path / PARAMS_FILE).write_text("{ not json")
    (tmp_path / MISSION_FILE).write_text(json.dumps({"format": 1, "items": [{"seq": 0, "frame": 6, "command": 31999}]}))
    store = StateStore(tmp_path)
    t = ParamTable()
    w = store.load_params(t)
    assert len(w) == 1 and PARAMS_FILE in w[0] and "defaults" in w[0]
    assert t.to_mapping() == ParamTable().to_mapping()
    items, w = store.load_mission()
    assert items == () and len(w) == 1 and MISSION_FILE in w[0]


def test_bad_values_are_skipped_one_by_one(tmp_path):
    (tmp_path / PARAMS_FILE).write_text(json.dumps({"format": 1, "params": {
        "MIS_TAKEOFF_ALT": 1e9, "NO_SUCH": 1.0, "RTL_RETURN_ALT": 42.0, "QS_CTRL": 1.5}}))
    t = ParamTable()
    w = StateStore(tmp_path).load_params(t)
    assert len(w) == 3
    assert t.get("RTL_RETURN_ALT") == 42.0
    assert t.get("MIS_TAKEOFF_ALT") == ParamTable().get("MIS_TAKEOFF_ALT")


def test_durable_writer_coalesces_and_reports_versions(tmp_path):
    import threading

    from quadsitl.runtime.persistence import DurableWriter, StateStore

    store = StateStore(tmp_path)
    woken = threading.Event()
    w = DurableWriter(min_interval_s=0.2, on_done=woken.set)
    try:
        for v in range(1, 51):  # a flood of changes: the newest snapshot wins
            values = {"MPC_XY_CRUISE": float(v)}
            w.submit("params", v, lambda values=values: store.save_params(values))
        assert woken.wait(5.0)
        done = []
        for _ in range(50):
            done += w.completed()
            if done and done[-1][1] == 50:
                break
            woken.clear()
            woken.wait(1.0)
        assert done[-1] == ("params", 50, None) and len(done) <= 3 and w.writes == len(done)
        import json

        assert json.loads((tmp_path / "params.json").read_text())["params"] == {"MPC_XY_CRUISE": 50.0}

        def fail():
            raise OSError("disk full")

        w.submit("mission", 1, fail)
        w.close()
        assert ("mission", 1, "OSError: disk full") in w.completed()  # reported, the writer survived
    finally:
        w.close()
