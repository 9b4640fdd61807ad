"""The suite's docstrings, read two ways: as plain text (``--help``) and as reStructuredText (API
documentation).

The docstrings are written to read well in a terminal: equations as indented plain text, absolute
values as ``|e|``, cross-references as Sphinx roles (``:class:`~fara_common.model.RobotModel```).
Two small translations make each reader see what it expects:

* :func:`plain_text` turns the roles and inline literals into the names they show, for the node
  executables' ``--help`` (``fara_common.ros.usage``);
* :func:`setup` is a Sphinx extension (listed in each package's ``doc/conf.py``, which rosdoc2
  uses) that, before autodoc renders a docstring, escapes the ``|`` and ``*`` that are not
  markup and shows every indented block that follows a paragraph (the equations) as a literal
  block, so their columns stay aligned. Google-style sections (``Args:``, ``Raises:``) are left
  to ``sphinx.ext.napoleon``.

No Sphinx import here: the module is imported by the nodes for :func:`plain_text`.
"""

from __future__ import annotations

import re
import textwrap
from typing import Any

_ROLE = re.compile(r':(?:py:)?[a-z]+:`(?P<body>[^`]+)`')
_LITERAL = re.compile(r'``(?P<body>[^`]+)``')
_TITLE = re.compile(r'^(?P<title>.+?)\s*<[^<>]+>$')
_SECTIONS = frozenset({
    'args', 'arguments', 'attributes', 'example', 'examples', 'keyword args', 'keyword arguments',
    'methods', 'note', 'notes', 'other parameters', 'parameters', 'raises', 'references',
    'return', 'returns', 'see also', 'todo', 'warning', 'warnings', 'warns', 'yield', 'yields',
})
"""Napoleon's Google-style section headers (lower case, without the colon)."""


def _role_text(match: re.Match[str]) -> str:
    body = match.group('body')
    titled = _TITLE.match(body)
    if titled:
        return titled.group('title')
    if body.startswith('~'):
        return body[1:].rsplit('.', 1)[-1]
    return body.lstrip('!')


def plain_text(doc: str, width: int | None = None) -> str:
    """``doc`` as a terminal shows it: roles become the name they show (``~a.b.C`` -> ``C``,
    ``title <target>`` -> ``title``), inline literals lose their backticks, a paragraph's
    closing ``::`` becomes ``:``. With ``width``, the paragraphs and list items (lines
    indented less than 4 columns) are re-wrapped to it, so that removed markup leaves no
    ragged lines; indented blocks (equations, commands) are kept as they are."""
    text = _ROLE.sub(_role_text, doc)
    keep = _NBSP if width else ' '  # a literal is not broken across lines
    text = _LITERAL.sub(lambda m: m.group('body').replace(' ', keep), text)
    text = re.sub(r'(?<=\S)::$', ':', text, flags=re.MULTILINE)
    text = re.sub(r'\s+::$', '', text, flags=re.MULTILINE)
    return _reflow(text, width).replace(_NBSP, ' ') if width else text


_NBSP = '\x00'
"""Stands for a space inside an inline literal while paragraphs are re-wrapped."""


_ITEM = re.compile(r'(\s*(?:[-*+]|\d+[.)])\s+)\S')


def _wrap_block(block: list[str], width: int, body: bool = False) -> list[str]:
    first = block[0]
    m = _ITEM.match(first)
    lead = _indent(first)
    hang = len(m.group(1)) if m else lead
    rest = {_indent(line) for line in block[1:]}
    if not m and len(rest) == 1 and rest.pop() > lead and lead < 4:
        # a definition: its term, then its body indented under it
        return [first] + _wrap_block(block[1:], width, body=True)
    if any(_indent(line) != hang for line in block[1:]) or hang - lead > 4 or \
            (lead >= 4 and not body):
        return block  # not a plain paragraph or list item: keep it
    words = ' '.join(line.strip() for line in block)
    return textwrap.wrap(words, width, initial_indent=' ' * lead, subsequent_indent=' ' * hang,
                         break_long_words=False, break_on_hyphens=False) or block


def _reflow(text: str, width: int) -> str:
    out: list[str] = []
    block: list[str] = []

    def flush() -> None:
        if block:
            out.extend(_wrap_block(block, width))
            block.clear()

    for line in text.split('\n'):
        if not line.strip():
            flush()
            out.append(line)
        elif block and _ITEM.match(line) and _indent(line) <= _indent(block[0]):
            flush()  # the next item of a list without blank lines between
            block.append(line)
        else:
            block.append(line)
    flush()
    return '\n'.join(out)


# --- reStructuredText ---------------------------------------------------------------------
_PROTECTED = re.compile(r'``[^`]+``|:(?:py:)?[a-z]+:`[^`]+`|`[^`]+`_?')
"""Spans left as they are: inline literals, roles, interpreted text and links."""


