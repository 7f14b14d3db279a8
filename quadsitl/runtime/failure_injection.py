"""MAV_CMD_INJECT_FAILURE with PX4's semantics, acting on the simulated hardware.

PX4 SITL users break sensors and motors to test failsafes (``failure gps off`` in the shell,
MAVSDK's Failure plugin). Here the command turns into a fault of ``firmware_sim`` (the sensor
bus's fault models, the rotors' thrust loss) from the simulator's current instant on; the flight
stack learns of it only through what the bus then delivers, and the reports follow: SYS_STATUS
health bits and GPS_RAW_INT's fix type come from the bus's ``SensorStatus``.

As PX4: refused (``DENIED``) unless ``SYS_FAILURE_EN`` is 1; param1 the unit, param2 the type,
param3 the instance (0: all; sensors have one instance here, motors 1..n in the profile's
rotor order). Combinations the simulated hardware cannot express are ``UNSUPPORTED``.

=============  ==============================================================================
type           sensors (gps → the position fix, gyro/accel → the IMU, mag, baro)
=============  ==============================================================================
ok             every fault of the sensor ends now (motor: full thrust again)
off            nothing delivered (``SensorDropout``); unhealthy. Motor: no thrust.
stuck          the last sample repeats (``SensorStuck``); unhealthy
garbage        values uniform over the sensor's range (``SensorGarbage``); unhealthy
wrong          a constant offset (``SensorBiasStep``, see ``WRONG_OFFSET``); looks healthy.
               The bus's IMU offset acts on the gyro, so accel ``wrong`` is unsupported.
slow           one sample in ``SLOW_RATE_DIVISOR`` delivered (``SensorSlow``); looks healthy
delayed        ``DELAYED_EXTRA_S`` more latency (``SensorDelayed``); looks healthy
intermittent   each sample lost with probability ½ (``SensorIntermittent``); unhealthy
=============  ==============================================================================

The bus carries one IMU sample with both gyro and accelerometer: a gyro or accel failure other
than ``wrong`` fails the whole IMU (as on a single combined IMU chip). Battery failures are
unsupported: the battery is a model inside the commander, not simulated hardware on the bus.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from firmware_sim.bus import (
    SensorBiasStep,
    SensorDelayed,
    SensorDropout,
    SensorGarbage,
    SensorId,
    SensorIntermittent,
    SensorSlow,
    SensorStuck,
)
from firmware_sim.simulator import Simulator
from quadsitl.commander.state import Reply, Result, Severity
from quadsitl.link.codec import M
from quadsitl.params import ParamTable

SLOW_RATE_DIVISOR = 10
DELAYED_EXTRA_S = 0.5
INTERMITTENT_DROP_PROBABILITY = 0.5
# "wrong": what a spoofed GPS, a mis-calibrated baro, a disturbed compass, a biased gyro report
WRONG_OFFSET: dict[SensorId, tuple[float, float, float]] = {
    SensorId.POSITION: (20.0, 20.0, 0.0),  # m north, east
    SensorId.BARO: (10.0, 0.0, 0.0),  # m of altitude
    SensorId.MAG: (math.radians(30.0), 0.0, 0.0),  # heading
    SensorId.IMU: (0.05, 0.0, 0.0),  # rad/s on the gyro's x axis
}

_SENSOR_UNITS: dict[int, tuple[str, SensorId]] = {
    M.FAILURE_UNIT_SENSOR_GYRO: ("gyro", SensorId.IMU),
    M.FAILURE_UNIT_SENSOR_ACCEL: ("accel", SensorId.IMU),
    M.FAILURE_UNIT_SENSOR_MAG: ("mag", SensorId.MAG),
    M.FAILURE_UNIT_SENSOR_BARO: ("baro", SensorId.BARO),
    M.FAILURE_UNIT_SENSOR_GPS: ("gps", SensorId.POSITION),
}
_TYPE_NAMES = {
    M.FAILURE_TYPE_OK: "ok", M.FAILURE_TYPE_OFF: "off", M.FAILURE_TYPE_STUCK: "stuck",
    M.FAILURE_TYPE_GARBAGE: "garbage", M.FAILURE_TYPE_WRONG: "wrong", M.FAILURE_TYPE_SLOW: "slow",
    M.FAILURE_TYPE_DELAYED: "delayed", M.FAILURE_TYPE_INTERMITTENT: "intermittent",
}


def _int_param(v: float | None) -> int | None:
    if v is None or not math.isfinite(v) or v != int(v) or not -1e6 < v < 1e6:
        return None
    return int(v)


class FailureInjector:
    """The MAV_CMD_INJECT_FAILURE handler for one simulated vehicle."""

    def __init__(self, sim: Simulator, params: ParamTable,
                 say: Callable[[Severity, str], None] | None = None) -> None:
        self.sim = sim
        self.params = params
        self.say = say or (lambda _sev, _text: None)
        self.n_rotors = len(sim.profile.rotors)

    def on_command(self, c, t_us: int) -> Reply:
        """CommandService handler: ``c.p`` holds param1..param7."""
        return self.inject(c.p[0], c.p[1], c.p[2])

    def inject(self, unit_p: float, type_p: float, instance_p: float) -> Reply:
        if self.params.get_int("SYS_FAILURE_EN") != 1:
            return self._refuse(Result.DENIED, "Failure injection disabled (SYS_FAILURE_EN 0)")
        unit, ftype, instance = _int_param(unit_p), _int_param(type_p), _int_param(instance_p)
        if instance is None:
            instance = 0  # unset (NaN): all instances, as PX4's shell default
        if unit is None or ftype not in _TYPE_NAMES:
            return self._refuse(Result.UNSUPPORTED, f"Failure injection: unknown unit/type {unit_p:g}/{type_p:g}")
        if unit == M.FAILURE_UNIT_SYSTEM_MOTOR:
            return self._motor(ftype, instance)
        if unit not in _SENSOR_UNITS:
            return self._refuse(Result.UNSUPPORTED, f"Failure injection: unit {unit} not simulated")
        name, sensor = _SENSOR_UNITS[unit]
        if instance not in (0, 1):
            return self._refuse(Result.DENIED, f"Failure injection: no {name} instance {instance}")
        fault = self._sensor_fault(unit, ftype, sensor)
        if fault is None and ftype != M.FAILURE_TYPE_OK:
            return self._refuse(Result.UNSUPPORTED, f"Failure injection: {name} {_TYPE_NAMES[ftype]} not supported")
        # one failure per sensor at a time: a new one replaces the old (and ok clears it)
        self.sim.clear_sensor_faults(sensor)
        if fault is not None:
            self.sim.add_fault(fault)
        self.say(Severity.WARNING if fault is not None else Severity.INFO,
                 f"Failure injected: {name} {_TYPE_NAMES[ftype]}")
        return Reply(Result.ACCEPTED)

    # ---------------------------------------------------------------- internals
    def _sensor_fault(self, unit: int, ftype: int, sensor: SensorId):
        t = self.sim.t_us
        if ftype == M.FAILURE_TYPE_OFF:
            return SensorDropout(sensor=sensor, start_us=t)
        if ftype == M.FAILURE_TYPE_STUCK:
            return SensorStuck(sensor=sensor, start_us=t)
        if ftype == M.FAILURE_TYPE_GARBAGE:
            return SensorGarbage(sensor=sensor, start_us=t)
        if ftype == M.FAILURE_TYPE_WRONG:
            if unit == M.FAILURE_UNIT_SENSOR_ACCEL:
                return None
            return SensorBiasStep(sensor=sensor, start_us=t, bias=WRONG_OFFSET[sensor])
        if ftype == M.FAILURE_TYPE_SLOW:
            return SensorSlow(sensor=sensor, start_us=t, rate_divisor=SLOW_RATE_DIVISOR)
        if ftype == M.FAILURE_TYPE_DELAYED:
            return SensorDelayed(sensor=sensor, start_us=t, extra_latency_us=round(DELAYED_EXTRA_S * 1e6))
        if ftype == M.FAILURE_TYPE_INTERMITTENT:
            return SensorIntermittent(sensor=sensor, start_us=t,
                                      drop_probability=INTERMITTENT_DROP_PROBABILITY)
        return None

    def _motor(self, ftype: int, instance: int) -> Reply:
        if ftype not in (M.FAILURE_TYPE_OK, M.FAILURE_TYPE_OFF):
            return self._refuse(Result.UNSUPPORTED, f"Failure injection: motor {_TYPE_NAMES[ftype]} not supported")
        if not 0 <= instance <= self.n_rotors:
            return self._refuse(Result.DENIED, f"Failure injection: no motor {instance} (1..{self.n_rotors})")
        rotors = range(self.n_rotors) if instance == 0 else (instance - 1,)
        loss = 1.0 if ftype == M.FAILURE_TYPE_OFF else 0.0
        for i in rotors:
            self.sim.set_rotor_loss(i, loss)
        which = "all motors" if instance == 0 else f"motor {instance}"
        self.say(Severity.WARNING if loss else Severity.INFO, f"Failure injected: {which} {_TYPE_NAMES[ftype]}")
        return Reply(Result.ACCEPTED)

    def _refuse(self, result: Result, text: str) -> Reply:
        self.say(Severity.WARNING, text)
        return Reply(result, text)
