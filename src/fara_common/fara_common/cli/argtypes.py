"""argparse types shared by the suite's commands: a bad value is a usage error (exit 2)."""

from __future__ import annotations

import argparse
import math


def positive_float(text: str) -> float:
    """A finite float > 0 (argparse type)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f'expected a number > 0, got {text!r}')
    return v


def unit_interval(text: str) -> float:
    """A number in [0, 1] (argparse type)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not 0 <= v <= 1:  # also refuses NaN
        raise argparse.ArgumentTypeError(f'expected a number in [0, 1], got {text!r}')
    return v


def parse_triple(text: str) -> list[float]:
    """``'0.1,0.1,0.1'`` -> three floats (argparse type)."""
    parts = text.split(',')
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'expected three numbers like 0.1,0.1,0.1, got {text!r}') from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'expected three finite numbers, got {text!r}')
    return values


def parse_window(text: str) -> tuple[float, float | None]:
    """``'2'``, ``'2,end'`` or ``'2,30'`` -> (t0, t1 or None) (argparse type)."""
    parts = [p.strip() for p in text.split(',')]
    if len(parts) not in (1, 2) or not parts[0]:
        raise argparse.ArgumentTypeError(f'expected T0,T1 like 2,30 or 2,end, got {text!r}')
    try:
        t0 = float(parts[0])
        t1 = None if len(parts) == 1 or parts[1] in ('', 'end') else float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'expected T0,T1 like 2,30 or 2,end, got {text!r}') from None
    if not math.isfinite(t0) or t0 < 0 or (t1 is not None and (not math.isfinite(t1) or t1 <= t0)):
        raise argparse.ArgumentTypeError(f'expected 0 <= T0 < T1 (finite), got {text!r}')
    return t0, t1
