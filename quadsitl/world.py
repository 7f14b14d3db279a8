"""World files for the daemon (``quadsitl up --world FILE.yaml``): the simulated world it
starts in — wind, faults and the sensors' noise scale.

```yaml
wind:                               # the scenario format's wind section (same keys, same checks)
  steady_ned_m_s: [0, 3, 0]         #   NED m/s: the air moves east at 3 m/s
  gusts: [{start_s: 30, duration_s: 4, peak_ned_m_s: [2, 0, 0]}]
  dryden: {intensity_m_s: 0.5}
faults:                             # the scenario format's faults section
  - {kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.2, start_s: 0}
  - {kind: sensor_dropout, sensor: position, start_s: 60, end_s: 70}
sensor_noise_scale: 1.0             # × every noise σ, bias walk and drift of the profile (0: none)
```

Times (``start_s``, ``end_s``) are simulated seconds since the daemon booted. The ``wind`` and
``faults`` sections are parsed by the scenario loader's own functions
(``quadsitl.scenario.wind_from_mapping``, ``faults_from_list``), so a world file and a
scenario accept and refuse exactly the same things, with the same messages. The world is the
base the ``SIM_*`` parameters act on (``quadsitl.runtime.sim_params``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from firmware_sim.bus import Fault
from firmware_sim.environment import WindConfig
from qsconfig import from_mapping, load_yaml
from quadsitl.scenario import faults_from_list, wind_from_mapping, with_source

MAX_NOISE_SCALE = 10.0


@dataclass(frozen=True, slots=True, kw_only=True)
class WorldFile:
    """The file as written (validated shape); ``World`` is the resolved form."""

    wind: dict = field(default_factory=dict)
    faults: tuple[dict, ...] = ()
    sensor_noise_scale: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.sensor_noise_scale <= MAX_NOISE_SCALE:
            raise ValueError(f"sensor_noise_scale: must be in [0, {MAX_NOISE_SCALE:g}]")


@dataclass(frozen=True, slots=True, kw_only=True)
class World:
    source: str | None = None  # the file it came from (None: still air, healthy sensors)
    wind: WindConfig = field(default_factory=WindConfig)
    faults: tuple[Fault, ...] = ()
    sensor_noise_scale: float = 1.0


def load_world(path: str | Path, n_rotors: int) -> World:
    """Load and validate a world file for a vehicle of ``n_rotors``; every error is a
    SchemaError naming the file and the key."""
    p = Path(path)

    def build() -> World:
        f = from_mapping(WorldFile, load_yaml(p), "")
        return World(source=str(p), wind=wind_from_mapping(f.wind),
                     faults=faults_from_list(f.faults, n_rotors),
                     sensor_noise_scale=f.sensor_noise_scale)

    return with_source(p, build)
