"""Transverse frame of a path from its tangent and the vertical (not Frenet), NED.

t = σ′/|σ′|, n₁ = (e_d × σ′)/|σ′_h| (horizontal, to the right of the direction of travel),
n₂ = t × n₁ (in the vertical plane through t, pointing down-ish). (t, n₁, n₂) is right-handed
like FRD. Defined wherever the tangent is not vertical, including at inflection points, where
the Frenet normal is not.
"""

from __future__ import annotations

import math

from mission.paths.curves import Vec3


def frame(d1: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """(t, n₁, n₂) from σ′ (any non-vertical tangent vector)."""
    x, y, z = d1
    h = math.hypot(x, y)
    n = math.sqrt(h * h + z * z)
    t = (x / n, y / n, z / n)
    n1 = (-y / h, x / h, 0.0)
    n2 = (t[1] * n1[2] - t[2] * n1[1], t[2] * n1[0] - t[0] * n1[2], t[0] * n1[1] - t[1] * n1[0])
    return t, n1, n2
