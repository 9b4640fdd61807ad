"""Writing results safely: whole files or none, staged directories, the user's umask.

The rules of every ``fara`` command that writes results:

* a file is written to a temporary file beside it and renamed over its name only once it is
  complete (:func:`write_atomically`), so a full disk or an interrupt never leaves a truncated
  or empty file, and an old file of that name is kept until the new one is whole;
* a results directory is built in a staging directory beside it and renamed into place at the
  end (:func:`publish`), with the mode the user's umask gives a new directory (``mkdtemp``
  makes it 0700);
* nothing this invocation did not create is removed: of the parents it made
  (:func:`make_parents`) only those still empty are removed again (:func:`remove_empty`);
* every output path is checked before any work (:func:`check_output_file`,
  :func:`check_output_dir`: the error names the option), and the check creates nothing.

No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
import contextlib
import os
from pathlib import Path
import shutil
import tempfile
from typing import BinaryIO

from fara_common.errors import FaraError


class OutputError(FaraError):
    """A result cannot be written where asked (one line, exit status 2)."""


def umask() -> int:
    """The process's umask (read without changing it for longer than the call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def new_dir_mode() -> int:
    """The mode ``mkdir`` gives a new directory under the current umask."""
    return 0o777 & ~umask()


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def write_atomically(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Write ``path`` whole or not at all: ``write(f)`` fills a temporary file in the same
    directory, which is then flushed to disk and renamed to ``path`` with the mode a new file
    gets under the umask. On any error (a full disk: ``ENOSPC``) the temporary file is removed,
    an existing ``path`` is left as it was, and :class:`OutputError` says why in one line."""
    p = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f'.{p.name}.', suffix='.partial', dir=p.parent)
    except OSError as exc:
        raise OutputError(f'cannot write {p}: {_why(exc)}') from None
    try:
        with os.fdopen(fd, 'wb') as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, p)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OutputError(f'cannot write {p}: {_why(exc)}') from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return p


def write_text_atomically(path: str | Path, text: str) -> Path:
    """:func:`write_atomically` of ``text`` in UTF-8."""
    data = text.encode('utf-8')
    return write_atomically(path, lambda f: f.write(data))


def make_parents(directory: Path) -> list[Path]:
    """Create ``directory`` and its missing parents; returns the ones created, outermost first
    (for :func:`remove_empty`). OutputError if one cannot be created (nothing is left then)."""
    missing = [p for p in (directory, *directory.parents) if not p.exists()][::-1]
    made: list[Path] = []
    try:
        for p in missing:
            p.mkdir()
            made.append(p)
    except OSError as exc:
        remove_empty(made)
        raise OutputError(f'cannot create {directory}: {_why(exc)}') from None
    return made


def remove_empty(made: list[Path]) -> None:
    """Remove the directories of :func:`make_parents`, innermost first, while they are empty
    (one that now holds anything, put there by someone else, stays, and so do its parents)."""
    for p in reversed(made):
        try:
            p.rmdir()
        except OSError:
            return


def publish(staging: Path, out: Path) -> None:
    """Rename the finished ``staging`` directory to ``out``, replacing an earlier ``out`` (which
    the caller has checked is one it may replace). ``staging`` gets the mode of a new directory
    first. If the rename fails the earlier ``out`` is put back."""
    os.chmod(staging, new_dir_mode())
    old = None
    if out.exists():
        old = out.with_name(f'.{out.name}.old-{os.getpid()}')
        out.rename(old)
    try:
        staging.rename(out)
    except OSError as exc:
        if old is not None:
            old.rename(out)
        raise OutputError(f'cannot move the results to {out}: {_why(exc)}') from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _nearest_existing(path: Path) -> Path:
    return next((p for p in (path, *path.parents) if p.exists() or p.is_symlink()), Path('.'))


def _check_creatable(path: Path, option: str) -> None:
    """The nearest existing ancestor of ``path`` is a directory this process may create
    entries in (nothing is created to find out)."""
    parent = _nearest_existing(path.parent)
    if not parent.is_dir():
        raise OutputError(f'{option} {path}: cannot create it: {parent} is not a directory')
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f'{option} {path}: cannot create it: {parent} is not writable')


def check_output_file(text: str | Path, option: str) -> None:
    """Refuse ``option PATH`` before any work unless PATH can be written as a file (written
    later, with its missing parents made then): not a
    directory, and the nearest existing ancestor of its parent a writable directory (a file
    that exists is replaced by a rename, so its own permissions do not matter). Nothing is
    created or touched."""
    path = Path(text)
    if path.is_dir():
        raise OutputError(f'{option} {path} is a directory; give a file name')
    if path.exists() and not path.is_file():
        raise OutputError(f'{option} {path} is not a regular file')
    _check_creatable(path, option)


def check_output_dir(text: str | Path, option: str) -> None:
    """Refuse ``option DIR`` before any work unless DIR is a writable directory or can be
    created (its nearest existing ancestor a writable directory). Nothing is created."""
    path = Path(text)
    if path.exists() or path.is_symlink():
        if not path.is_dir():
            raise OutputError(f'{option} {path} is not a directory')
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f'{option} {path}: the directory is not writable')
        return
    _check_creatable(path, option)


def results_dir(text: str, option: str = '--out') -> Path:
    """The directory ``--out TEXT`` names, absolute, with a symbolic link followed (results go
    to its target, the link stays). OutputError for the current directory or one it is in (it
    would be replaced while in use) and for a link whose target does not exist."""
    given = Path(text)
    if given.is_symlink():
        target = given.resolve()
        if not target.exists():
            raise OutputError(f'{option} {text} is a symbolic link to {target}, which does not '
                              'exist; create it or choose another ' + option)
        path = target
    else:
        path = Path(os.path.abspath(given))
    cwd = Path.cwd().resolve()
    if path.resolve() == cwd or path.resolve() in cwd.parents:
        raise OutputError(f'{option} {text} is the current directory or contains it; choose a '
                          'new directory for the results, e.g. results/')
    return path
