"""Atomic output files: written to a temporary file in the same folder, then renamed.

A reader of ``walk.csv`` sees the previous complete file or the new complete file, never a
partial one: :func:`atomic_path` hands out a temporary file next to the target and renames it onto
the target (:func:`os.replace`, atomic on POSIX within one file system) only when the writing
succeeded; on any error the temporary file is removed and the target is untouched.

A command that writes several files uses :class:`OutputFiles`: every file is staged first, and
they are renamed together only when the whole command succeeded, so that a failing ``--plot``
leaves no new ``--out`` file behind either.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import MpcwalkError


class OutputError(MpcwalkError, ValueError):
    """An output file cannot be written (unknown extension, missing or read-only folder).

    Attributes:
        path: The file asked for.
        reason: What is wrong and what is allowed.
    """

    def __init__(self, path: str | Path, reason: str):
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")


def check_suffix(path: str | Path, suffixes: tuple[str, ...], what: str = "file") -> Path:
    """``path`` as a :class:`~pathlib.Path`; raise :class:`OutputError` unless its suffix is allowed.

    Args:
        path: The output file.
        suffixes: Allowed suffixes, with their dot (``(".csv", ".npz")``).
        what: What the file is, for the message.
    """
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise OutputError(path, f"unknown {what} extension {path.suffix or '(none)'!r}; use "
                          f"{', '.join(suffixes)}")
    return path


def temporary_sibling(target: str | Path) -> Path:
    """Create an empty temporary file in the target's folder, with the same suffix.

    Raises:
        OutputError: If the folder does not exist or cannot be written.
    """
    target = Path(target)
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(target, f"folder {str(folder)!r} does not exist")
    try:
        handle, name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}",
                                        dir=folder)
    except OSError as error:
        raise OutputError(target, f"cannot write in {str(folder)!r} ({error.strerror})") from None
    os.close(handle)
    return Path(name)


def publish(temporary: Path, target: str | Path) -> None:
    """Rename a finished temporary file onto its target, with the usual file permissions."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(temporary, 0o666 & ~mask)  # mkstemp creates files readable by their owner only
    os.replace(temporary, target)


@contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A temporary path to write instead of ``target``; renamed onto it if the block succeeds.

    Example:
        >>> with atomic_path("walk.csv") as path:  # doctest: +SKIP
        ...     path.write_text("t\\n0.0\\n")
    """
    temporary = temporary_sibling(target)
    try:
        yield temporary
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    publish(temporary, target)


class OutputFiles:
    """Files staged by a command and published together when it succeeds.

    Used as a context manager: :meth:`stage` returns a temporary path to write instead of the
    target; leaving the block normally renames every staged file onto its target, leaving it by
    an exception removes them all and no target changes.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def stage(self, target: str | Path) -> Path:
        """A temporary path (created now, so an unwritable folder fails early) for ``target``."""
        temporary = temporary_sibling(target)
        self._staged.append((temporary, Path(target)))
        return temporary

    def discard(self) -> None:
        """Remove every staged file; no target is touched."""
        for temporary, _ in self._staged:
            temporary.unlink(missing_ok=True)
        self._staged.clear()

    def commit(self) -> None:
        """Rename every staged file onto its target."""
        try:
            for temporary, target in self._staged:
                publish(temporary, target)
        finally:
            self.discard()

    def __enter__(self) -> OutputFiles:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()
