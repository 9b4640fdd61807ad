"""argparse types of the ``fara`` sub-commands that know a ROS run's limits (the others are
:mod:`fara_common.cli.argtypes`): a bad value is a usage error (exit 2)."""

from __future__ import annotations

import argparse

from fara_common.cli.argtypes import positive_float


def duration(text: str) -> float:
    """A run length in s: finite, > 0 and at most ``bringup.MAX_DURATION_S`` (argparse type;
    the command checks the lower bound of one control step once it knows ``dt_s``)."""
    from fara_bringup.bringup import MAX_DURATION_S

    v = positive_float(text)
    if v > MAX_DURATION_S:
        raise argparse.ArgumentTypeError(
            f'expected at most {MAX_DURATION_S:g} s (a longer run holds too much in memory and '
            f'on disk), got {text!r}')
    return v
