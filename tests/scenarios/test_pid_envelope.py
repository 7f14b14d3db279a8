"""The PID baseline at corners of the flight envelope (``/work/shared/ENVELOPE.md``) where it
once flew away: scenario files in ``pid_corners/``, each flight asserting no crash and errors
within ~3x of what it flies (the measured figure in the comment;
`quadsitl fly tests/scenarios/pid_corners/<f> --json`).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

CORNERS = Path(__file__).resolve().parent / "pid_corners"


@pytest.mark.timeout(300)
def test_pid_hop_in_wind_on_gps_does_not_leave_a_tilted_estimate_to_fly_away_on() -> None:
    # envelope row 888: a hop before take-off, two tilted touchdowns the ground levels unseen
    # by the gyro; the estimate's 17° tilt once flew the PID 34 m away (21.9 m RMS, 14 resets)
    flight = build_flight(load_scenario(CORNERS / "gps-hop-in-wind.yaml"))
    m = fly(flight)
    assert m["crashed"] is False, m["crash_reason"]
    assert m["rms_pos_err_m"] < 0.27  # measured 0.0945 m (GPI on the same sample: 0.098 m)
    assert m["max_pos_err_m"] < 0.45  # measured 0.153 m
    # the fixes were given up on once (flown), not 14 times while the tilt error lasted
    assert flight.es.stack.estimator.n_resets <= 2
