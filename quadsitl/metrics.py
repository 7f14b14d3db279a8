"""Tracking metrics of a flight, computed on the *true* state (never the estimate).

Pure: an accumulator is fed samples (time, true state, the reference the vehicle was asked
to fly) and summarises them. Samples before ``after_s`` are ignored, so a take-off transient
can be left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_sim.rotations import Vec3, tilt_rad


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingSummary:
    rms_pos_err_m: float
    max_pos_err_m: float
    final_pos_err_m: float
    samples: int


class PositionErrorAccumulator:
    """RMS, max and final Euclidean position error against a trajectory reference."""

    def __init__(self, after_s: float) -> None:
        self.after_s = after_s
        self._sum_sq = 0.0
        self._max = 0.0
        self._last = math.nan
        self._n = 0

    def add(self, t_s: float, pos_ned_m: Vec3, ref_pos_ned_m: Vec3) -> None:
        if t_s < self.after_s:
            return
        dx = pos_ned_m[0] - ref_pos_ned_m[0]
        dy = pos_ned_m[1] - ref_pos_ned_m[1]
        dz = pos_ned_m[2] - ref_pos_ned_m[2]
        e2 = dx * dx + dy * dy + dz * dz
        self._sum_sq += e2
        e = math.sqrt(e2)
        if e > self._max:
            self._max = e
        self._last = e
        self._n += 1

    def summary(self) -> TrackingSummary:
        if self._n == 0:
            return TrackingSummary(
                rms_pos_err_m=math.nan, max_pos_err_m=math.nan, final_pos_err_m=math.nan, samples=0
            )
        return TrackingSummary(
            rms_pos_err_m=math.sqrt(self._sum_sq / self._n),
            max_pos_err_m=self._max,
            final_pos_err_m=self._last,
            samples=self._n,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class CrashLimits:
    max_impact_speed_m_s: float = 3.0  # ground impact faster than this is a crash
    max_tilt_rad: float = math.pi / 2  # tilt beyond this is a crash (inverted)
    # leaving the cube of this side centred on the NED origin is a crash (a fly-away);
    # the envelope's references stay within 20 m of it
    box_side_m: float = 100.0


def crash_reason(
    limits: CrashLimits,
    q_ned_frd: tuple[float, float, float, float],
    impact_speed_m_s: float,
    pos_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> str | None:
    """Why this state counts as a crash, or None."""
    if impact_speed_m_s > limits.max_impact_speed_m_s:
        return f"ground impact at {impact_speed_m_s:.2f} m/s"
    half_m = 0.5 * limits.box_side_m
    if abs(pos_ned_m[0]) > half_m or abs(pos_ned_m[1]) > half_m or abs(pos_ned_m[2]) > half_m:
        x, y, z = pos_ned_m
        return f"left the {limits.box_side_m:.0f} m box at NED ({x:.1f}, {y:.1f}, {z:.1f}) m"
    tilt = tilt_rad(q_ned_frd)
    if tilt > limits.max_tilt_rad:
        return f"tilt {math.degrees(tilt):.0f}° beyond {math.degrees(limits.max_tilt_rad):.0f}°"
    return None
