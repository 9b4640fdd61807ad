"""JointSelector's finiteness check (written on floats for speed) drops every NaN and Inf."""

from __future__ import annotations

import math

from fara_common.joints import NON_FINITE, JointSelector


def test_any_non_finite_value_drops_the_message() -> None:
    sel = JointSelector(['joint1', 'joint2', 'joint3'])
    names = ['joint1', 'joint2', 'joint3']
    ok = [0.1, -0.0, 3.0]
    for bad in (math.nan, math.inf, -math.inf):
        for j in range(3):
            row = list(ok)
            row[j] = bad
            assert sel.state(names, row, ok, []) == NON_FINITE
            assert sel.state(names, ok, row, []) == NON_FINITE
            assert sel.values(names, row) == NON_FINITE
    picked = sel.state(names, ok, ok, [math.nan] * 3)  # effort may be NaN (no sensing)
    assert not isinstance(picked, str) and picked.position.tolist() == ok
