"""Mission files: every format round-trips every field; bad files name what is wrong."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mission.formats import MissionFile, MissionFormatError, load_mission, qgc_plan, qgc_wpl, save_mission, yaml_format
from mission.formats.common import renumber
from mission.geo import GeoPoint
from mission.mavlink_items import Cmd, Frame, MissionItem

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"
HOME = GeoPoint(lat_deg=47.3977418, lon_deg=8.5455939, alt_amsl_m=488.0)


def every_kind_of_item() -> tuple[MissionItem, ...]:
    """One of each command, in each frame kind, with unset params, zeros, odd lat/lon digits."""
    it = [
        MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=5.25),
        MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_WAYPOINT, param1=0.5, param2=1.0,
                    param3=0.0, x=473977419, y=85455941, z=5.0),
        MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT, command=Cmd.NAV_WAYPOINT, param4=-135.5,
                    x=-338765432, y=1512345678, z=7.5),  # non-INT frame kept as written
        MissionItem(seq=0, frame=Frame.GLOBAL_INT, command=Cmd.NAV_LOITER_TIME, param1=10.0, param2=0.0, param3=0.0,
                    param4=0.0, x=473977000, y=85456000, z=500.125),
        MissionItem(seq=0, frame=Frame.GLOBAL, command=Cmd.NAV_SPLINE_WAYPOINT, x=473977001, y=-85456001, z=495.0),
        MissionItem(seq=0, frame=Frame.LOCAL_NED, command=Cmd.NAV_WAYPOINT, param1=2.0, x=123456, y=-78901, z=-4.5,
                    autocontinue=0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.DO_CHANGE_SPEED, param1=1.0, param2=3.5, param3=-1.0, param4=0.0),
        MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.DO_CHANGE_SPEED, param1=2.0, param2=1.5),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.CONDITION_YAW, param1=45.0, param2=20.0, param3=-1.0, param4=1.0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.NAV_DELAY, param1=3.0, param2=-1.0, param3=-1.0, param4=-1.0),
        MissionItem(seq=0, frame=Frame.LOCAL_NED, command=Cmd.USER_1_PATH_CIRCLE, param1=4.0, param2=-1.0, param3=2.5,
                    param4=30.0, x=50000, y=0, z=-3.0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.USER_2_SPEED_PROFILE, param1=-1.0, param2=20.0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.USER_3_YAW_PROFILE, param1=2.0, param2=0.0,
                    param3=57.29577951308232, param4=1.0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.USER_4_CONTROLLER, param1=2.0),
        MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_LAND, param4=90.0, x=473977500, y=85455500, z=0.0),
        MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.NAV_RETURN_TO_LAUNCH),
    ]
    return renumber(it)


@pytest.mark.parametrize("ext", [".yaml", ".plan", ".waypoints", ".txt"])
def test_every_field_round_trips(tmp_path, ext):
    mission = MissionFile(items=every_kind_of_item(), home=HOME if ext in (".yaml", ".plan") else None)
    path = tmp_path / f"m{ext}"
    save_mission(path, mission)
    back = load_mission(path)
    assert back.items == mission.items
    assert back.home == mission.home


@pytest.mark.parametrize(("a", "b"), [(".yaml", ".plan"), (".plan", ".waypoints"), (".waypoints", ".yaml")])
def test_conversion_chains_are_lossless(tmp_path, a, b):
    mission = MissionFile(items=every_kind_of_item())
    save_mission(tmp_path / f"1{a}", mission)
    save_mission(tmp_path / f"2{b}", load_mission(tmp_path / f"1{a}"))
    assert load_mission(tmp_path / f"2{b}").items == mission.items


def test_wpl_coordinates_survive_mavproxys_truncation(tmp_path):
    # MAVProxy's wp load sends int(deg * 1e7) (truncation): the written digits must give x back.
    mission = MissionFile(items=every_kind_of_item())
    text = qgc_wpl.dumps(mission)
    for line, item in zip(text.splitlines()[1:], mission.items):
        cols = line.split("\t")
        if item.frame in (0, 3, 5, 6):
            assert int(float(cols[8]) * 1e7) == item.x and int(float(cols[9]) * 1e7) == item.y


def test_wpl_home_line_is_dropped_with_a_note():
    text = ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3977418\t8.5455939\t488.0\t1\n"
            "1\t0\t3\t16\t0\t0\t0\t0\t47.3978\t8.5456\t10.0\t1\n")
    m = qgc_wpl.loads(text)
    assert len(m.items) == 1 and m.items[0].seq == 0 and m.items[0].x == 473978000
    assert "home line" in m.notes[0]


def test_plan_file_has_qgc_structure():
    data = json.loads(qgc_plan.dumps(MissionFile(items=every_kind_of_item(), home=HOME)))
    assert data["fileType"] == "Plan" and data["mission"]["version"] == 2
    first = data["mission"]["items"][1]
    assert first["type"] == "SimpleItem" and first["params"][4] == pytest.approx(47.3977419)
    assert data["mission"]["items"][0]["params"][0] is None  # NaN ↔ null
    assert data["mission"]["plannedHomePosition"] == [HOME.lat_deg, HOME.lon_deg, HOME.alt_amsl_m]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("items:\n  - takeoff: {alt_m: 5}\n  - waypoint: {ned_m: [1, 2], alt_m: 3, hold_s: -1}\n",
         ":3: items[1].waypoint: NAV_WAYPOINT: param1 (hold s) must be ≥ 0"),
        ("items:\n  - takeoff: {alt_m: 5}\n  - wayp: {ned_m: [1, 2]}\n", ":3: items[1].wayp: unknown item"),
        ("items:\n  - waypoint:\n      ned_m: [1, 2]\n      alt_m: 3\n      hold: 2\n", ":5: items[0].waypoint.hold: unknown key"),
        ("items:\n  - waypoint: {ned_m: [1], alt_m: 3}\n", "items[0].waypoint.ned_m: must be [north_m, east_m]"),
        ("items:\n  - waypoint: {ned_m: [1, 2]}\n", "altitude is required"),
        ("items:\n  - waypoint: {lat_deg: 95, lon_deg: 8, alt_m: 3}\n", "items[0].waypoint.lat_deg: must be in [-90, 90]"),
        ("items:\n  - waypoint: {lat_deg: 47, alt_m: 3}\n", "items[0].waypoint.lon_deg: is required"),
        ("items:\n  - speed: {kind: warp, m_s: 3}\n", "items[0].speed.kind: must be one of air, ground, climb, descent"),
        ("items:\n  - waypoint: {ned_m: [1, two], alt_m: 3}\n", "items[0].waypoint.ned_m[1]: must be a finite number"),
        ("items:\n  - takeoff: {alt_m: 5\n", "YAML syntax error"),
        ("item: []\n", "item: unknown key"),
        ("home: {lat_deg: 100, lon_deg: 0}\nitems: []\n", "home: lat_deg must be in"),
    ],
)
def test_bad_yaml_names_line_key_path_and_reason(text, words):
    with pytest.raises(MissionFormatError) as err:
        yaml_format.loads(text, "m.yaml")
    assert words in str(err.value)


@pytest.mark.parametrize(
    ("doc", "words"),
    [
        ({"fileType": "Geofence"}, "fileType"),
        ({"fileType": "Plan", "mission": {"items": [{"type": "ComplexItem"}]}}, "mission.items[0].type"),
        ({"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, "frame": 3,
                                                      "params": [0, 0, 0, None, 47.0, 8.0]}]}}, "7 numbers"),
        ({"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, "frame": 3,
                                                      "params": [0, 0, 0, None, None, 8.0, 10]}]}},
         "mission.items[0]: latitude must be finite, got nan (INVALID_PARAM5_X)"),
        ({"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 84, "frame": 3,
                                                      "params": [0, 0, 0, None, 47.0, 8.0, 10]}]}},
         "mission.items[0]: unsupported command 84 (UNSUPPORTED)"),
    ],
)
def test_bad_plan_names_the_item(doc, words):
    with pytest.raises(MissionFormatError) as err:
        qgc_plan.loads(json.dumps(doc), "m.plan")
    assert words in str(err.value)


def test_bad_wpl_names_the_line():
    text = "QGC WPL 110\n0\t0\t3\t16\t0\t0\t0\t0\t47.0\t8.0\t10.0\t1\n1\t0\t3\t16\t0\t0\t0\n"
    with pytest.raises(MissionFormatError, match=r"m.waypoints:3: expected 12"):
        qgc_wpl.loads(text, "m.waypoints")
    with pytest.raises(MissionFormatError, match=r":1: first line"):
        qgc_wpl.loads("hello\n", "m.waypoints")
    with pytest.raises(MissionFormatError, match=r":2: .*frame 10"):
        qgc_wpl.loads("QGC WPL 110\n0\t0\t10\t16\t0\t0\t0\t0\t47.0\t8.0\t10.0\t1\n", "m.waypoints")


def test_unknown_extension_is_refused(tmp_path):
    with pytest.raises(MissionFormatError, match=r"extension '\.kml'"):
        load_mission(tmp_path / "m.kml")


def test_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(MissionFormatError, match="cannot read"):
        load_mission(tmp_path / "absent.yaml")
