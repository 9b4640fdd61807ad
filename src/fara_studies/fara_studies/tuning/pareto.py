"""Pareto fronts of two minimised objectives (plain Python, no ROS import).

A point is ``(f1, f2)`` (here worst-joint RMSE in rad and chattering in N m per step).
``a`` dominates ``b`` if it is no worse in both and better in one. The front is the set of
points no other point dominates (of equal points the first is kept), sorted by f1.

- :func:`knee`: the front point closest to the ideal corner ``(min f1, min f2)`` of the
  front, each objective on a log10 scale normalised to the front's range (defined for any
  front size; the objectives span decades, so a linear scale would pick an extreme);
- :func:`spread`: at most ``n`` front points, the given ones first, the rest filling the
  largest gaps along the front;
- :func:`coverage`: the fraction of B's points that some point of A weakly dominates (A
  better or equal in both objectives), Zitzler's C(A, B); ``C(A, B) = 1, C(B, A) < 1``: A's
  front is at least as good everywhere B's is defined.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

Point = tuple[float, float]


def dominates(a: Point, b: Point) -> bool:
    return a[0] <= b[0] and a[1] <= b[1] and (a[0] < b[0] or a[1] < b[1])


def front(points: Sequence[Point]) -> list[int]:
    """Indices of the non-dominated points, sorted by f1 (then f2)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1], i))
    out: list[int] = []
    best_f2 = math.inf
    for i in order:
        if points[i][1] < best_f2:
            out.append(i)
            best_f2 = points[i][1]
    return out


def _logs(points: Sequence[Point]) -> list[tuple[float, float]]:
    return [(math.log10(max(p[0], 1e-300)), math.log10(max(p[1], 1e-300))) for p in points]


def knee(points: Sequence[Point]) -> int:
    """Index (into ``points``, a front) of the knee; see the module docstring."""
    if not points:
        raise ValueError('an empty front has no knee')
    logs = _logs(points)
    lo = [min(v[k] for v in logs) for k in (0, 1)]
    span = [max(v[k] for v in logs) - lo[k] or 1.0 for k in (0, 1)]
    dist = [math.hypot((v[0] - lo[0]) / span[0], (v[1] - lo[1]) / span[1]) for v in logs]
    return min(range(len(points)), key=lambda i: (dist[i], i))


def spread(n_front: int, n: int, first: Sequence[int] = ()) -> list[int]:
    """Up to ``n`` positions in a front of ``n_front`` points (sorted): ``first`` (no repeats),
    then, one at a time, the position farthest from every chosen one (the lowest of a tie;
    with nothing chosen yet, the two ends), so the picks cover the front evenly."""
    if n_front <= n:
        return list(range(n_front))
    chosen: list[int] = []
    for i in [*first, 0, n_front - 1]:
        if 0 <= i < n_front and i not in chosen and len(chosen) < n:
            chosen.append(i)
    while len(chosen) < n:
        gap = {i: min(abs(i - c) for c in chosen) for i in range(n_front) if i not in chosen}
        chosen.append(max(gap, key=lambda i: (gap[i], -i)))
    return sorted(chosen)


def coverage(a: Sequence[Point], b: Sequence[Point]) -> float | None:
    """C(A, B) (module docstring); None if B is empty."""
    if not b:
        return None
    covered = sum(any(p[0] <= q[0] and p[1] <= q[1] for p in a) for q in b)
    return covered / len(b)
