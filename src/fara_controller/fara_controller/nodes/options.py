"""``--law LAW``, the one option of the controller executables besides ``--ros-args``."""

from __future__ import annotations

from collections.abc import Sequence
import sys

from fara_common.ros.usage import user_args
from fara_controller.laws import LAWS


def law_option(argv: Sequence[str] | None) -> str | None:
    """The law of ``--law LAW`` (or ``--law=LAW``) before ``--ros-args``, else None; an
    unknown law, or ``--law`` without one, exits 2 with one line naming the laws."""
    args = user_args(sys.argv if argv is None else argv)
    for i, arg in enumerate(args):
        if arg == '--law' or arg.startswith('--law='):
            law = arg.partition('=')[2] if '=' in arg else (
                args[i + 1] if i + 1 < len(args) else '')
            if law not in LAWS:
                print(f'--law {law!r}: expected one of {", ".join(LAWS)}', file=sys.stderr)
                raise SystemExit(2)
            return law
    return None
