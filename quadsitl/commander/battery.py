"""A simple battery: energy drawn in proportion to thrust, voltage falling with charge.

Power ``P = QS_HOVER_POWER · T/g + 2 W`` (W per kilogram of thrust, plus avionics), open
circuit voltage ``n·(3.5 + 0.7·soc)`` volts, current ``I = P/U_oc``, terminal voltage
``U_oc − I·R``. Capacity ``BAT1_CAPACITY`` mAh at the nominal ``3.7 n`` volts.
"""

from __future__ import annotations

_G = 9.80665
_AVIONICS_W = 2.0


class Battery:
    def __init__(self, capacity_mah: float, n_cells: int, r_internal_ohm: float, w_per_kg: float) -> None:
        self.capacity_mah = capacity_mah
        self.n_cells = n_cells
        self.r_ohm = r_internal_ohm
        self.w_per_kg = w_per_kg
        self.soc = 1.0
        self.current_a = 0.0
        self.consumed_mah = 0.0

    @property
    def voltage_v(self) -> float:
        return self.n_cells * (3.5 + 0.7 * self.soc) - self.current_a * self.r_ohm

    def step(self, dt_s: float, thrust_n: float, armed: bool) -> None:
        power = (self.w_per_kg * thrust_n / _G if armed else 0.0) + _AVIONICS_W
        u_oc = self.n_cells * (3.5 + 0.7 * self.soc)
        self.current_a = power / u_oc
        used_mah = self.current_a * dt_s / 3.6
        self.consumed_mah += used_mah
        self.soc = max(0.0, 1.0 - self.consumed_mah / self.capacity_mah)

    @classmethod
    def from_params(cls, params) -> Battery:
        """A full pack as the parameters describe it."""
        return cls(1.0, 1, 0.0, 0.0).read(params)

    def read(self, params) -> Battery:
        """Take BAT1_CAPACITY, BAT1_N_CELLS, BAT1_R_INTERNAL, QS_HOVER_POWER (live parameters)."""
        self.capacity_mah, self.n_cells = params.get("BAT1_CAPACITY"), params.get_int("BAT1_N_CELLS")
        self.r_ohm, self.w_per_kg = params.get("BAT1_R_INTERNAL"), params.get("QS_HOVER_POWER")
        return self
