"""``--controller LAW``, the one option of the controller executables besides ``--ros-args``
(``--law LAW`` is the same, an older spelling)."""

from __future__ import annotations

from collections.abc import Sequence
import sys

from fara_common.ros.usage import user_args
from fara_controller.laws import LAWS

OPTIONS = ('--controller', '--law')
"""The option's spellings; ``--help`` shows the first."""


def law_help() -> tuple[str, str]:
    """``--controller LAW`` as the executables' ``--help`` lists it."""
    return (f'{OPTIONS[0]} LAW', 'run the controller node of one law, named fara_LAW, instead '
            f'(its law fixed; one of {", ".join(LAWS)})')


def law_option(argv: Sequence[str] | None) -> str | None:
    """The law of ``--controller LAW`` (or ``--controller=LAW``, or ``--law``) before
    ``--ros-args``, else None; an unknown law, or the option without one, exits 2 with one line
    naming the laws."""
    args = user_args(sys.argv if argv is None else argv)
    for i, arg in enumerate(args):
        option, eq, value = arg.partition('=')
        if option in OPTIONS:
            law = value if eq else (args[i + 1] if i + 1 < len(args) else '')
            if law not in LAWS:
                print(f'{option} {law!r}: expected one of {", ".join(LAWS)}', file=sys.stderr)
                raise SystemExit(2)
            return law
    return None
