"""Command line: mpcwalk walk, gains, compare, bench, sim, push-study; one module per subcommand.

Each subcommand module is a thin layer over a library pipeline (:mod:`mpcwalk.com.pipeline`,
:mod:`mpcwalk.bench`). Every command exits with status 2 and a one-line message on bad input,
and leaves no output file behind when it fails (:mod:`mpcwalk.output`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import MpcwalkError, ParameterError
from . import bench, compare, gains, push_study, sim, walk
from .common import PARAMETER_FLAGS

#: The subcommand modules, in the order of ``mpcwalk --help``.
SUBCOMMANDS = (walk, gains, compare, bench, sim, push_study)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str):
        """Print ``PROG: error: MESSAGE`` (and a hint to ``--help``) on one line, exit with 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpcwalk`` command."""
    parser = OneLineParser(
        prog="mpcwalk",
        description="Humanoid walking pattern generator: footsteps, ZMP reference, preview control "
        "or a QP on the cart-table model, whole-body motion. Run 'mpcwalk COMMAND --help' for a "
        "command's flags.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}",
                        help="print the version and exit")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(commands)
    return parser


def error_message(error: BaseException) -> str:
    """The one-line message of an error, naming the flag of a rejected parameter."""
    if isinstance(error, ParameterError) and error.name in PARAMETER_FLAGS:
        return f"{PARAMETER_FLAGS[error.name]} {error.value!r} ({error.name}) is not allowed: {error.allowed}"
    text = str(error)
    return text.splitlines()[0] if text else type(error).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpcwalk`` command."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version, or a usage error already printed
        return exit_.code if isinstance(exit_.code, int) else 2
    try:
        return args.handler(args)
    except (MpcwalkError, ValueError, OSError) as error:
        print(f"mpcwalk {args.command}: error: {error_message(error)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
