"""The vehicle's parameter table: every runtime-tunable value, with type, range and meaning.

Pure core: no I/O here. The MAVLink parameter service (``quadsitl.link.params``) serves this
table on the wire (PARAM_VALUE, PARAM_SET with bytewise-encoded integers, PX4 convention) and
``quadsitl.runtime.persistence`` persists it atomically in ``--state-dir``.

Names the real clients touch keep their PX4 names (MIS_TAKEOFF_ALT, MPC_XY_CRUISE,
RTL_RETURN_ALT, COM_DL_LOSS_T, NAV_DLL_ACT, GF_*); quadsitl's own are prefixed ``QS_``.

``QS_CTRL`` chooses the controllers that fly (numbers as USER_4_CONTROLLER's param1; what each
choice flies is tabled in ``quadsitl.control.registry``): 3 = the paper controllers, the
default: GPI for trajectories — waypoints, take-off, landing, RTL, offboard, the commander's
own moves — and TFL for paths (spline runs, circles); 0 = the cascaded PID baseline for
everything (paths by tracking their projection); 1 = GPI for everything (spline runs become
trajectory knots, circles are refused); 2 = TFL (waypoint runs become paths too; trajectories
with GPI). The paper controllers are the default since they fly the envelope campaign
(``mission/examples/campaigns/envelope.yaml``) without a crash (README, "Which controller
flies what", has the figures and the one exception: the descent without a position fix is
always the PID's, ``quadsitl.commander.failsafe``).
``QS_CTRL_GND`` chooses the trajectory controller of the take-off and landing phases the
same way (default 3: GPI; 0: the PID). The controller flying now is reported on the wire, see
``quadsitl.link.streams`` (NAMED_VALUE_INT ``CTRL``) and a STATUSTEXT at every change.

Units: SI (metres, seconds, m/s) unless the unit column says otherwise.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass

from mission.mavlink_items import CONTROLLERS


class ParamType(enum.IntEnum):
    """The MAV_PARAM_TYPE values used on the wire (kept as plain ints: no pymavlink here)."""

    INT32 = 6
    REAL32 = 9


@dataclass(frozen=True, slots=True, kw_only=True)
class ParamSpec:
    name: str  # ≤ 16 characters (MAVLink param_id)
    type: ParamType
    default: float
    min: float
    max: float
    unit: str
    description: str

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= 16:
            raise ValueError(f"parameter name {self.name!r} must have 1..16 characters")
        if not self.min <= self.default <= self.max:
            raise ValueError(f"{self.name}: default {self.default} outside [{self.min}, {self.max}]")


_I, _F = ParamType.INT32, ParamType.REAL32


def _p(name: str, t: ParamType, default: float, lo: float, hi: float, unit: str, desc: str):
    return ParamSpec(name=name, type=t, default=default, min=lo, max=hi, unit=unit, description=desc)


PARAMS: tuple[ParamSpec, ...] = (
    # --- controller choice and limits
    _p("QS_CTRL", _I, 3, 0, len(CONTROLLERS) - 1, "", "Controllers: 3=paper (gpi trajectories, tfl paths; default), 0=pid baseline, 1=gpi, 2=tfl (+waypoint paths)"),
    _p("QS_CTRL_GND", _I, 3, 0, len(CONTROLLERS) - 1, "", "Take-off/landing controller: 1..3=gpi (default 3), 0=pid baseline"),
    _p("QS_TRACK_WARN", _F, 2.0, 0.1, 50.0, "m", "Tracking error that raises a STATUSTEXT warning"),
    # --- controller gains and limits (passed to the controllers' config, see CONTROLLER_GAINS)
    _p("QS_PID_POS_P_XY", _F, 1.0, 0.1, 10.0, "1/s", "pid: horizontal position gain"),
    _p("QS_PID_POS_P_Z", _F, 1.2, 0.1, 10.0, "1/s", "pid: vertical position gain"),
    _p("QS_PID_VEL_P_XY", _F, 2.4, 0.1, 20.0, "1/s", "pid: horizontal velocity P gain"),
    _p("QS_PID_VEL_I_XY", _F, 0.8, 0.0, 10.0, "1/s^2", "pid: horizontal velocity I gain"),
    _p("QS_PID_VEL_P_Z", _F, 5.0, 0.1, 30.0, "1/s", "pid: vertical velocity P gain"),
    _p("QS_PID_VEL_I_Z", _F, 2.5, 0.0, 20.0, "1/s^2", "pid: vertical velocity I gain"),
    _p("QS_PID_ATT_P", _F, 7.0, 0.5, 30.0, "1/s", "pid: roll/pitch attitude gain"),
    _p("QS_PID_RATE_P", _F, 18.0, 1.0, 100.0, "1/s", "pid: roll/pitch rate P gain"),
    _p("QS_PID_THR_MAX", _F, 0.9, 0.3, 1.0, "", "pid: collective thrust limit, fraction of maximum"),
    _p("QS_GPI_W_XY", _F, 6.0, 0.5, 30.0, "rad/s", "gpi: closed-loop natural frequency, x and y"),
    _p("QS_GPI_W_Z", _F, 6.0, 0.5, 30.0, "rad/s", "gpi: closed-loop natural frequency, z"),
    _p("QS_GPI_W_YAW", _F, 4.0, 0.5, 30.0, "rad/s", "gpi: closed-loop natural frequency, yaw"),
    _p("QS_GPI_RATE_W", _F, 40.0, 0.0, 200.0, "rad/s", "gpi: inner body-rate loop bandwidth (0 off)"),
    _p("QS_GPI_THR_MAX", _F, 0.9, 0.3, 1.0, "", "gpi: collective thrust limit, fraction of maximum"),
    _p("QS_TFL_MOT_W", _F, 1.2, 0.1, 20.0, "rad/s", "tfl: motion command filter bandwidth"),
    _p("QS_TFL_TRN_CLIP", _F, 1.0, 0.1, 20.0, "m", "tfl: transverse error clip"),
    _p("QS_TFL_TUBE_R", _F, 10.0, 1.0, 100.0, "m", "tfl: projection trusted within this distance"),
    _p("QS_TFL_ENG_DIST", _F, 5.0, 0.5, 100.0, "m", "tfl: refuse to engage farther from the path"),
    _p("QS_TFL_THR_MAX", _F, 0.95, 0.3, 1.0, "", "tfl: collective thrust limit, fraction of maximum"),
    _p("MPC_XY_CRUISE", _F, 5.0, 0.5, 20.0, "m/s", "Horizontal cruise speed in Mission/RTL/goto"),
    _p("MPC_ACC_HOR", _F, 3.0, 0.5, 15.0, "m/s^2", "Horizontal acceleration limit of auto moves"),
    _p("MPC_Z_VEL_MAX_UP", _F, 3.0, 0.5, 8.0, "m/s", "Climb speed limit of auto moves"),
    _p("MPC_Z_VEL_MAX_DN", _F, 1.5, 0.5, 4.0, "m/s", "Descent speed limit of auto moves"),
    _p("MPC_ACC_VERT", _F, 3.0, 0.5, 15.0, "m/s^2", "Vertical acceleration limit of auto moves"),
    _p("MPC_TKO_SPEED", _F, 1.5, 0.5, 5.0, "m/s", "Take-off climb speed"),
    _p("MPC_LAND_SPEED", _F, 0.7, 0.2, 3.0, "m/s", "Final landing descent speed"),
    _p("MPC_YAWRAUTO_MAX", _F, 45.0, 5.0, 360.0, "deg/s", "Yaw rate limit of auto moves"),
    _p("MPC_OFF_TAU", _F, 0.3, 0.05, 5.0, "s", "Offboard setpoint smoothing time constant"),
    _p("NAV_ACC_RAD", _F, 10.0, 0.05, 50.0, "m", "Horizontal acceptance radius of a mission item that gives none (PX4's default)"),
    _p("NAV_MC_ALT_RAD", _F, 0.8, 0.05, 10.0, "m", "Vertical acceptance radius of mission items (PX4's default)"),
    # --- mission, take-off, return
    _p("MIS_TAKEOFF_ALT", _F, 2.5, 0.5, 100.0, "m", "Take-off altitude above home"),
    _p("RTL_RETURN_ALT", _F, 30.0, 1.0, 500.0, "m", "Return altitude above home"),
    _p("RTL_DESCEND_ALT", _F, 10.0, 1.0, 500.0, "m", "Altitude above home where RTL starts to land"),
    _p("COM_DISARM_LAND", _F, 2.0, -1.0, 20.0, "s", "Disarm this long after landing (-1 never)"),
    # --- failsafes
    _p("COM_DL_LOSS_T", _F, 10.0, 1.0, 300.0, "s", "GCS heartbeat loss timeout (wall-clock seconds)"),
    _p("NAV_DLL_ACT", _I, 2, 0, 3, "", "GCS link loss action: 0=none 1=hold 2=return 3=land"),
    _p("COM_OF_LOSS_T", _F, 1.0, 0.1, 60.0, "s", "Offboard setpoint loss timeout (wall-clock s)"),
    _p("COM_ARM_WO_GPS", _I, 0, 0, 1, "", "Allow arming without a healthy position fix"),
    _p("GF_ACTION", _I, 2, 0, 3, "", "Geofence action: 0=none 1=warning 2=hold 3=return"),
    _p("GF_MAX_HOR_DIST", _F, 500.0, 0.0, 10000.0, "m", "Geofence radius from home (0 off)"),
    _p("GF_MAX_VER_DIST", _F, 120.0, 0.0, 10000.0, "m", "Geofence height above home (0 off)"),
    # --- battery model
    _p("BAT1_CAPACITY", _F, 5000.0, 100.0, 100000.0, "mAh", "Battery capacity"),
    _p("BAT1_N_CELLS", _I, 4, 1, 12, "", "Battery cells in series"),
    _p("BAT1_R_INTERNAL", _F, 0.02, 0.0, 1.0, "Ohm", "Battery internal resistance"),
    _p("QS_HOVER_POWER", _F, 15.0, 1.0, 10000.0, "W/kg", "Electrical power per kg of thrust/g"),
    _p("BAT_LOW_THR", _F, 0.15, 0.0, 0.5, "", "Battery fraction that raises a warning"),
)


# --- the simulated world and failure injection. ArduPilot's SITL names where they exist, PX4's
# SYS_FAILURE_EN. Read only by the runtime's simulator wiring (``runtime/sim_params.py``,
# ``runtime/failure_injection.py``): the flight stack never reads them (tests/test_layers.py).
SIM_PARAMS: tuple[ParamSpec, ...] = (
    _p("SIM_WIND_SPD", _F, 0.0, 0.0, 50.0, "m/s", "Simulated steady wind speed (added to the world file's)"),
    _p("SIM_WIND_DIR", _F, 0.0, 0.0, 360.0, "deg", "Direction the simulated wind blows from (0 = from north)"),
    _p("SIM_WIND_DIR_Z", _F, 0.0, -90.0, 90.0, "deg", "Simulated wind's angle above horizontal (positive: air rising)"),
    _p("SIM_WIND_TURB", _F, 0.0, 0.0, 20.0, "m/s", "Simulated Dryden turbulence intensity, 1-sigma (0: the world file's)"),
    _p("SIM_GUST_SPD", _F, 3.0, 0.0, 50.0, "m/s", "Peak of a triggered 1-cos gust, along SIM_WIND_DIR/SIM_WIND_DIR_Z"),
    _p("SIM_GUST_DUR", _F, 2.0, 0.1, 60.0, "s", "Duration of a triggered gust"),
    _p("SIM_GUST_TRIG", _I, 0, 0, 1, "", "Write 1: a gust starts now; reads 0 again when it is over"),
    _p("SIM_NOISE_SCL", _F, 1.0, 0.0, 10.0, "", "Scale of every simulated sensor noise, bias walk and drift"),
    _p("SYS_FAILURE_EN", _I, 0, 0, 1, "", "Enable MAV_CMD_INJECT_FAILURE (PX4): 0 refuse, 1 accept"),
)
PARAMS = PARAMS + SIM_PARAMS  # one table on the wire; SIM_PARAMS kept apart for its readers

# parameter → (controller, key paths in that controller's config mapping)
CONTROLLER_GAINS: dict[str, tuple[str, tuple[tuple[str, ...], ...]]] = {
    "QS_PID_POS_P_XY": ("pid", (("pos_p_xy",),)),
    "QS_PID_POS_P_Z": ("pid", (("pos_p_z",),)),
    "QS_PID_VEL_P_XY": ("pid", (("vel_p_xy",),)),
    "QS_PID_VEL_I_XY": ("pid", (("vel_i_xy",),)),
    "QS_PID_VEL_P_Z": ("pid", (("vel_p_z",),)),
    "QS_PID_VEL_I_Z": ("pid", (("vel_i_z",),)),
    "QS_PID_ATT_P": ("pid", (("att_p_roll",), ("att_p_pitch",))),
    "QS_PID_RATE_P": ("pid", (("rate_p_rp",),)),
    "QS_PID_THR_MAX": ("pid", (("thrust_max_frac",),)),
    "QS_GPI_W_XY": ("gpi", (("x", "omega_rad_s"), ("y", "omega_rad_s"))),
    "QS_GPI_W_Z": ("gpi", (("z", "omega_rad_s"),)),
    "QS_GPI_W_YAW": ("gpi", (("yaw", "omega_rad_s"),)),
    "QS_GPI_RATE_W": ("gpi", (("rate_loop_rad_s",),)),
    "QS_GPI_THR_MAX": ("gpi", (("thrust_max_frac",),)),
    "QS_TFL_MOT_W": ("tfl", (("motion_filter_rad_s",),)),
    "QS_TFL_TRN_CLIP": ("tfl", (("transverse_clip_m",),)),
    "QS_TFL_TUBE_R": ("tfl", (("tube_radius_m",),)),
    "QS_TFL_ENG_DIST": ("tfl", (("engage_max_dist_m",),)),
    "QS_TFL_THR_MAX": ("tfl", (("max_thrust_frac",),)),
}


def controller_profile(table: ParamTable, controller: str) -> dict[str, object]:
    """The ``controller_profile`` mapping for ``controller`` from the gain parameters.

    Only parameters that differ from their default are passed, so the controllers' own
    defaults stay in charge of everything nobody tuned.
    """
    cfg: dict[str, object] = {}
    for name, (ctrl, paths) in CONTROLLER_GAINS.items():
        if ctrl != controller:
            continue
        value = table.get(name)
        if value == table.spec(name).default:
            continue
        for path in paths:
            node = cfg
            for key in path[:-1]:
                node = node.setdefault(key, {})  # type: ignore[assignment]
            node[path[-1]] = value
    return cfg


class ParamError(ValueError):
    """A parameter write was refused; ``name`` and ``reason`` say why (the value is kept)."""

    def __init__(self, name: str, reason: str) -> None:
        self.name = name
        self.reason = reason
        super().__init__(f"{name}: {reason}")


class ParamTable:
    """Current values by name and index; writes are checked against type and range."""

    def __init__(self, specs: tuple[ParamSpec, ...] = PARAMS) -> None:
        self.specs = specs
        self._by_name = {s.name: s for s in specs}
        if len(self._by_name) != len(specs):
            raise ValueError("duplicate parameter names")
        self._index = {s.name: i for i, s in enumerate(specs)}
        self._values: dict[str, float] = {s.name: float(s.default) for s in specs}
        self.version = 0  # bumped on every change, so readers can cache derived values

    def __len__(self) -> int:
        return len(self.specs)

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def spec(self, name: str) -> ParamSpec:
        try:
            return self._by_name[name]
        except KeyError:
            raise ParamError(name, "no such parameter") from None

    def index_of(self, name: str) -> int:
        return self._index[self.spec(name).name]

    def get(self, name: str) -> float:
        """The value as a float (integers are exact in a float)."""
        return self._values[self.spec(name).name]

    def get_int(self, name: str) -> int:
        return int(self.get(name))

    def set(self, name: str, value: float) -> float:
        """Set ``name`` to ``value``; returns the stored value or raises ParamError."""
        spec = self.spec(name)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParamError(name, f"value {value!r} is not a number") from None
        if not math.isfinite(v):
            raise ParamError(name, f"value {v} is not finite")
        if spec.type is ParamType.INT32 and v != int(v):
            raise ParamError(name, f"value {v} is not an integer")
        if not spec.min <= v <= spec.max:
            raise ParamError(name, f"value {v:g} outside [{spec.min:g}, {spec.max:g}] {spec.unit}")
        if v != self._values[name]:
            self._values[name] = v
            self.version += 1
        return v

    def to_mapping(self) -> dict[str, float]:
        return dict(self._values)

    def load_mapping(self, values: Mapping[str, object]) -> list[str]:
        """Apply stored values; each one that is unknown or invalid is skipped with a warning."""
        warnings = []
        for name, value in values.items():
            if name not in self._by_name:
                warnings.append(f"{name}: unknown parameter, ignored")
                continue
            try:
                self.set(name, value)  # type: ignore[arg-type]
            except ParamError as exc:
                warnings.append(f"{exc}; default {self.spec(name).default:g} kept")
        return warnings

    def controller_choice(self, name: str = "QS_CTRL") -> str:
        """The controller choice of ``QS_CTRL`` (or ``QS_CTRL_GND``): pid, gpi, tfl or paper."""
        return CONTROLLERS[self.get_int(name)]  # numbered as on the wire
