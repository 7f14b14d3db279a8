"""Cheap capture of the flight state at a decimated rate, and its conversion to arrays.

Every recorder in ``quadsitl.log`` (rerun, ``.npz`` series) shares this: the observer the
runtime calls (``EmbeddedSim.add_observer(period_us, fn)``) only keeps references to the
frozen objects the runtime already built — true state, estimate, controller output,
setpoint — plus the wall-clock time: a handful of list appends, nothing computed. The
conversion to numpy arrays (:func:`to_batch`) runs later, in batches, away from the
control loop.

Frames and units: world NED, body FRD, SI; attitude as ZYX Euler angles in radians.
Arrays are offline data, so "no value" is NaN here (the core's ``None`` stays in the core).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from quadsitl.runtime.clock import unix_time_s

NAN3 = (math.nan, math.nan, math.nan)


class Record(NamedTuple):
    """What one observer call keeps: references only, no copies, no arithmetic."""

    t_us: int
    wall_s: float
    truth: Any  # firmware_sim.bus.TrueState
    estimate: Any  # quadsitl.estimation.estimate.StateEstimate | None
    output: Any  # quadsitl.control.base.ControlOutput | None
    setpoint: Any  # quadsitl.runtime.setpoint.Setpoint | None


def capture(es: Any) -> Record:
    """Take one record from an ``EmbeddedSim``-like object (attributes read, nothing built)."""
    return Record(
        es.t_us,
        unix_time_s(),
        es.truth,
        getattr(es, "estimate", None),
        getattr(es, "last_output", None),
        getattr(es, "last_setpoint", None),
    )


@dataclass(slots=True, kw_only=True)
class Batch:
    """A block of records as arrays, one row per record (n rows)."""

    t_us: np.ndarray  # (n,) int64, simulated time
    wall_s: np.ndarray  # (n,) float, POSIX seconds
    pos_ned_m: np.ndarray  # (n, 3) truth
    vel_ned_m_s: np.ndarray  # (n, 3) truth
    q_ned_frd: np.ndarray  # (n, 4) truth, scalar first
    euler_rad: np.ndarray  # (n, 3) truth roll, pitch, yaw
    est_pos_ned_m: np.ndarray  # (n, 3)
    est_vel_ned_m_s: np.ndarray  # (n, 3)
    est_euler_rad: np.ndarray  # (n, 3)
    ref_pos_ned_m: np.ndarray  # (n, 3), NaN where no reference
    ref_vel_ned_m_s: np.ndarray  # (n, 3)
    ref_yaw_rad: np.ndarray  # (n,)
    rotor_thrust_n: np.ndarray  # (n, k) actual rotor thrusts
    cmd_thrust_n: np.ndarray  # (n,) commanded collective thrust
    cmd_torque_frd_n_m: np.ndarray  # (n, 3)
    wind_ned_m_s: np.ndarray  # (n, 3)
    on_ground: np.ndarray  # (n,) bool
    controller: list[str]  # (n,) selected controller name ("" before the first setpoint)
    status: list[str]  # (n,) ControlStatus value ("" before the first step)
    reason: list[str]  # (n,) ControlOutput.reason
    signals: dict[str, np.ndarray] = field(default_factory=dict)  # name → (n,), NaN where absent

    def __len__(self) -> int:
        return int(self.t_us.shape[0])

    @property
    def t_s(self) -> np.ndarray:
        return self.t_us.astype(np.float64) * 1e-6


def euler_from_quats(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (roll, pitch, yaw) of an (n, 4) array of scalar-first quaternions.

    The vectorised twin of ``firmware_sim.rotations.quat_to_euler`` (a test ties them).
    """
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)


def _vec(rows: list, n: int, width: int) -> np.ndarray:
    if n == 0:
        return np.zeros((0, width))
    return np.asarray(rows, dtype=np.float64).reshape(n, width)


def _reference(rec: Record) -> tuple[tuple, tuple, float]:
    """Position, velocity and yaw the controller steers to: its own target, else a flat setpoint."""
    target = getattr(rec.output, "target", None) if rec.output is not None else None
    if target is None and rec.setpoint is not None:
        ref = getattr(rec.setpoint, "ref", None)
        if hasattr(ref, "pos_ned_m") and hasattr(ref, "vel_ned_m_s"):
            target = ref
    if target is None:
        return NAN3, NAN3, math.nan
    return target.pos_ned_m, target.vel_ned_m_s, target.yaw_rad


