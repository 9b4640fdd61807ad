"""The float saturation the plant and the controller share, against NumPy's clip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fara_common.mathutil import all_finite, clip_floats


def test_clip_floats_is_numpys_minimum_of_maximum_to_the_bit() -> None:
    lim = [300.0, 200.0, 0.5]
    rows = [[0.0, -0.0, 0.5], [-0.5, 0.25, -0.25], [1e9, -1e9, math.inf], [-math.inf, 200.0,
            -200.0], [math.nan, 1.0, -math.nan], [300.0000001, -299.9999999, 0.5000001]]
    for row in rows:
        ours = np.array(clip_floats(row, lim))
        ref = np.minimum(np.maximum(np.array(row), -np.array(lim)), np.array(lim))
        np.testing.assert_array_equal(ours, ref)
        assert np.signbit(ours).tolist() == np.signbit(ref).tolist()  # -0.0 kept


def test_clip_floats_refuses_a_length_mismatch() -> None:
    with pytest.raises(ValueError):
        clip_floats([1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 1.0])


def test_all_finite_is_numpys_isfinite_all_on_arrays_and_lists() -> None:
    values = [0.0, -0.0, 1e308, -5e-324, math.nan, math.inf, -math.inf]
    for a in values:
        for b in values:
            v = [1.0, a, b]
            want = bool(np.isfinite(v).all())
            assert all_finite(np.array(v)) is want
            assert all_finite(v) is want
            with np.errstate(over='ignore'):  # 1e308 is inf in float32: that is the case
                single = np.array(v, dtype=np.float32)
            assert all_finite(single) is bool(np.isfinite(single).all())
    assert all_finite([]) and all_finite(np.zeros(0))
    assert all_finite(np.float64(1.0)) and not all_finite(np.array(math.nan))  # 0-d
    assert not all_finite(np.array([[1.0, 2.0], [3.0, math.inf]]))  # any shape
