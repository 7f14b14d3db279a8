"""GPI design's own transfer-function conversions equal scipy.signal's, bit for bit: the
design no longer imports scipy.signal (about a second at every daemon or flight start)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from quadsitl.control.gpi.design import _ss2tf, _tf2ss


@pytest.mark.parametrize("order", range(1, 9))
def test_tf2ss_and_ss2tf_equal_scipy_for_every_proper_transfer_function(order: int) -> None:
    rng = np.random.default_rng(order)
    for num_order in range(order + 1):
        den = np.concatenate(([rng.uniform(0.5, 2.0)], rng.normal(size=order)))
        num = rng.normal(size=num_order + 1)
        ours, ref = _tf2ss(num, den), signal.tf2ss(num, den)
        assert all(np.array_equal(x, y) for x, y in zip(ours, ref, strict=True))
        a, b, c, d = ref
        num_back, den_back = _ss2tf(a, b, c, float(d[0, 0]))
        ref_num, ref_den = signal.ss2tf(a, b, c, d)
        assert np.array_equal(num_back, ref_num[0]) and np.array_equal(den_back, ref_den)


def test_an_improper_transfer_function_is_refused() -> None:
    with pytest.raises(ValueError, match="improper"):
        _tf2ss([1.0, 2.0, 3.0], [1.0, 1.0])
