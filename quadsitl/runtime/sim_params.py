"""The ``SIM_*`` parameters → the simulated world (wind, gusts, turbulence, sensor noise).

The simulator side of the parameter table: the daemon hands every parameter change here, and
the ones named ``SIM_*`` change the embedded simulator's inputs from its current simulated
instant on. The flight stack never reads them; it meets the wind only through the physics and
the sensors, as a real autopilot would.

The world file (``quadsitl.world``) is the base; the parameters act on top of it:

- steady wind = the file's ``steady_ned_m_s`` + ``SIM_WIND_SPD`` along the direction
  ``SIM_WIND_DIR`` (degrees, the direction the wind comes *from*, as ArduPilot's and a weather
  report's), tilted ``SIM_WIND_DIR_Z`` above the horizontal (positive: the air rises)::

      w_ned = −SIM_WIND_SPD · (cos z cos ψ, cos z sin ψ, −sin z)

- turbulence: ``SIM_WIND_TURB`` > 0 sets the Dryden intensity (the file's length scale and
  reference airspeed kept, or the defaults); 0 leaves the file's turbulence as it is;
- ``SIM_GUST_TRIG`` = 1 starts a (1 − cos) gust now, of peak ``SIM_GUST_SPD`` along the wind
  direction above and ``SIM_GUST_DUR`` seconds; the vehicle writes 0 back when it is over
  (``tick`` returns the names it changed, so the daemon can announce them with PARAM_VALUE);
- sensor noise scale = the file's ``sensor_noise_scale`` × ``SIM_NOISE_SCL``.
"""

from __future__ import annotations

import dataclasses
import math

from firmware_sim.environment import DrydenConfig, GustConfig, WindConfig
from firmware_sim.simulator import Simulator
from quadsitl.params import SIM_PARAMS, ParamTable
from quadsitl.world import World

_WIND_PARAMS = frozenset({"SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_DIR_Z", "SIM_WIND_TURB"})
_NAMES = frozenset(s.name for s in SIM_PARAMS if s.name.startswith("SIM_"))


def wind_direction_ned(dir_from_deg: float, dir_z_deg: float) -> tuple[float, float, float]:
    """Unit vector the air moves along, for a wind from ``dir_from_deg`` rising ``dir_z_deg``."""
    psi, z = math.radians(dir_from_deg), math.radians(dir_z_deg)
    return (-math.cos(z) * math.cos(psi), -math.cos(z) * math.sin(psi), -math.sin(z))


class SimWorld:
    """Applies the ``SIM_*`` parameters to one simulator (see the module docstring)."""

    def __init__(self, sim: Simulator, params: ParamTable, base: World | None = None) -> None:
        self.sim = sim
        self.params = params
        self.base = base if base is not None else World(wind=sim.wind_config)
        self._gusts: list[GustConfig] = []  # triggered ones, absolute start times
        self._gust_end_us: int | None = None
        # values stored from an earlier session act from boot, as on ArduPilot
        if any(params.get(n) != params.spec(n).default for n in _WIND_PARAMS):
            self._apply_wind()
        self._apply_noise()
        if params.get_int("SIM_GUST_TRIG"):
            params.set("SIM_GUST_TRIG", 0)  # a trigger does not survive a restart

    @staticmethod
    def handles(name: str) -> bool:
        return name in _NAMES

    def on_param(self, name: str, value: float) -> None:
        """A parameter changed (the table holds the new value); act on it if it is ours."""
        if name in _WIND_PARAMS:
            self._apply_wind()
        elif name == "SIM_NOISE_SCL":
            self._apply_noise()
        elif name == "SIM_GUST_TRIG" and value:
            self._trigger_gust()

    def tick(self, t_us: int) -> list[str]:
        """Housekeeping at simulated time ``t_us``: the parameters the vehicle changed itself."""
        if self._gust_end_us is not None and t_us >= self._gust_end_us:
            self._gust_end_us = None
            if self.params.get_int("SIM_GUST_TRIG"):
                self.params.set("SIM_GUST_TRIG", 0)
                return ["SIM_GUST_TRIG"]
        return []

    # ---------------------------------------------------------------- internals
    def wind_config(self) -> WindConfig:
        p, base = self.params, self.base.wind
        spd = p.get("SIM_WIND_SPD")
        dn, de, dd = wind_direction_ned(p.get("SIM_WIND_DIR"), p.get("SIM_WIND_DIR_Z"))
        bn, be, bd = base.steady_ned_m_s
        steady = (bn + spd * dn, be + spd * de, bd + spd * dd)
        turb = p.get("SIM_WIND_TURB")
        dryden = base.dryden
        if turb > 0.0:
            dryden = (DrydenConfig(intensity_m_s=turb) if dryden is None
                      else dataclasses.replace(dryden, intensity_m_s=turb))
        now_s = self.sim.t_us * 1e-6
        self._gusts = [g for g in self._gusts if g.start_s + g.duration_s >= now_s]
        return WindConfig(steady_ned_m_s=steady, gusts=tuple(base.gusts) + tuple(self._gusts),
                          dryden=dryden)

    def _apply_wind(self) -> None:
        self.sim.set_wind(self.wind_config())

    def _apply_noise(self) -> None:
        self.sim.set_noise_scale(self.base.sensor_noise_scale * self.params.get("SIM_NOISE_SCL"))

    def _trigger_gust(self) -> None:
        p = self.params
        peak = p.get("SIM_GUST_SPD")
        dur = p.get("SIM_GUST_DUR")
        t_us = self.sim.t_us
        if peak > 0.0:
            d = wind_direction_ned(p.get("SIM_WIND_DIR"), p.get("SIM_WIND_DIR_Z"))
            self._gusts.append(GustConfig(start_s=t_us * 1e-6, duration_s=dur,
                                          peak_ned_m_s=(peak * d[0], peak * d[1], peak * d[2])))
            self._apply_wind()
        self._gust_end_us = t_us + round(dur * 1e6)
