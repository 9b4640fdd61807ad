"""Scalar helpers of the compiled kernels: the paper's signed power and the sign function.

Kernels work joint by joint on floats (a 3-vector is three floats, never an array temporary),
so these take and return floats.
"""

from __future__ import annotations

from math import copysign

from fara_common.compiled import kernel


@kernel
def sign(x: float) -> float:
    """``sign(x)``: 1, -1, or 0 for x = 0 (and for NaN)."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


@kernel
def sig(x: float, a: float) -> float:
    """Signed power ``sig(x)^a = |x|^a sign(x)``, the paper's ``[x]^a``; ``sig(x)^0 =
    sign(x)`` (with ``sign(0) = 0``), as in Psi2 of eq 9."""
    if a == 0.0:
        return sign(x)
    return copysign(abs(x) ** a, x)
