"""Mission item validation: the precise MAV_MISSION_RESULT for each kind of bad item."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mav

from mission.mavlink_items import COMMANDS, Cmd, Frame, MissionItem, MissionItemError, MissionResult, item_from_wire, item_to_wire

NAN = math.nan


def wire(**over):
    base = dict(
        seq=0, frame=6, command=16, current=1, autocontinue=1,
        param1=0.5, param2=1.0, param3=0.0, param4=NAN,
        x=473977418, y=85455939, z=10.0, mission_type=0,
    )
    base.update(over)
    return base


def test_enum_values_match_the_mavlink_dialect():
    for r in MissionResult:
        assert getattr(mav, f"MAV_MISSION_{r.name}") == r.value
    for f in Frame:
        assert getattr(mav, f"MAV_FRAME_{f.name}") == f.value
    for c in Cmd:
        std = c.name if not c.name.startswith("USER_") else "_".join(c.name.split("_")[:2])
        assert getattr(mav, f"MAV_CMD_{std}") == c.value


def test_mavsdk_style_waypoint_round_trips_through_the_wire_form():
    item = item_from_wire(**wire(), int_encoded=True)
    assert item.param4 is None and item.param1 == 0.5 and item.current == 1
    back = item_to_wire(item)
    assert math.isnan(back["param4"])
    again = item_from_wire(**back, int_encoded=True)
    assert again == item


def test_float_encoded_mission_item_is_converted_to_int_form():
    item = item_from_wire(**wire(frame=3, x=47.3977418, y=8.5455939), int_encoded=False)
    assert item.x == 473977418 and item.y == 85455939 and item.frame == 3
    local = item_from_wire(**wire(frame=1, x=12.3456, y=-7.5, z=-5.0), int_encoded=False)
    assert local.x == 123456 and local.y == -75000 and local.local_ned_m == (12.3456, -7.5, -5.0)


def test_non_int_frame_inside_item_int_is_accepted_as_mavproxy_sends_it():
    item = item_from_wire(**wire(frame=3), int_encoded=True)
    assert item.frame == 3 and item.lat_deg == pytest.approx(47.3977418)


@pytest.mark.parametrize(
    ("over", "int_encoded", "result", "words"),
    [
        (dict(command=31014), True, MissionResult.UNSUPPORTED, "unsupported command 31014"),
        (dict(command=17), True, MissionResult.UNSUPPORTED, "unsupported"),
        (dict(frame=10), True, MissionResult.UNSUPPORTED_FRAME, "frame 10"),
        (dict(frame=4), True, MissionResult.UNSUPPORTED_FRAME, "frame 4"),
        (dict(frame=2), True, MissionResult.UNSUPPORTED_FRAME, "NAV_WAYPOINT"),
        (dict(frame=3, x=NAN), False, MissionResult.INVALID_PARAM5_X, "latitude"),
        (dict(x=950_000_000), True, MissionResult.INVALID_PARAM5_X, "latitude"),
        (dict(frame=3, x=47.4, y=NAN), False, MissionResult.INVALID_PARAM6_Y, "longitude"),
        (dict(y=-1_900_000_000), True, MissionResult.INVALID_PARAM6_Y, "longitude"),
        (dict(x=0, y=0), True, MissionResult.INVALID_PARAM5_X, "(0, 0)"),
        (dict(z=NAN), True, MissionResult.INVALID_PARAM7, "altitude"),
        (dict(z=1e6), True, MissionResult.INVALID_PARAM7, "out of range"),
        (dict(param1=-1.0), True, MissionResult.INVALID_PARAM1, "param1"),
        (dict(param2=-3.0), True, MissionResult.INVALID_PARAM2, "acceptance radius"),
        (dict(param1=math.inf), True, MissionResult.INVALID_PARAM1, "finite"),
        (dict(command=19, param1=NAN), True, MissionResult.INVALID_PARAM1, "required"),
        (dict(command=178, frame=2, param1=7.0, param2=3.0), True, MissionResult.INVALID_PARAM1, "speed type"),
        (dict(command=178, frame=2, param1=1.0, param2=99.0), True, MissionResult.INVALID_PARAM2, "speed"),
        (dict(command=115, frame=2, param1=90.0, param3=5.0), True, MissionResult.INVALID_PARAM3, "direction"),
        (dict(command=115, frame=2, param1=NAN), True, MissionResult.INVALID_PARAM1, "required"),
        (dict(command=31010, param1=-2.0), True, MissionResult.INVALID_PARAM1, "radius"),
        (dict(command=31012, frame=2, param1=9.0), True, MissionResult.INVALID_PARAM1, "kind"),
        (dict(command=31013, frame=2, param1=4.0), True, MissionResult.INVALID_PARAM1, "controller"),
        (dict(command=93, frame=2, param1=5.0, param2=12.0), True, MissionResult.INVALID_PARAM2, "time-of-day"),
        (dict(mission_type=1), True, MissionResult.UNSUPPORTED, "mission_type"),
        (dict(seq=-1), True, MissionResult.INVALID_SEQUENCE, "seq"),
    ],
)
def test_bad_items_are_refused_with_the_precise_result(over, int_encoded, result, words):
    with pytest.raises(MissionItemError) as err:
        item_from_wire(**wire(**over), int_encoded=int_encoded)
    assert err.value.result is result
    assert words in str(err.value)


def test_nan_in_unused_params_and_z_of_do_items_is_accepted():
    item = item_from_wire(**wire(command=178, frame=2, param1=1.0, param2=4.0, param3=NAN, param4=NAN,
                                x=0, y=0, z=NAN), int_encoded=True)
    assert item.z is None and item.param3 is None


def test_negative_speed_profile_is_valid():
    item = item_from_wire(**wire(command=31011, frame=2, param1=-1.0, param2=20.0, param3=NAN), int_encoded=True)
    assert item.param1 == -1.0


def test_every_supported_command_documents_four_params():
    for spec in COMMANDS.values():
        assert len(spec.params_doc) == 4 and len(spec.checks) == 4


def test_mission_item_is_keyword_only_and_frozen():
    item = MissionItem(seq=0, frame=6, command=16, x=1, y=2, z=3.0)
    with pytest.raises(AttributeError):
        item.seq = 2  # type: ignore[misc]
    with pytest.raises(TypeError):
        MissionItem(0, 6, 16)  # type: ignore[misc]
