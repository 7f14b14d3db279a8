"""``QGC WPL 110`` text files (MAVProxy ``wp load``/``wp save``, Mission Planner).

One item per line, tab separated: seq, current, frame, command, param1..4, x (lat deg or
metres), y, z, autocontinue. PX4 semantics: line 0 is the first item flown, which is how
MAVProxy uploads it. A Mission Planner style *home line* (seq 0, current 1, frame GLOBAL,
NAV_WAYPOINT, followed by more lines) is recognised and dropped, with a note.

Writing: lat/lon are written with 8 decimals as (x ± 0.3)/1e7, so that both readers get the
exact integer back — ours rounds, MAVProxy truncates (``int(deg·1e7)``). No home line is
written (MAVProxy would fly it). NaN params are written as ``nan``; ``current`` is written 0 (clients set it).
"""

from __future__ import annotations

from pathlib import Path

from mission.formats.common import MissionFile, MissionFormatError, checked_item, renumber
from mission.mavlink_items import GLOBAL_FRAMES, Cmd, Frame, MissionItem

HEADER = "QGC WPL 110"


def _is_home_line(cols: list[str]) -> bool:
    try:
        return int(cols[0]) == 0 and int(cols[1]) == 1 and int(cols[2]) == Frame.GLOBAL and int(cols[3]) == Cmd.NAV_WAYPOINT
    except ValueError:
        return False


def loads(text: str, source: str | None = None) -> MissionFile:
    lines = text.splitlines()
    if not lines or not lines[0].strip().startswith("QGC WPL"):
        raise MissionFormatError(f"first line must be '{HEADER}'", source=source, line=1)
    if lines[0].split()[-1] != "110":
        raise MissionFormatError(f"unsupported WPL version {lines[0].split()[-1]!r} (need 110)", source=source, line=1)
    rows = [(n + 1, ln.split()) for n, ln in enumerate(lines) if n > 0 and ln.strip() and not ln.lstrip().startswith("#")]
    notes = []
    if len(rows) > 1 and len(rows[0][1]) == 12 and _is_home_line(rows[0][1]):
        notes.append(f"line {rows[0][0]}: home line (seq 0, current 1, frame GLOBAL) dropped; the mission starts at line {rows[1][0]}")
        rows = rows[1:]
    items = []
    for k, (lineno, cols) in enumerate(rows):
        if len(cols) != 12:
            raise MissionFormatError(f"expected 12 tab-separated fields, got {len(cols)}", source=source, line=lineno)
        try:
            ints = [int(cols[i]) for i in (0, 1, 2, 3, 11)]
        except ValueError:
            raise MissionFormatError("seq, current, frame, command and autocontinue must be integers",
                                     source=source, line=lineno) from None
        try:
            floats = [float(c) for c in cols[4:11]]
        except ValueError as exc:
            raise MissionFormatError(f"bad number: {exc}", source=source, line=lineno) from None
        fields = dict(seq=k, frame=ints[2], command=ints[3], current=0, autocontinue=ints[4],
                      param1=floats[0], param2=floats[1], param3=floats[2], param4=floats[3],
                      x=floats[4], y=floats[5], z=floats[6], mission_type=0)
        items.append(checked_item(fields, int_encoded=False, source=source, line=lineno, key_path=None))
    return MissionFile(items=renumber(items), notes=tuple(notes))


def _f(v: float | None) -> str:
    return "nan" if v is None else repr(float(v))


def _coord(item: MissionItem, v: int) -> str:
    if item.frame in GLOBAL_FRAMES:
        if v == 0:
            return "0"
        nudged = (v + (0.3 if v >= 0 else -0.3)) / 1e7
        return f"{nudged:.8f}"
    if item.frame == Frame.LOCAL_NED:
        return repr(v / 1e4)
    return repr(float(v))


def dumps(mission: MissionFile) -> str:
    out = [HEADER]
    for k, it in enumerate(mission.items):
        # current is written 0: a reader must not take line 0 for a Mission Planner home line
        cols = [str(k), "0", str(it.frame), str(it.command),
                _f(it.param1), _f(it.param2), _f(it.param3), _f(it.param4),
                _coord(it, it.x), _coord(it, it.y), _f(it.z), str(it.autocontinue)]
        out.append("\t".join(cols))
    return "\n".join(out) + "\n"


def save(path: str | Path, mission: MissionFile) -> None:
    Path(path).write_text(dumps(mission))
