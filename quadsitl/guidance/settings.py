"""What the mission planner is told (parameters, vehicle limits) and what it reports.

``MissionParams.from_params`` reads the PX4-named parameters of ``quadsitl.params``;
``limits_from_model`` turns the controllers' ``VehicleModel`` into the plain numbers of
``mission.feasibility.Limits``; ``Report`` is the feasibility summary ``quadsitl mission
validate`` prints and the vehicle announces.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from mission.feasibility import Limits
from mission.mavlink_items import CONTROLLERS
from quadsitl.control.model import VehicleModel
from quadsitl.control.registry import DEFAULT_CHOICE

# Altitude above home from which every landing is the commander's Land step (MPC_LAND_SPEED
# down to touchdown): the end of a planned mission's landing, and of Land and RTL.
LAND_FINAL_ALT_M = 2.0

# The reference governor of a mission (commander/mission_runner.py): mission time runs at full
# rate while the vehicle is within GOVERNOR_ERR_M of the reference, slows linearly beyond, and
# stops at twice that, so a lagging vehicle catches up instead of cutting corners.
GOVERNOR_ERR_M = 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionParams:
    """The planner's tunables; ``from_params`` reads the PX4-named parameters."""

    cruise_speed_m_s: float = 5.0  # MPC_XY_CRUISE
    acc_hor_m_s2: float = 3.0  # MPC_ACC_HOR
    climb_speed_m_s: float = 1.5  # MPC_TKO_SPEED
    descent_speed_m_s: float = 1.0  # MPC_Z_VEL_MAX_DN (clamped by MPC_LAND_SPEED near ground)
    yaw_rate_rad_s: float = math.radians(45.0)  # MPC_YAWRAUTO_MAX
    takeoff_alt_m: float = 2.5  # MIS_TAKEOFF_ALT
    rtl_alt_m: float = 30.0  # RTL_RETURN_ALT
    controller: str = DEFAULT_CHOICE  # QS_CTRL: pid, gpi, tfl or paper (control.registry)
    turn_in_place_deg: float = 10.0  # heading change at a stop above which the vehicle turns first
    acceptance_radius_m: float = 10.0  # NAV_ACC_RAD: horizontal, when an item gives none (PX4's default)
    alt_acceptance_m: float = 0.8  # NAV_MC_ALT_RAD: vertical (PX4's default)

    @classmethod
    def from_params(cls, get: Callable[[str], float], **override) -> MissionParams:
        ctrl = CONTROLLERS[int(get("QS_CTRL"))]  # the parameter table keeps it in range
        values: dict[str, object] = dict(
            cruise_speed_m_s=get("MPC_XY_CRUISE"), acc_hor_m_s2=get("MPC_ACC_HOR"),
            climb_speed_m_s=get("MPC_TKO_SPEED"), descent_speed_m_s=get("MPC_Z_VEL_MAX_DN"),
            yaw_rate_rad_s=math.radians(get("MPC_YAWRAUTO_MAX")), takeoff_alt_m=get("MIS_TAKEOFF_ALT"),
            rtl_alt_m=get("RTL_RETURN_ALT"), controller=ctrl,
            acceptance_radius_m=get("NAV_ACC_RAD"), alt_acceptance_m=get("NAV_MC_ALT_RAD"),
        )
        values.update(override)
        return cls(**values)  # type: ignore[arg-type]  # each key is a field, each value of its type


def limits_from_model(model: VehicleModel, **override) -> Limits:
    """Feasibility limits (plain numbers) from the controller's vehicle model."""
    return Limits(mass_kg=model.mass_kg, gravity_m_s2=model.gravity_m_s2,
                  max_thrust_n=model.max_total_thrust_n,
                  min_thrust_n=sum(r.min_thrust_n for r in model.rotors),
                  max_tilt_rad=model.max_tilt_rad, **override)


@dataclass(frozen=True, slots=True, kw_only=True)
class Report:
    """What ``quadsitl mission validate`` prints and what the vehicle says before flying."""

    length_m: float
    duration_s: float
    peak_speed_m_s: float
    peak_thrust_n: float
    peak_tilt_rad: float
    peak_rate_rad_s: float
    controllers: tuple[str, ...]
    notes: tuple[str, ...]  # slow-downs and approximations, one STATUSTEXT each

    def lines(self) -> list[str]:
        out = [
            f"length {self.length_m:.1f} m, duration {self.duration_s:.1f} s, peak speed {self.peak_speed_m_s:.2f} m/s",
            f"peak thrust {self.peak_thrust_n:.2f} N, tilt {math.degrees(self.peak_tilt_rad):.1f}°, "
            f"roll/pitch rate {math.degrees(self.peak_rate_rad_s):.0f}°/s",
            f"controllers: {', '.join(self.controllers)}",
        ]
        return out + list(self.notes)