def _escape(segment: str) -> str:
    """Escape ``|`` (RST substitutions) and a ``*`` that cannot open or close emphasis."""
    out = []
    for i, c in enumerate(segment):
        if c == '|':
            out.append('\\|')
        elif c == '*':
            before = segment[i - 1] if i else ' '
            after = segment[i + 1] if i + 1 < len(segment) else ' '
            if not (after.isalnum() or after == '*' or before.isalnum() or before == '*'):
                out.append('\\*')
            else:
                out.append(c)
        else:
            out.append(c)
    return ''.join(out)


def _escape_outside(text: str) -> str:
    out, pos = [], 0
    for m in _PROTECTED.finditer(text):
        out.append(_escape(text[pos:m.start()]))
        out.append(m.group(0))
        pos = m.end()
    out.append(_escape(text[pos:]))
    return ''.join(out)


def _escape_line(line: str, in_literal: bool = False) -> tuple[str, bool]:
    """``line`` escaped outside inline literals, roles and links; ``in_literal``: the line
    starts inside an inline literal opened on an earlier line. Returns the line and whether
    it ends inside one."""
    marker = re.match(r'\s*[-*+] (?=\S)', line)  # a bullet's marker is markup
    if marker and not in_literal:
        rest, still = _escape_line(line[marker.end():])
        return marker.group(0) + rest, still
    parts = line.split('``')
    out = []
    for i, part in enumerate(parts):
        inside = in_literal if i % 2 == 0 else not in_literal
        out.append(part if inside else _escape_outside(part))
    return '``'.join(out), in_literal if len(parts) % 2 else not in_literal


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(' '))


def _is_section(line: str) -> bool:
    text = line.strip()
    return text.endswith(':') and text[:-1].strip().lower() in _SECTIONS


def _starts_markup(line: str) -> bool:
    """A line that opens an RST construct of its own (list item, field, directive, table)."""
    text = line.lstrip()
    return bool(re.match(r'([-*+] |\d+[.)] |#\. |:\w[^:]*: |\.\. |[|+=]|>>>)', text))


def _body_indent(line: str) -> int:
    """Where the text of a paragraph that starts with ``line`` is indented: after the marker
    of a list item or field, else at the line's own indent."""
    m = re.match(r'(\s*(?:[-*+]|\d+[.)]|#\.|:\w[^:]*:)\s+)\S', line)
    return len(m.group(1)) if m else _indent(line)


def rst_lines(lines: list[str]) -> list[str]:
    """The docstring ``lines`` as reStructuredText (see the module docstring); a new list.

    An indented block that follows a blank line and is indented deeper than the text of the
    paragraph before it (not a list, field or directive; not after a napoleon section header)
    becomes a literal block: its paragraph's closing ``:`` becomes ``::`` (or `` ::`` is added,
    which RST drops from the output). Outside literal blocks, inline literals and roles, ``|``
    and a ``*`` that cannot be emphasis are escaped.
    """
    out: list[str] = []
    literal: int | None = None  # in a literal block: the indent it must exceed
    head: int | None = None  # index in out of the last line of the paragraph before
    body = 0  # the text indent of that paragraph
    in_item = False  # that paragraph is a list item
    open_literal = False  # an inline literal continues from the line before
    after_blank = True
    for line in lines:
        if not line.strip():
            out.append(line)
            after_blank = True
            open_literal = False  # an inline literal ends with its paragraph
            continue
        ind = _indent(line)
        if literal is not None and ind > literal:
            out.append(line)
            continue
        literal = None
        if (not after_blank and head is not None and _ITEM.match(line)
                and _indent(out[head]) > ind and not in_item):
            # a list item right after the indented end of another construct (e.g. a hanging
            # "1.-3. ..." item RST does not know): RST wants a blank line between them
            out.append('')
            after_blank = True
            body = ind
        if (after_blank and head is not None and ind > body and not _starts_markup(line)
                and not _is_section(out[head])):
            text = out[head].rstrip()
            if not text.endswith('::'):
                out[head] = text[:-1] + '::' if text.endswith(':') else text + ' ::'
            literal = body
            out.append(line)
            after_blank = False
            continue
        if after_blank or head is None:
            body = _body_indent(line)
            in_item = bool(_ITEM.match(line))
        elif _ITEM.match(line) and ind <= body:
            in_item = True  # the next item of a list without blank lines between
        escaped, open_literal = _escape_line(line, open_literal)
        out.append(escaped)
        if line.rstrip().endswith('::'):
            literal = body
        head = len(out) - 1
        after_blank = False
    return out


def _process(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if len(lines) <= 2 and re.fullmatch(r'Alias for field number \d+', ''.join(lines).strip()):
        lines[:] = []  # a NamedTuple field without a docstring of its own: say nothing
        return
    lines[:] = rst_lines(lines)
    if what in ('attribute', 'data', 'property') and lines and ':' in _PROTECTED.sub('', lines[0]):
        # napoleon would read "Lists only: the allowed ..." as "type: description"; an escaped
        # space (RST drops it) as the first line keeps the colon in the text
        lines.insert(0, '\\ ')


def setup(app: Any) -> dict[str, Any]:
    """Sphinx extension entry point: :func:`rst_lines` on every docstring before napoleon."""
    app.connect('autodoc-process-docstring', _process, priority=100)
    return {'parallel_read_safe': True, 'parallel_write_safe': True}
