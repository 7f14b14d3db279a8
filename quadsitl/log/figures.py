"""Flight-report figures in the papers' style, and a one-page summary of the metrics.

All figures draw from a :class:`~quadsitl.log.series.FlightSeries`; a figure whose data the
source lacks is skipped. Plots are shown z-up (east, north, altitude = −down, a right-handed
frame), like both papers; everything else is NED, SI, angles in degrees on the axes.

- ``path3d.png``          3-D flown path (bold) against the reference (dashed), start as a dot
                          (TFL paper Fig. 2)
- ``position_errors.png`` north/east/down error and along-track / transverse / total error
- ``tfl_fig3.png``        along-path speed η₁₂ and yaw η₂₁ against their references (TFL paper
                          Fig. 3); without TFL's signals, the speed along the reference's
                          direction and the yaw against the reference yaw
- ``thrust.png``          rotor thrusts, total and commanded collective thrust
- ``attitude.png``        roll, pitch, yaw (truth, estimate, reference yaw)
- ``summary.md`` / ``summary.png``  the metrics table
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from quadsitl.log.sample import tracking_errors
from quadsitl.log.series import FlightSeries

FIG3_SIGNALS = ("eta12_speed_m_s", "eta12_ref_m_s", "eta21_yaw_rad", "eta21_ref_rad")


def _title(s: FlightSeries, what: str) -> str:
    name = s.meta.get("scenario") or (Path(s.source).name if s.source else "")
    ctrl = s.meta.get("controller") or _controllers(s)
    return " — ".join(p for p in (what, str(name), str(ctrl)) if p)


def _controllers(s: FlightSeries) -> str:
    if s.controller is None or not len(s.controller):
        return ""
    seen = dict.fromkeys(c for c in s.controller.tolist() if c)
    return "+".join(seen)


def _enu(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return p[:, 1], p[:, 0], -p[:, 2]


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _has(a: np.ndarray | None) -> bool:
    return a is not None and len(a) > 0 and bool(np.isfinite(a).any())


def fig_path3d(s: FlightSeries, path: Path) -> Path | None:
    if not _has(s.pos_ned_m):
        return None
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    ref = s.reference_path_ned_m if _has(s.reference_path_ned_m) else s.ref_pos_ned_m
    if _has(ref) and ref is s.reference_path_ned_m:
        ref = _clip_to(ref, s.pos_ned_m)
    if _has(ref):
        ok = np.isfinite(ref).all(axis=1)
        if np.ptp(ref[ok], axis=0).max() < 1e-6:  # a set point: a line of one point is invisible
            e, n, u = _enu(ref[ok][:1])
            ax.scatter(e, n, u, marker="x", color="tab:red", s=60, label="reference (set point)", depthshade=False)
        else:
            ax.plot(*_enu(ref[ok]), "--", color="tab:red", lw=1.2, label="reference")
    flown = "flown (estimate)" if s.position_is_estimate else "flown"
    ax.plot(*_enu(s.pos_ned_m), "-", color="tab:blue", lw=2.0, label=flown)
    e, n, u = _enu(s.pos_ned_m[:1])
    ax.scatter(e, n, u, color="k", s=30, label="start", depthshade=False)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("altitude (m)")
    _equal_3d(ax, s.pos_ned_m, ref)
    ax.legend(loc="upper left")
    ax.set_title(_title(s, "path"))
    return _save(fig, path)


def _clip_to(ref: np.ndarray, flown: np.ndarray) -> np.ndarray:
    """The part of a long reference near the flight (its box grown by a third, ≥ 2 m)."""
    f = flown[np.isfinite(flown).all(axis=1)]
    if not len(f):
        return ref
    lo, hi = f.min(axis=0), f.max(axis=0)
    grow = np.maximum((hi - lo) / 3.0, 2.0)
    inside = ((ref >= lo - grow) & (ref <= hi + grow)).all(axis=1)
    return ref[inside] if inside.sum() > 1 else ref


def _equal_3d(ax: Any, *arrays: np.ndarray | None) -> None:
    """Equal scale east/north (a path's shape stays true); altitude on its own scale, as in
    the papers' figures, so a flight a few metres up keeps its vertical detail."""
    pts = np.concatenate([a[np.isfinite(a).all(axis=1)] for a in arrays if _has(a)])
    if not len(pts):
        return
    e, n, u = _enu(pts)
    half = max(np.ptp(e), np.ptp(n), 1.0) / 2.0 * 1.08
    ce, cn = (e.max() + e.min()) / 2.0, (n.max() + n.min()) / 2.0
    ax.set_xlim(ce - half, ce + half)
    ax.set_ylim(cn - half, cn + half)
    pad = max(np.ptp(u) * 0.1, 0.5)
    ax.set_zlim(min(u.min() - pad, 0.0), u.max() + pad)


def errors(s: FlightSeries) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(NED error (n,3), along-track, transverse, norm) against the per-sample reference."""
    if not (_has(s.pos_ned_m) and _has(s.ref_pos_ned_m)):
        return None
    ref_vel = s.ref_vel_ned_m_s if s.ref_vel_ned_m_s is not None else np.gradient(
        s.ref_pos_ned_m, s.t_s, axis=0
    )
    along, transverse, norm, _ = tracking_errors(s.pos_ned_m, s.ref_pos_ned_m, ref_vel)
    return s.pos_ned_m - s.ref_pos_ned_m, along, transverse, norm


def fig_position_errors(s: FlightSeries, path: Path) -> Path | None:
    got = errors(s)
    if got is None:
        return None
    e_ned, along, transverse, norm = got
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for i, name in enumerate(("north", "east", "down")):
        axes[i].plot(s.t_s, e_ned[:, i], color="tab:blue")
        axes[i].set_ylabel(f"e_{name} (m)")
        axes[i].grid(alpha=0.3)
    axes[3].plot(s.t_s, transverse, label="transverse", color="tab:red")
    axes[3].plot(s.t_s, along, label="along-track", color="tab:green")
    axes[3].plot(s.t_s, norm, label="|e|", color="k", lw=0.8)
    axes[3].set_ylabel("error (m)")
    axes[3].set_xlabel("t (s)")
    axes[3].legend(loc="upper right")
    axes[3].grid(alpha=0.3)
    what = "estimate − reference, from telemetry" if s.position_is_estimate else "truth − reference"
    axes[0].set_title(_title(s, f"position error ({what})"))
    return _save(fig, path)


def fig3_data(s: FlightSeries) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool] | None:
    """(η₁₂, η₁₂ref, η₂₁, η₂₁ref, from_tfl): TFL's own signals, or an equivalent from states."""
    sig = [s.signal(n) for n in FIG3_SIGNALS]
    if all(_has(v) for v in sig):
        return sig[0], sig[1], sig[2], sig[3], True
    if not (_has(s.vel_ned_m_s) and _has(s.ref_vel_ned_m_s) and _has(s.euler_rad)):
        return None
    ref_speed = np.linalg.norm(s.ref_vel_ned_m_s, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_hat = s.ref_vel_ned_m_s / ref_speed[:, None]
    t_hat[~(ref_speed > 1e-3)] = np.nan
    speed = np.einsum("ij,ij->i", s.vel_ned_m_s, np.nan_to_num(t_hat))
    speed[~(ref_speed > 1e-3)] = np.linalg.norm(s.vel_ned_m_s[~(ref_speed > 1e-3)], axis=1)
    yaw_ref = s.ref_yaw_rad if s.ref_yaw_rad is not None else np.full(len(s), np.nan)
    # unwrapped, so a vehicle turning past ±180° draws a curve, not a saw; the reference is
    # shifted by whole turns to start on the same branch
    yaw = np.unwrap(s.euler_rad[:, 2])
    finite = np.isfinite(yaw_ref)
    if finite.any():
        yaw_ref = yaw_ref.copy()
        yaw_ref[finite] = np.unwrap(yaw_ref[finite])
        k = np.flatnonzero(finite)[0]
        yaw_ref += 2 * np.pi * np.round((yaw[k] - yaw_ref[k]) / (2 * np.pi))
    return speed, ref_speed, yaw, yaw_ref, False


def fig_tfl_fig3(s: FlightSeries, path: Path) -> Path | None:
    got = fig3_data(s)
    if got is None:
        return None
    eta12, eta12_ref, eta21, eta21_ref, from_tfl = got
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(s.t_s, eta12, color="tab:blue", label="η₁₂" if from_tfl else "speed along reference")
    a1.plot(s.t_s, eta12_ref, "--", color="tab:red", label="η₁₂ref" if from_tfl else "reference speed")
    a1.set_ylabel("along-path speed (m/s)")
    a1.legend(loc="upper right")
    a1.grid(alpha=0.3)
    a2.plot(s.t_s, eta21, color="tab:blue", label="η₂₁ (yaw)")
    a2.plot(s.t_s, eta21_ref, "--", color="tab:red", label="η₂₁ref")
    a2.set_ylabel("yaw (rad)")
    a2.set_xlabel("t (s)")
    a2.legend(loc="upper right")
    a2.grid(alpha=0.3)
    a1.set_title(_title(s, "reference vs actual states (TFL Fig. 3)" if from_tfl else "speed and yaw"))
    return _save(fig, path)


def fig_thrust(s: FlightSeries, path: Path) -> Path | None:
    if not (_has(s.rotor_thrust_n) or _has(s.cmd_thrust_n)):
        return None
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    if _has(s.rotor_thrust_n):
        for i in range(s.rotor_thrust_n.shape[1]):
            a1.plot(s.t_s, s.rotor_thrust_n[:, i], lw=1.0, label=f"rotor {i + 1}")
        a2.plot(s.t_s, np.nansum(s.rotor_thrust_n, axis=1), color="tab:blue", label="total (actual)")
    a1.set_ylabel("rotor thrust (N)")
    a1.legend(loc="upper right", ncol=4)
    a1.grid(alpha=0.3)
    if _has(s.cmd_thrust_n):
        a2.plot(s.t_s, s.cmd_thrust_n, "--", color="tab:red", label="commanded")
    weight = s.meta.get("weight_n")
    if isinstance(weight, (int, float)):
        a2.axhline(weight, color="0.5", lw=0.8, label="weight")
    a2.set_ylabel("collective thrust (N)")
    a2.set_xlabel("t (s)")
    a2.legend(loc="upper right")
    a2.grid(alpha=0.3)
    a1.set_title(_title(s, "thrust"))
    return _save(fig, path)


def fig_attitude(s: FlightSeries, path: Path) -> Path | None:
    if not _has(s.euler_rad):
        return None
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, name in enumerate(("roll", "pitch", "yaw")):
        axes[i].plot(s.t_s, np.degrees(s.euler_rad[:, i]), color="tab:blue", label="truth")
        if _has(s.est_euler_rad):
            axes[i].plot(s.t_s, np.degrees(s.est_euler_rad[:, i]), ":", color="tab:green", label="estimate")
        if i == 2 and _has(s.ref_yaw_rad):
            axes[i].plot(s.t_s, np.degrees(s.ref_yaw_rad), "--", color="tab:red", label="reference")
        axes[i].set_ylabel(f"{name} (deg)")
        axes[i].grid(alpha=0.3)
        axes[i].legend(loc="upper right")
    axes[2].set_xlabel("t (s)")
    axes[0].set_title(_title(s, "attitude"))
    return _save(fig, path)


# ------------------------------------------------------------------------------ metrics


def _rms(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if len(a) else math.nan


def _max(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if len(a) else math.nan


def _last(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(a[-1]) if len(a) else math.nan


def metrics(s: FlightSeries, *, after_s: float = 0.0) -> list[tuple[str, str]]:
    """(name, formatted value) rows computed from the series, samples before ``after_s`` left out."""
    rows: list[tuple[str, str]] = []
    if not len(s):
        return [("samples", "0")]
    keep = s.t_s >= after_s
    rows.append(("duration", f"{s.t_s[-1] - s.t_s[0]:.2f} s ({len(s)} samples)"))
    if s.position_is_estimate:
        rows.append(("position source", "the vehicle's estimate (telemetry), not the truth"))
    if after_s:
        rows.append(("metrics from", f"t ≥ {after_s:g} s"))
    got = errors(s)
    if got is not None:
        _, along, transverse, norm = (g[keep] for g in got)
        rows += [
            ("position error RMS / max / final", f"{_rms(norm):.3f} / {_max(norm):.3f} / {_last(norm):.3f} m"),
            ("transverse error RMS / max", f"{_rms(transverse):.3f} / {_max(transverse):.3f} m"),
        ]
        lam, lam_ref = s.signal("eta11_lambda_m"), s.signal("eta11_ref_m")
        if _has(lam) and _has(lam_ref):  # TFL: arc length against its along-path reference
            d = (lam - lam_ref)[keep]
            rows.append(("along-path error η₁₁ − η₁₁ref RMS / max", f"{_rms(d):.3f} / {_max(d):.3f} m"))
        elif _reference_moves(s):
            rows.append(("along-track error RMS / max", f"{_rms(along):.3f} / {_max(along):.3f} m"))
        else:
            rows.append(("along-track error", "— (the reference point does not move)"))
    f3 = fig3_data(s)
    if f3 is not None:
        eta12, eta12_ref, eta21, eta21_ref, from_tfl = f3
        label = "η₁₂ speed" if from_tfl else "along-reference speed"
        rows.append((f"{label} error RMS", f"{_rms((eta12 - eta12_ref)[keep]):.3f} m/s"))
        dyaw = np.angle(np.exp(1j * (eta21 - eta21_ref)))[keep]
        rows.append(("yaw error RMS / max", f"{math.degrees(_rms(dyaw)):.2f} / {math.degrees(_max(dyaw)):.2f} deg"))
    if _has(s.euler_rad):
        r, p = s.euler_rad[keep, 0], s.euler_rad[keep, 1]
        tilt = np.arccos(np.clip(np.cos(r) * np.cos(p), -1.0, 1.0))
        rows.append(("max tilt", f"{math.degrees(_max(tilt)):.1f} deg"))
    if _has(s.rotor_thrust_n):
        thrust = s.rotor_thrust_n[keep]
        thrust = thrust[np.isfinite(thrust)]  # none when the recording ends before ``after_s``
        rows.append(("rotor thrust min / max", f"{thrust.min():.2f} / {thrust.max():.2f} N" if thrust.size else "nan"))
    if _has(s.wind_ned_m_s):
        rows.append(("max wind speed", f"{np.nanmax(np.linalg.norm(s.wind_ned_m_s, axis=1)):.2f} m/s"))
    ctrl = _controllers(s)
    if ctrl:
        rows.append(("controller", ctrl))
    for k, v in _fly_metrics(s).items():
        rows.append((f"fly: {k}", f"{v:.4g}" if isinstance(v, float) else str(v)))
    warn = [e for e in s.events if e[1] in ("WARN", "ERROR", "CRITICAL")]
    rows.append(("events (warnings)", f"{len(s.events)} ({len(warn)})"))
    return rows


def _reference_moves(s: FlightSeries) -> bool:
    v = s.ref_vel_ned_m_s
    if v is None and _has(s.ref_pos_ned_m):
        return bool(np.nanmax(np.ptp(s.ref_pos_ned_m, axis=0)) > 1e-6)
    return v is not None and bool((np.linalg.norm(v, axis=1) > 1e-3).any())


_NOT_METRICS = {"scenario", "controller", "seed", "fly_json", "metrics", "weight_n"}


def _fly_metrics(s: FlightSeries) -> dict[str, Any]:
    """The runtime's own scores: ``meta["metrics"]``, a fly JSON's, or the scalar meta items
    (``quadsitl fly`` passes its metrics dict as the series' meta)."""
    out: dict[str, Any] = {}
    fly = s.meta.get("fly_json")
    for source in (
        s.meta.get("metrics"),
        fly.get("metrics") if isinstance(fly, dict) and isinstance(fly.get("metrics"), dict) else fly,
        {k: v for k, v in s.meta.items() if k not in _NOT_METRICS},
    ):
        if isinstance(source, dict):
            for k, v in source.items():
                if k not in _NOT_METRICS and isinstance(v, (int, float, str, bool)) and k not in out:
                    out[k] = v
    return out


def write_summary(s: FlightSeries, out_dir: Path, *, after_s: float = 0.0) -> list[Path]:
    rows = metrics(s, after_s=after_s)
    title = _title(s, "flight summary")
    md = [f"# {title}", "", "| metric | value |", "|---|---|"]
    md += [f"| {k} | {v} |" for k, v in rows]
    if s.events:
        md += ["", "## Events", ""]
        md += [f"- {t:8.3f} s  {lvl:<5} {text}" for t, lvl, text in s.events[:60]]
        if len(s.events) > 60:
            md.append(f"- … {len(s.events) - 60} more")
    md_path = out_dir / "summary.md"
    md_path.write_text("\n".join(md) + "\n")
    fig = plt.figure(figsize=(8.27, 11.69))  # A4 portrait: one page
    fig.text(0.06, 0.96, title, fontsize=13, weight="bold", va="top")
    height = min(0.022 * (len(rows) + 1), 0.62)
    ax = fig.add_axes((0.06, 0.93 - height, 0.88, height))
    ax.axis("off")
    table = ax.table(
        cellText=[list(r) for r in rows],
        colLabels=["metric", "value"],
        bbox=(0.0, 0.0, 1.0, 1.0),
        cellLoc="left",
        colWidths=[0.5, 0.5],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    n_ev = 14
    lines = [f"{t:8.3f} s  {lvl:<5} {text[:110]}" for t, lvl, text in s.events[:n_ev]]
    if len(s.events) > n_ev:
        lines.append(f"… {len(s.events) - n_ev} more in summary.md")
    top = 0.91 - height
    fig.text(0.06, top, "events\n" + ("\n".join(lines) if lines else "(none)"), family="monospace", fontsize=7.5, va="top")
    _summary_plots(fig, s, top - 0.012 * (len(lines) + 2) - 0.03, after_s)
    png_path = out_dir / "summary.png"
    fig.savefig(png_path, dpi=100)
    plt.close(fig)
    return [md_path, png_path]


def _summary_plots(fig: Any, s: FlightSeries, top: float, after_s: float) -> None:
    """The flight at a glance under the table: top view of the path, error against time."""
    h = top - 0.06
    if h < 0.12 or not _has(s.pos_ned_m):
        return
    ax1 = fig.add_axes((0.08, 0.05, 0.38, h))
    ref = s.reference_path_ned_m if _has(s.reference_path_ned_m) else s.ref_pos_ned_m
    if _has(ref):
        ref = _clip_to(ref, s.pos_ned_m) if ref is s.reference_path_ned_m else ref
        ax1.plot(ref[:, 1], ref[:, 0], "--", color="tab:red", lw=1.0, label="reference")
    ax1.plot(s.pos_ned_m[:, 1], s.pos_ned_m[:, 0], color="tab:blue", lw=1.5, label="flown")
    ax1.plot(s.pos_ned_m[0, 1], s.pos_ned_m[0, 0], "ko", ms=4)
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_xlabel("east (m)")
    ax1.set_ylabel("north (m)")
    ax1.set_title("top view", fontsize=9)
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    got = errors(s)
    if got is None:
        return
    ax2 = fig.add_axes((0.58, 0.05, 0.36, h))
    ax2.semilogy(s.t_s, np.maximum(got[3], 1e-6), color="k", lw=1.0, label="|e|")
    ax2.semilogy(s.t_s, np.maximum(got[2], 1e-6), color="tab:red", lw=0.8, label="transverse")
    if after_s:
        ax2.axvline(after_s, color="0.5", lw=0.8, ls=":", label="metrics from")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("position error (m)")
    ax2.set_title("error (log scale)", fontsize=9)
    ax2.legend(fontsize=7)
    ax2.grid(alpha=0.3, which="both")


def write_report(s: FlightSeries, out_dir: str | Path, *, after_s: float = 0.0) -> list[Path]:
    """All figures the series allows, and the summary; returns the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fn in (
        ("path3d.png", fig_path3d),
        ("position_errors.png", fig_position_errors),
        ("tfl_fig3.png", fig_tfl_fig3),
        ("thrust.png", fig_thrust),
        ("attitude.png", fig_attitude),
    ):
        p = fn(s, out / name)
        if p is not None:
            written.append(p)
    written += write_summary(s, out, after_s=after_s)
    return written


def plot_fig3(series: Any, path: str | Path) -> Path | None:
    """What ``quadsitl fly --plot FILE.png`` calls: the TFL Fig. 3 plot of a series (a
    ``FlightSeries`` or a ``SeriesRecorder``). Returns None if the run has nothing to plot."""
    s = series.to_series() if hasattr(series, "to_series") else series
    return fig_tfl_fig3(s, Path(path))
