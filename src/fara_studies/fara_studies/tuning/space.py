"""The search space of each law, derived from its parameter declarations (no ROS import).

Every declared field of a law's gains dataclass (:data:`fara_controller.config.GAIN_GROUPS`,
made with :func:`fara_common.parameters.param`) is searched, within its declared bounds:

- a quantity with a unit (a gain, or the proposed law's guard epsilon) is searched on a **log
  scale**: from the declared lower bound if it is positive (epsilon ``[1e-9, 1]``, NFTSMC psi4
  ``[1e-6, 1e4]``: the whole declared range), else (``(0, high]``) from
  ``high * 10**-LOG_DECADES`` up to the declared ceiling ``high``. The ceilings are safety
  bounds (``fara_common.limits``: 1e4 for a gain, 1e6 for the PD's kp), not tuning limits, so
  the search covers LOG_DECADES = 7 decades below them: ``[1e-3, 1e4]`` for most gains,
  ``[0.1, 1e6]`` for kp. The paper's smallest printed gain is 0.2 and no gain of these laws
  acts measurably at 1e-3 over a 10 s run (its term is below 1e-3 of the others at the errors
  that occur), so the floor lets the search switch a term off without spending the budget on
  values that all behave alike;
- a dimensionless field (an exponent: mu1, rho1, rho2) is searched on a **linear scale** over
  its declared interval, an open end pulled in by OPEN_MARGIN of the interval (mu1 in
  ``(1, 3]`` is searched over ``[1.002, 3]``);
- NFTSMC's odd integers q and p enter only through q/p, with the rule 1 < q/p < 2 of its
  ``__post_init__``: they are one categorical dimension over the distinct ratios of odd pairs
  with ``p <= PAIR_P_MAX`` (9 ratios from 11/9 = 1.22 to 17/9 = 1.89), each pair inside the
  declared ``[1, 99]`` and accepted by :class:`NftsmcGains` itself.

Every searched interval lies inside its declaration (a test checks). The observer gains
(xi1, xi2, gamma of eq 9) are not searched: every law that uses the observer gets the same
one, Table 2's, so a front compares control laws, not observer tunings.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
import math
from typing import Any

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, check_spec, specs
from fara_controller.config import GAIN_GROUPS

LOG_DECADES = 7
"""Decades below a declared ceiling that a gain with an open zero lower bound is searched."""
OPEN_MARGIN = 1e-3
"""Fraction of a linear interval by which an open (exclusive) end is pulled in."""
PAIR_P_MAX = 9
"""Largest denominator p of NFTSMC's q/p pairs."""


@dataclass(frozen=True)
class Dimension:
    """One searched parameter: ``[low, high]`` (log or linear), or ``choices``."""

    name: str
    """The field name (``kappa1``); the controller parameter is ``LAW.name``."""
    low: float
    high: float
    log: bool
    declared: str
    """The declaration's rule, e.g. ``in (0, 10000]``."""
    choices: tuple[str, ...] = ()
    """Categorical only (NFTSMC ``q/p``): the values as ``'q/p'`` strings."""

    @property
    def scale(self) -> str:
        if self.choices:
            return 'categorical'
        return 'log' if self.log else 'linear'

    def text(self) -> str:
        """The searched range in words, for the report."""
        if self.choices:
            return ', '.join(self.choices)
        return f'[{self.low:.4g}, {self.high:.4g}] ({self.scale})'


def _interval(spec: ParamSpec) -> Dimension:
    if spec.low is None or spec.high is None:
        raise DomainError(f'{spec.name}: a searched parameter must declare both bounds')
    lo, hi = float(spec.low), float(spec.high)
    if spec.unit:  # a gain or threshold: positive, searched over decades
        if lo < 0 or (lo == 0 and not spec.low_open):
            raise DomainError(f'{spec.name}: a log-scale search needs a positive range, '
                              f'declared {spec.interval_text()}')
        low = lo if lo > 0 else hi * 10.0 ** -LOG_DECADES
        high = hi
        if spec.high_open:
            high = hi * (low / hi) ** OPEN_MARGIN  # pulled in by a fraction of the decades
        if lo > 0 and spec.low_open:
            low = lo * (hi / lo) ** OPEN_MARGIN
        return Dimension(spec.name, low, high, True, spec.rule_text())
    margin = OPEN_MARGIN * (hi - lo)
    return Dimension(spec.name, lo + margin if spec.low_open else lo,
                     hi - margin if spec.high_open else hi, False, spec.rule_text())


def _ratio_pairs(q_spec: ParamSpec, p_spec: ParamSpec, gains_cls: type) -> tuple[str, ...]:
    """Distinct q/p ratios of odd pairs (p <= PAIR_P_MAX) that the declarations and the
    gains class accept, smallest pair of each ratio, sorted by ratio."""
    seen: dict[Fraction, tuple[int, int]] = {}
    for p in range(1, PAIR_P_MAX + 1, 2):
        for q in range(1, 2 * p + 1, 2):
            try:
                check_spec(q_spec, q)
                check_spec(p_spec, p)
                gains_cls(q=q, p=p)
            except (DomainError, ValueError, TypeError):
                continue
            seen.setdefault(Fraction(q, p), (q, p))
    return tuple(f'{q}/{p}' for _, (q, p) in sorted(seen.items()))


def space(law: str, gains_cls: type | None = None) -> list[Dimension]:
    """The searched dimensions of ``law`` (module docstring), from the declarations of
    ``gains_cls`` (default: the law's own gains class)."""
    cls = gains_cls or GAIN_GROUPS[law]
    declared = specs(cls)
    ints = {s.name: s for s in declared if s.kind == 'int'}
    out = [_interval(s) for s in declared if s.kind == 'float']
    if ints:
        if set(ints) != {'q', 'p'}:
            raise DomainError(f'{law}: no search rule for the integer parameter(s) '
                              f'{", ".join(sorted(ints))}')
        choices = _ratio_pairs(ints['q'], ints['p'], cls)
        if not choices:
            raise DomainError(f'{law}: no odd q/p pair with p <= {PAIR_P_MAX} is accepted')
        out.append(Dimension('q/p', 0.0, 0.0, False,
                             f'q {ints["q"].rule_text()}, p {ints["p"].rule_text()}, odd, '
                             '1 < q/p < 2', choices))
    return out


def overrides(law: str, point: dict[str, Any]) -> dict[str, Any]:
    """Controller parameter overrides (``{'LAW.name': value}``) of a searched point."""
    out: dict[str, Any] = {}
    for name, value in point.items():
        if name == 'q/p':
            q, p = (int(v) for v in str(value).split('/'))
            out[f'{law}.q'], out[f'{law}.p'] = q, p
        else:
            out[f'{law}.{name}'] = float(value)
    return out


def inside(dim: Dimension, spec: ParamSpec) -> bool:
    """True if every value ``dim`` can take satisfies ``spec`` (used by the tests and the
    study's up-front check)."""
    if dim.choices:
        return True  # checked pair by pair when the choices were made
    for v in (dim.low, dim.high):
        try:
            check_spec(spec, v)
        except DomainError:
            return False
    return math.isfinite(dim.low) and dim.low < dim.high
