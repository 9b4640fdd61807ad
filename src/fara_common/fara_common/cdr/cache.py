"""The layout cache: a message of a shape seen before is read at the offsets found the first time.

A publisher sends messages of one shape (same names, same sequence lengths), so the walk of a
message type (its walker: a function of the bytes giving a :class:`~fara_common.cdr.wire.Layout`
or None) is done once per shape: a message of the same size and byte order that holds the
layout's structural bytes (``Layout.head``) at their offsets has that layout, and a walk would
find exactly the same. Its stamp and values are still read from its own bytes by the caller.

A cache is shared by the threads of a process (the nodes' executor and the recorder's writer
thread in a one-process ``fara run``) without a lock: a lookup returns only a layout whose
structural bytes it compared with the message, and a concurrent insertion can at worst make it
miss and walk (list iteration does not fail when another thread changes the list).
"""

from __future__ import annotations

from collections.abc import Callable

from fara_common.cdr.wire import Layout

MAX_LAYOUTS = 8
"""Layouts a cache remembers (the newest; a node sees one or two shapes per type)."""
MAX_HEAD = 4096
"""Structural bytes beyond which a layout is not remembered (a hostile publisher's long names
are walked every time instead of held)."""


class LayoutCache:
    """The layouts of the last :data:`MAX_LAYOUTS` distinct shapes a walker found, newest
    first, shared by every caller of the process (a hit gives what a walk would)."""

    def __init__(self, walk: Callable[[bytes], Layout | None]) -> None:
        self.walk = walk
        self.layouts: list[Layout] = []

    def layout(self, data: bytes) -> Layout | None:
        """The layout of ``data``: remembered, else walked (and remembered unless its
        structural bytes exceed :data:`MAX_HEAD`); None where the walker refuses the bytes."""
        size = len(data)
        if size > 1 and data[0] == 0:
            order = data[1]
            startswith = data.startswith
            for lay in self.layouts:
                if lay.size == size and lay.order == order:
                    for at, text in lay.head:
                        if not startswith(text, at):
                            break
                    else:
                        return lay
        lay = self.walk(data)
        if lay is not None and sum(len(text) for _, text in lay.head) <= MAX_HEAD:
            self.layouts.insert(0, lay)
            del self.layouts[MAX_LAYOUTS:]
        return lay

    def clear(self) -> None:
        """Forget every layout."""
        self.layouts.clear()
