"""The reference of eq 28: the 1 kHz float path against the array path, to the bit."""

from __future__ import annotations

import numpy as np

from fara_common.trajectory import CosineReference


def test_sample_equals_sample_many_to_the_bit() -> None:
    """``sample`` (floats, the controller's hot path) and ``sample_many`` (arrays) are the same
    operations: a lockstep run and an analysis of its bag must see the same reference."""
    ref = CosineReference(amplitude_rad=(0.5, -0.3, 0.2), omega_rad_s=(0.5, 1.0, 3.7))
    far = np.random.default_rng(0).uniform(-1e3, 1e3, 200)
    t = np.concatenate([np.arange(0, 30, 1e-3)[::97], far])
    many = ref.sample_many(t)
    for k, tk in enumerate(t.tolist()):
        one = ref.sample(tk)
        for field in ('q', 'qd', 'qdd'):
            np.testing.assert_array_equal(getattr(one, field), getattr(many, field)[k])
