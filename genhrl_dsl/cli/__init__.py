"""`genhrlc`: the command line. Subcommands import their stage lazily, so `check` stays fast.

Exit codes: 0 clean (warnings allowed), 1 diagnostics at error level (or `fmt --check` found a
file to reformat), 2 usage or I/O problems, 130 interrupted. Nothing a user types produces a
Python traceback: an unexpected exception is reported as an internal error in one line.
"""

from __future__ import annotations

import sys

from genhrl_dsl.cli.app import build_parser

EXIT_OK, EXIT_ERRORS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

RECURSION_LIMIT = 10_000
"""The checker lowers expressions recursively, several frames a level; the parser admits
expressions `limits.MAX_TREE_DEPTH` deep, more than Python's default limit of 1,000 frames."""


def main(argv: list[str] | None = None) -> int:
    sys.setrecursionlimit(max(sys.getrecursionlimit(), RECURSION_LIMIT))
    parser = build_parser()
    try:
        arguments = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0) and EXIT_USAGE
    try:
        return arguments.handler(arguments)
    except KeyboardInterrupt:
        print("genhrlc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
    except Exception as error:  # the last line of defence: a bug, reported without a traceback
        print(f"genhrlc: internal error ({type(error).__name__}: {error}); please report it", file=sys.stderr)
        return EXIT_USAGE
