"""What a delayed measurement is compared with: the estimator's recent propagated states and
the corrections applied since.

A position fix, barometer or magnetometer sample is stamped with the time it was *measured*
and arrives after the sensor's latency. ``StateHistory`` keeps one entry per propagation of
the filter — (p, v, yaw) with the bias-free NED acceleration and the yaw rate, to extrapolate
between entries — over the last ``history_s``, and a log of the corrections applied since
each entry. ``state_at(t_m)`` is then the state the filter would have had at ``t_m`` given
every correction so far (the position model is linear, so corrections carry forward exactly
through the transition matrix: Δp + Δv·d − ½Δb·d², Δv − Δb·d).

Integer µs for times, plain floats for states (the estimator's hot path).
"""

from __future__ import annotations

from bisect import bisect_right

from quadsitl.estimation.propagation import coast

# one entry: px, py, pz, vx, vy, vz, yaw, a_n, a_e, a_d (bias-free), yaw rate
State = tuple[float, ...]
# one correction: measured at, applied at (filter time), axis (0-2 position/velocity, 3 yaw),
# Δp (or Δyaw), Δv, Δb, as applied at the measurement time
Correction = tuple[int, int, int, float, float, float]


class StateHistory:
    def __init__(self, history_s: float, dt_max_us: int) -> None:
        self.hist_us = int(history_s * 1e6)
        self._cap = max(64, int(4 * history_s * 1000))  # trim when 4× the window at 1 kHz
        self._dt_max_us = dt_max_us
        self.t_us: list[int] = []
        self.states: list[State] = []
        self.log: list[Correction] = []
        self.max_delay_us = 0  # the largest sensor latency seen (bounds the correction log)
        self.n_stale = 0  # samples older than the history

    def append(self, t_us: int, state: State) -> None:
        """The filter's state after a propagation to ``t_us`` (the filter's time now)."""
        self.t_us.append(t_us)
        self.states.append(state)
        if len(self.t_us) > self._cap:
            self._trim(t_us)

    def restart(self, t_us: int | None, state: State) -> None:
        """After a reset the history no longer describes the trajectory: start it again."""
        self.log.clear()
        if t_us is not None:
            self.t_us[:] = [t_us]
            self.states[:] = [state]

    def record(self, correction: Correction) -> None:
        self.log.append(correction)

    def _trim(self, t_now_us: int) -> None:
        t_keep = t_now_us - self.hist_us
        i = bisect_right(self.t_us, t_keep) - 1
        if i > 0:
            del self.t_us[:i]
            del self.states[:i]
        self.log = [c for c in self.log if c[1] >= t_keep]

    def measurement_time(self, t_us: int, t_imu: int | None) -> int | None:
        """Clamp a sample's measurement time to the filter's; None if older than the history."""
        if t_imu is None:
            return None
        if t_us > t_imu:
            return t_imu
        delay = t_imu - t_us
        if delay > self.hist_us:
            self.n_stale += 1
            return None
        if delay > self.max_delay_us:
            self.max_delay_us = delay
        if len(self.log) > 12:
            # Corrections applied before the oldest time any sensor still reports are in the
            # history already: drop them (keeps the look-up short).
            keep = t_imu - self.max_delay_us - self._dt_max_us
            self.log = [c for c in self.log if c[1] >= keep]
        t0 = self.t_us[0]
        return t0 if t_us < t0 else t_us  # older than the history (just after a reset)

    def _entry_at(self, t_m: int) -> tuple[int, State, float]:
        """The newest entry at or before ``t_m`` (the oldest if none): its time, its state,
        and how far past it ``t_m`` is (s)."""
        ht = self.t_us
        i = bisect_right(ht, t_m) - 1
        if i < 0:
            i = 0
        te = ht[i]
        return te, self.states[i], (t_m - te) * 1e-6

    def yaw_at(self, t_m: int) -> float:
        """``state_at(t_m)``'s yaw alone (the magnetometer's comparison), the same sums."""
        te, st, d = self._entry_at(t_m)
        yaw = st[6]
        if d > 0.0:
            yaw += st[10] * d
        for tm, ta, axis, dp, _dv, _db in self.log:
            if axis == 3 and ta >= te and tm <= t_m:
                yaw += dp
        return yaw

    def state_at(self, t_m: int) -> tuple[float, ...]:
        """(p, v, yaw) the filter would have had at ``t_m`` given every correction so far."""
        te, st, d = self._entry_at(t_m)
        px, py, pz, vx, vy, vz, yaw, an, ae, ad, yaw_rate = st
        if d > 0.0:
            px, py, pz, vx, vy, vz = coast(px, py, pz, vx, vy, vz, an, ae, ad, d)
            yaw += yaw_rate * d
        p = [px, py, pz]
        v = [vx, vy, vz]
        for tm, ta, axis, dp, dv, db in self.log:
            # entries are recorded before any correction applied at the same filter time
            if ta >= te and tm <= t_m:
                if axis == 3:
                    yaw += dp
                    continue
                dd = (t_m - tm) * 1e-6
                p[axis] += dp + dv * dd - 0.5 * db * dd * dd
                v[axis] += dv - db * dd
        return p[0], p[1], p[2], v[0], v[1], v[2], yaw
