"""What the rerun recording looks like: entity names, colours, the airframe drawing and the
viewer layout (blueprint). See ``quadsitl.log.rerun_log`` for what is logged where.

Frames: the airframe is drawn in body FRD from the rotor positions (metres).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

APPLICATION_ID = "quadsitl"
AXES = ("north", "east", "down")
TRIPLE = ("estimate", "reference", "truth")  # truth last: drawn on top
ENTITIES = (
    "/world/vehicle",
    "/world/vehicle/airframe/arms",
    "/world/vehicle/airframe/rotors",
    "/world/vehicle/airframe/marker",
    "/world/vehicle/thrust",
    "/world/trail",
    "/world/reference/trail",
    "/world/reference/target",
    "/world/wind",
    *(f"/plots/position/{a}" for a in AXES),
    *(f"/plots/velocity/{a}" for a in AXES),
    *(f"/plots/attitude_deg/{a}" for a in ("roll", "pitch", "yaw")),
    "/plots/error",
    "/plots/thrust/rotors",
    "/plots/thrust/total",
    "/plots/wind",
    "/events",
)
_ROTOR_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75))
_CCW = (66, 135, 245)
_CW = (245, 130, 48)


@dataclass(frozen=True, slots=True, kw_only=True)
class Airframe:
    """What is drawn of the vehicle: rotor hubs (FRD, metres), spin and thrust scale."""

    rotor_pos_frd_m: tuple[tuple[float, float, float], ...]
    rotor_ccw: tuple[bool, ...]
    max_thrust_n: float  # a rotor at this thrust draws an arrow one arm long

    @property
    def arm_m(self) -> float:
        return max((math.hypot(p[0], p[1]) for p in self.rotor_pos_frd_m), default=0.25) or 0.25


def airframe_from(vehicle: Any) -> Airframe:
    """An airframe from a ``VehicleModel`` (``yaw_torque_sign``) or a ``VehicleProfile`` (``spin``)."""
    pos, ccw, tmax = [], [], []
    for r in vehicle.rotors:
        pos.append(tuple(float(v) for v in r.pos_frd_m))
        if hasattr(r, "yaw_torque_sign"):
            ccw.append(r.yaw_torque_sign > 0)
        else:
            spin = getattr(r, "spin", "ccw")
            ccw.append(str(getattr(spin, "value", spin)).lower() == "ccw")
        tmax.append(float(getattr(r, "max_thrust_n", 0.0) or 0.0))
    return Airframe(
        rotor_pos_frd_m=tuple(pos), rotor_ccw=tuple(ccw), max_thrust_n=max(tmax, default=0.0) or 1.0
    )


def _family(signal_name: str) -> str:
    """Plot group of a controller signal: the name up to its first underscore (``eta12``,
    ``xi``, ``v``, ``u``)."""
    return signal_name.split("_")[0]


def default_blueprint(
    signal_names: Iterable[str] = (), *, scene_tab: int = 0, plot_tab: int = 0
) -> rrb.Blueprint:
    """The layout the viewer opens on: the 3-D views (whole flight; the airframe up close in
    its body frame) and the events on the left, the plots in tabs on the right. ``scene_tab`` /
    ``plot_tab`` pick the tabs shown first."""

    def ts(origin: str, name: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin=origin, name=name)

    def per_axis(group: str, label: str, axes: Sequence[str] = AXES) -> rrb.Vertical:
        return rrb.Vertical(
            *(ts(f"/plots/{group}/{a}", f"{label} {a}") for a in axes), name=label
        )

    signals: list[rrb.TimeSeriesView] = [ts("/plots/signals", "controller signals")]
    names = list(signal_names)
    if names:  # one plot per signal family (v_*, u_*, xi_*, eta*) reads better than one
        families: dict[str, list[str]] = {}
        for n in names:
            families.setdefault(_family(n), []).append(n)
        signals = [
            rrb.TimeSeriesView(
                origin="/plots/signals",
                contents=[f"/plots/signals/{rr.escape_entity_path_part(n)}" for n in group],
                name=fam,
            )
            for fam, group in families.items()
        ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Tabs(
                    rrb.Spatial3DView(origin="/world", name="scene"),
                    # the airframe in its own (FRD) frame: rotor thrust arrows up close
                    rrb.Spatial3DView(origin="/world/vehicle", name="vehicle"),
                    active_tab=scene_tab,
                ),
                rrb.TextLogView(origin="/events", name="events"),
                row_shares=[3, 1],
            ),
            rrb.Tabs(
                per_axis("position", "position"),
                rrb.Vertical(
                    ts("/plots/error", "tracking error (m)"),
                    ts("/plots/thrust/total", "total thrust (N)"),
                    ts("/plots/thrust/rotors", "rotor thrust (N)"),
                    name="error & thrust",
                ),
                per_axis("velocity", "velocity"),
                per_axis("attitude_deg", "attitude", ("roll", "pitch", "yaw")),
                rrb.Vertical(*signals, name="controller"),
                ts("/plots/wind", "wind (m/s)"),
                active_tab=plot_tab,
            ),
            column_shares=[1, 1],
        ),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        collapse_panels=True,
    )


def log_static_scene(rec: Any, blueprint: rrb.Blueprint, airframe: Airframe | None) -> None:
    """What never changes: the layout, the world's axes and home, the series' names and
    colours, the airframe."""
    rec.send_blueprint(blueprint)
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    # home: north and east, 1 m each, so the scene has a scale and a heading
    rec.log(
        "/world/home",
        rr.Arrows3D(
            origins=[[0.0, 0.0, 0.0]] * 2,
            vectors=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            colors=[(214, 39, 40), (44, 160, 44)],
            labels=["N", "E"],
            radii=[-1.5],
        ),
        static=True,
    )
    names = {
        **{f"/plots/position/{a}": TRIPLE for a in AXES},
        **{f"/plots/velocity/{a}": TRIPLE for a in AXES},
        "/plots/attitude_deg/roll": ("estimate", "truth"),
        "/plots/attitude_deg/pitch": ("estimate", "truth"),
        "/plots/attitude_deg/yaw": TRIPLE,
        "/plots/error": ("along-track", "transverse", "norm"),
        "/plots/thrust/total": ("actual", "commanded"),
        "/plots/wind": AXES,
    }
    palette = {"truth": (31, 119, 180), "reference": (214, 39, 40), "estimate": (44, 160, 44)}
    for path, labels in names.items():
        rec.log(
            path,
            rr.SeriesLines(
                names=list(labels),
                colors=[palette.get(lb, _ROTOR_COLORS[i]) for i, lb in enumerate(labels)],
            ),
            static=True,
        )
    if airframe is not None:
        log_airframe(rec, airframe)


def log_airframe(rec: Any, af: Airframe) -> None:
    """The airframe in body FRD, static under ``/world/vehicle``: arms, rotor discs by spin,
    thrust-arrow origins at the hubs, and a marker of constant screen size."""
    hubs = [np.asarray(p) for p in af.rotor_pos_frd_m]
    rec.log(
        "/world/vehicle/airframe/arms",
        rr.LineStrips3D([[np.zeros(3), h] for h in hubs], colors=[(120, 120, 120)], radii=[-2.5]),
        static=True,
    )
    r = 0.35 * af.arm_m
    ang = np.linspace(0.0, 2.0 * math.pi, 25)
    circles = [np.c_[h[0] + r * np.cos(ang), h[1] + r * np.sin(ang), np.full(25, h[2])] for h in hubs]
    rec.log(
        "/world/vehicle/airframe/rotors",
        rr.LineStrips3D(
            circles,
            colors=[_CCW if c else _CW for c in af.rotor_ccw],
            radii=[-2.0],  # UI points: readable at any zoom
        ),
        static=True,
    )
    rec.log("/world/vehicle", rr.TransformAxes3D(axis_length=0.5 * af.arm_m), static=True)
    rec.log(
        "/world/vehicle/thrust",
        rr.Arrows3D.from_fields(origins=hubs, colors=[(44, 200, 120)] * len(hubs)),
        static=True,
    )
    # a dot of constant screen size, so the vehicle stays visible in a 50 m scene
    rec.log(
        "/world/vehicle/airframe/marker",
        rr.Points3D([[0.0, 0.0, 0.0]], radii=[-5.0], colors=[(255, 255, 255)]),
        static=True,
    )
