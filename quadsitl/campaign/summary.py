"""What a campaign says: per part and controller, crash rate, error percentiles, and the paired
comparison of each controller against the first (same sample, same seed, same noise).

Error percentiles are over the flights that flew (no crash, no error); a crash is counted in
the crash rate, not in the percentiles. In the paired comparison a crash or error loses
against a flight that flew, both failing is a draw (½), and the median ratio of RMS errors is
over the pairs where both flew. Pure: rows in, numbers out (``summary_markdown`` for text).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

PERCENTILES = (50, 90, 99)


def _flew(r: Mapping[str, Any]) -> bool:
    return r.get("status") == "ok"


def _stats(values: Sequence[float]) -> dict[str, float | None]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {**{f"p{p}": None for p in PERCENTILES}, "worst": None}
    return {**{f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES}, "worst": float(v.max())}


def _finite(x: Any) -> bool:
    return x is not None and math.isfinite(x)


def _paired(ref: Mapping[int, Mapping], other: Mapping[int, Mapping]) -> dict[str, Any]:
    wins, pairs, ratios = 0.0, 0, []
    for sample, a in ref.items():
        b = other.get(sample)
        if b is None:
            continue
        fa, fb = _flew(a), _flew(b)
        if fa and fb:
            ea, eb = a["rms_pos_err_m"], b["rms_pos_err_m"]
            if not (_finite(ea) and _finite(eb)):
                continue  # flown, but no error to compare (a flight shorter than its metrics window)
            pairs += 1
            wins += 1.0 if eb < ea else (0.5 if eb == ea else 0.0)
            if ea > 0:
                ratios.append(eb / ea)
            continue
        pairs += 1
        if fb:
            wins += 1.0
        elif not fa:
            wins += 0.5
    return {"pairs": pairs, "win_rate": wins / pairs if pairs else None,
            "median_ratio": float(np.median(ratios)) if ratios else None}


def summarise(rows: Sequence[Mapping[str, Any]], controllers_by_part: Mapping[str, Sequence[str]]) -> list[dict]:
    """One entry per (part, controller), parts and controllers in the campaign's order."""
    out = []
    for part, controllers in controllers_by_part.items():
        by_ctrl: dict[str, dict[int, Mapping]] = {c: {} for c in controllers}
        for r in rows:
            if r["part"] == part and r["controller"] in by_ctrl:
                by_ctrl[r["controller"]][int(r["sample"])] = r
        ref = by_ctrl[controllers[0]] if controllers else {}
        for c in controllers:
            rs = list(by_ctrl[c].values())
            flew = [r for r in rs if _flew(r)]
            entry: dict[str, Any] = {
                "part": part, "controller": c, "flights": len(rs),
                "crashes": sum(r.get("status") == "crashed" for r in rs),
                "errors": sum(r.get("status") == "error" for r in rs),
                "rms_pos_err_m": _stats([r.get("rms_pos_err_m") for r in flew]),
                "max_pos_err_m": _stats([r.get("max_pos_err_m") for r in flew]),
            }
            entry["crash_rate"] = (entry["crashes"] + entry["errors"]) / len(rs) if rs else None
            tr = [r.get("rms_transverse_err_m") for r in flew if r.get("rms_transverse_err_m") is not None]
            if tr:
                entry["rms_transverse_err_m"] = _stats(tr)
            if c != controllers[0]:
                entry["vs"] = controllers[0]
                entry.update(_paired(ref, by_ctrl[c]))
            out.append(entry)
    return out


def _f(x: float | None, fmt: str = "{:.3f}") -> str:
    return "–" if x is None else fmt.format(x)


def summary_markdown(entries: Sequence[Mapping[str, Any]]) -> str:
    head = ("| part | controller | flights | crash rate | RMS err p50 / p90 / p99 / worst (m) | "
            "max err p50 / p90 / p99 / worst (m) | transverse RMS p50 / worst (m) | vs | win rate | median RMS ratio |")
    lines = [head, "|" + "|".join("---" for _ in range(10)) + "|"]
    for e in entries:
        rms, mx = e["rms_pos_err_m"], e["max_pos_err_m"]
        tr = e.get("rms_transverse_err_m")
        lines.append(
            f"| {e['part']} | {e['controller']} | {e['flights']} | {_f(e['crash_rate'], '{:.0%}')} "
            f"({e['crashes']} crashed, {e['errors']} errors) | "
            + " / ".join(_f(rms[k]) for k in ("p50", "p90", "p99", "worst")) + " | "
            + " / ".join(_f(mx[k]) for k in ("p50", "p90", "p99", "worst")) + " | "
            + (f"{_f(tr['p50'])} / {_f(tr['worst'])}" if tr else "–") + " | "
            + f"{e.get('vs', '–')} | {_f(e.get('win_rate'), '{:.0%}')} | {_f(e.get('median_ratio'), '{:.2f}')} |"
        )
    return "\n".join(lines) + "\n"
