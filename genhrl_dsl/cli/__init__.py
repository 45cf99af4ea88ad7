"""`genhrlc`: the command line. Subcommands import their stage lazily, so `check` stays fast.

Exit codes: 0 clean (warnings allowed), 1 diagnostics at error level (or `fmt --check` found a
file to reformat), 2 usage or I/O problems, 130 interrupted. Nothing a user types produces a
Python traceback: an unexpected exception is reported as an internal error in one line.
"""

from __future__ import annotations

import gc
import sys

from genhrl_dsl.cli.app import build_parser

EXIT_OK, EXIT_ERRORS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def main(argv: list[str] | None = None) -> int:
    """Run one command; `argv` None means the process's own arguments (`genhrlc ...`).

    Start-up imports (pydantic's and ours) allocate only what they keep, so the cyclic collector
    is paused while they run. As the program, what they made is then frozen out of every later
    collection, and so is what the command made, out of the collection at exit."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        parser = build_parser()
    finally:
        if argv is None:
            gc.freeze()
        if enabled:
            gc.enable()
    code = _run(parser, argv)
    if argv is None:
        gc.freeze()
    return code


def _run(parser, argv: list[str] | None) -> int:
    try:
        arguments = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0) and EXIT_USAGE
    arguments.as_program = argv is None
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
