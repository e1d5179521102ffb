"""Command line: ``mpcwalk walk``, ``gains``, ``compare``, ``bench``, ``push-study``, one module each.

Each subcommand module is a thin layer over a library pipeline (:mod:`mpcwalk.com.pipeline`,
:mod:`mpcwalk.bench`). Every command exits with status 2 and a one-line message on bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..errors import MpcwalkError
from . import bench, compare, gains, push_study, walk


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpcwalk`` command."""
    parser = argparse.ArgumentParser(prog="mpcwalk", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for module in (walk, gains, compare, bench, push_study):
        module.add_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpcwalk`` command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (MpcwalkError, ValueError, OSError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"mpcwalk {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
