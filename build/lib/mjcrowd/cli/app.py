"""``mjcrowd``'s entry point: parse, check, run one handler, and turn a
refusal into one ``mjcrowd: error:`` line (exit 2) and Ctrl-C into one line
(exit 130)."""

from __future__ import annotations

import sys

from mjcrowd.cli.commands import HANDLERS, check_args
from mjcrowd.cli.parser import build_parser

INTERRUPTED = "interrupted; rerun the same command to resume"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        check_args(args)
        return HANDLERS[args.command](args)
    except KeyboardInterrupt:
        # Every runner keeps what it finished (episodes, chunks) on disk as it goes.
        print(f"\nmjcrowd: {INTERRUPTED}", file=sys.stderr)
        return 130
    except ValueError as error:
        print(f"mjcrowd: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # an output path that cannot be written, a file that cannot be read
        where = f": {error.filename}" if error.filename else ""
        print(f"mjcrowd: error: {error.strerror or error}{where}", file=sys.stderr)
        return 2


