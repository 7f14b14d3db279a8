"""Campaign figures (PNG, matplotlib Agg), one set per part:

- ``cdf_<part>.png``: the empirical CDF of the RMS position error (transverse on paths) of
  each controller, over the flights that flew; crashes end the curve below 1;
- ``paired_<part>.png``: each controller's RMS error against the first's, sample by sample
  (same seed and noise), crashes drawn at the top / right edge;
- ``map_<part>.png``: RMS error (colour) and crashes (red ×) over two chosen columns, e.g.
  the wind speed and the tilt demand, one panel per controller.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.colors import LogNorm


def _err(r: Mapping[str, Any]) -> float | None:
    v = r.get("rms_pos_err_m")
    return v if r.get("status") == "ok" and v is not None and math.isfinite(v) and v > 0 else None


def _number(v: Any) -> float | None:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)) and math.isfinite(v):
        return float(v)
    return None


def numeric_columns(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> list[str]:
    return [c for c in columns if any(_number(r.get(c)) is not None for r in rows)
            and not all(isinstance(r.get(c), bool) for r in rows if r.get(c) is not None)]


def plot_part(rows: Sequence[Mapping[str, Any]], part: str, controllers: Sequence[str], out_dir: Path,
              map_axes: tuple[str, str] | None) -> list[Path]:
    rows = [r for r in rows if r["part"] == part]
    by_ctrl = {c: {int(r["sample"]): r for r in rows if r["controller"] == c} for c in controllers}
    written = [_cdf(by_ctrl, part, out_dir)]
    if len(controllers) > 1:
        written.append(_paired(by_ctrl, controllers, part, out_dir))
    if map_axes is not None:
        written.append(_map(by_ctrl, map_axes, part, out_dir))
    return [w for w in written if w is not None]


def _cdf(by_ctrl: Mapping[str, Mapping[int, Mapping]], part: str, out_dir: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for c, rs in by_ctrl.items():
        errs = sorted(e for e in (_err(r) for r in rs.values()) if e is not None)
        if not rs:
            continue
        n = len(rs)
        ax.step(errs, [(i + 1) / n for i in range(len(errs))], where="post", label=f"{c} ({len(errs)}/{n} flew)")
    ax.set_xscale("log")
    ax.set_xlabel("RMS position error (m)")
    ax.set_ylabel("fraction of flights")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"{part}: error CDF per controller")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return _save(fig, out_dir / f"cdf_{part}.png")


def _paired(by_ctrl: Mapping[str, Mapping[int, Mapping]], controllers: Sequence[str], part: str,
            out_dir: Path) -> Path:
    ref_name = controllers[0]
    ref = by_ctrl[ref_name]
    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    top = max([e for rs in by_ctrl.values() for e in (_err(r) for r in rs.values()) if e is not None] or [1.0]) * 3
    bottom = min([e for rs in by_ctrl.values() for e in (_err(r) for r in rs.values()) if e is not None] or [1e-3]) / 3
    for c in controllers[1:]:
        xs, ys = [], []
        for s, a in ref.items():
            b = by_ctrl[c].get(s)
            if b is None:
                continue
            xs.append(_err(a) or top)
            ys.append(_err(b) or top)
        ax.scatter(xs, ys, s=14, label=f"{c} vs {ref_name}")
    ax.plot([bottom, top], [bottom, top], "k--", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(bottom, top * 1.2)
    ax.set_ylim(bottom, top * 1.2)
    ax.set_xlabel(f"{ref_name} RMS error (m); crashed at the right edge")
    ax.set_ylabel("other RMS error (m); crashed at the top")
    ax.set_title(f"{part}: paired, same sample and noise")
    ax.legend()
    return _save(fig, out_dir / f"paired_{part}.png")


def _map(by_ctrl: Mapping[str, Mapping[int, Mapping]], axes: tuple[str, str], part: str,
         out_dir: Path) -> Path | None:
    xk, yk = axes
    rows = [r for rs in by_ctrl.values() for r in rs.values()]
    if not any(_number(r.get(xk)) is not None and _number(r.get(yk)) is not None for r in rows):
        return None
    errs = [e for e in (_err(r) for r in rows) if e is not None]
    norm = LogNorm(vmin=min(errs), vmax=max(errs)) if errs and min(errs) < max(errs) else None
    n = len(by_ctrl)
    fig, axs = plt.subplots(1, n, figsize=(4.6 * n, 4.0), squeeze=False, sharex=True, sharey=True)
    sc = None
    for ax, (c, rs) in zip(axs[0], by_ctrl.items()):
        ok = [(r, _err(r)) for r in rs.values() if _number(r.get(xk)) is not None and _number(r.get(yk)) is not None]
        flew = [(r, e) for r, e in ok if e is not None]
        bad = [r for r, e in ok if e is None]
        if flew:
            sc = ax.scatter([_number(r[xk]) for r, _ in flew], [_number(r[yk]) for r, _ in flew],
                            c=[e for _, e in flew], norm=norm, cmap="viridis", s=18)
        if bad:
            ax.scatter([_number(r[xk]) for r in bad], [_number(r[yk]) for r in bad], marker="x", c="red",
                       s=40, zorder=3, label="crash / error")
            ax.legend(loc="best", fontsize=8, framealpha=0.5)
        ax.set_title(c)
        ax.set_xlabel(xk)
        ax.grid(True, alpha=0.3)
    axs[0][0].set_ylabel(yk)
    if sc is not None:
        fig.colorbar(sc, ax=axs[0].tolist(), label="RMS position error (m)")
    fig.suptitle(f"{part}: error and crashes over {xk} × {yk}")
    return _save(fig, out_dir / f"map_{part}.png")


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
