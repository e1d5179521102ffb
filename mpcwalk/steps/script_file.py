"""Reading a script of the seed's text commands from a file, with bounded size.

A commands file is read whole before it is parsed, so a mistaken path (``/dev/zero``, a video, a
log of gigabytes) must not exhaust the memory: at most :data:`MAX_SCRIPT_BYTES` bytes and
:data:`MAX_SCRIPT_LINES` lines are accepted, and the text must be UTF-8.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import CommandError
from ..params import FeasibilityLimits, WalkingParameters
from .commands import CommandSession, run_script

#: Largest commands file [bytes] (a 10,000-step :stepseq is about 200 kB).
MAX_SCRIPT_BYTES = 1_000_000

#: Largest number of lines in a commands file.
MAX_SCRIPT_LINES = 10_000


def read_script_file(path: str | Path, max_bytes: int = MAX_SCRIPT_BYTES,
                     max_lines: int = MAX_SCRIPT_LINES) -> str:
    """The text of a commands file, at most ``max_bytes`` bytes and ``max_lines`` lines.

    Raises:
        CommandError: If the file is larger, has more lines, or is not UTF-8 text.
        OSError: If the file cannot be opened.
    """
    with open(path, "rb") as stream:
        data = stream.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise CommandError(str(path), f"commands file larger than {max_bytes} bytes; at most {max_bytes}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise CommandError(str(path), f"not a text file (byte {error.start} is not UTF-8)") from None
    if "\0" in text:
        raise CommandError(str(path), "not a text file (it holds NUL bytes)")
    lines = text.count("\n") + 1
    if lines > max_lines:
        raise CommandError(str(path), f"{lines} lines; a commands file holds at most {max_lines}")
    return text


def run_script_file(path: str | Path, params: WalkingParameters | None = None,
                    limits: FeasibilityLimits | None = None) -> CommandSession:
    """:func:`~mpcwalk.steps.commands.run_script` on the text of :func:`read_script_file`."""
    return run_script(read_script_file(path), params=params, limits=limits)