def to_batch(records: list[Record]) -> Batch:
    """Turn records into arrays (the expensive part, run at batch time)."""
    n = len(records)
    truths = [r.truth for r in records]
    ests = [r.estimate for r in records]
    refs = [_reference(r) for r in records]
    k = max((len(t.rotor_thrust_n) for t in truths), default=0)
    rotor = np.full((n, k), np.nan)
    for i, t in enumerate(truths):
        rotor[i, : len(t.rotor_thrust_n)] = t.rotor_thrust_n
    q = _vec([t.q_ned_frd for t in truths], n, 4)
    est_q = _vec([e.q_ned_frd if e is not None else (math.nan,) * 4 for e in ests], n, 4)
    outputs = [r.output for r in records]
    wrenches = [o.wrench if o is not None else None for o in outputs]
    batch = Batch(
        t_us=np.asarray([r.t_us for r in records], dtype=np.int64),
        wall_s=np.asarray([r.wall_s for r in records], dtype=np.float64),
        pos_ned_m=_vec([t.pos_ned_m for t in truths], n, 3),
        vel_ned_m_s=_vec([t.vel_ned_m_s for t in truths], n, 3),
        q_ned_frd=q,
        euler_rad=euler_from_quats(q) if n else np.zeros((0, 3)),
        est_pos_ned_m=_vec([e.pos_ned_m if e is not None else NAN3 for e in ests], n, 3),
        est_vel_ned_m_s=_vec([e.vel_ned_m_s if e is not None else NAN3 for e in ests], n, 3),
        est_euler_rad=euler_from_quats(est_q) if n else np.zeros((0, 3)),
        ref_pos_ned_m=_vec([r[0] for r in refs], n, 3),
        ref_vel_ned_m_s=_vec([r[1] for r in refs], n, 3),
        ref_yaw_rad=np.asarray([r[2] for r in refs], dtype=np.float64),
        rotor_thrust_n=rotor,
        cmd_thrust_n=np.asarray(
            [w.thrust_n if w is not None else math.nan for w in wrenches], dtype=np.float64
        ),
        cmd_torque_frd_n_m=_vec(
            [w.torque_frd_n_m if w is not None else NAN3 for w in wrenches], n, 3
        ),
        wind_ned_m_s=_vec([t.wind_ned_m_s for t in truths], n, 3),
        on_ground=np.asarray([bool(t.on_ground) for t in truths], dtype=bool),
        controller=[getattr(r.setpoint, "controller", "") or "" for r in records],
        status=[_status_name(o) for o in outputs],
        reason=[getattr(o, "reason", "") or "" for o in outputs],
    )
    names: dict[str, None] = {}
    for o in outputs:
        if o is not None:
            for name, _ in o.signals:
                names.setdefault(name, None)
    for name in names:
        batch.signals[name] = np.full(n, np.nan)
    for i, o in enumerate(outputs):
        if o is not None:
            for name, value in o.signals:
                batch.signals[name][i] = value
    return batch


def _status_name(output: Any) -> str:
    if output is None:
        return ""
    status = getattr(output, "status", None)
    return str(getattr(status, "value", status or ""))


def tracking_errors(
    pos_ned_m: np.ndarray,
    ref_pos_ned_m: np.ndarray,
    ref_vel_ned_m_s: np.ndarray,
    *,
    prev_tangent: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Along-track (signed), transverse and total position error against the reference.

    The track direction is the reference velocity; where the reference stands still, the last
    direction it moved in is kept (``prev_tangent`` carries it across batches; before the
    reference ever moved, the whole error is transverse). Returns three (n,) arrays in metres
    and the tangent to carry into the next batch.
    """
    err = pos_ned_m - ref_pos_ned_m
    norm = np.linalg.norm(err, axis=1)
    speed = np.linalg.norm(ref_vel_ned_m_s, axis=1)
    moving = np.isfinite(speed) & (speed > 1e-3)
    n = len(norm)
    idx = np.where(moving, np.arange(n), -1)
    if n:
        np.maximum.accumulate(idx, out=idx)
    tangent = np.zeros((n, 3))
    if prev_tangent is not None:
        tangent[:] = prev_tangent
    have = idx >= 0
    tangent[have] = ref_vel_ned_m_s[idx[have]] / speed[idx[have], None]
    along = np.einsum("ij,ij->i", err, tangent)
    transverse = np.linalg.norm(err - along[:, None] * tangent, axis=1)
    last = tangent[-1].copy() if n and (have[-1] or prev_tangent is not None) else prev_tangent
    return along, transverse, norm, last


class EventDetector:
    """Turns state changes seen in batches into text events: controller switches, control
    status changes (with the reason), liftoff and touchdown. State carries across batches."""

    def __init__(self) -> None:
        self._controller = ""
        self._status = ""
        self._on_ground: bool | None = None

    def events(self, b: Batch) -> list[tuple[int, str, str]]:
        """``(t_us, level, text)`` for each change in the batch."""
        out: list[tuple[int, str, str]] = []
        for i in range(len(b)):
            t = int(b.t_us[i])
            c = b.controller[i]
            if c and c != self._controller:
                out.append((t, "INFO", f"controller: {c}"))
                self._controller = c
            st = b.status[i]
            if st and st != self._status:
                why = f" ({b.reason[i]})" if b.reason[i] else ""
                out.append((t, "INFO" if st == "ok" else "WARN", f"control status: {st}{why}"))
                self._status = st
            g = bool(b.on_ground[i])
            if self._on_ground is not None and g != self._on_ground:
                out.append((t, "INFO", "touchdown" if g else "liftoff"))
            self._on_ground = g
        return out
