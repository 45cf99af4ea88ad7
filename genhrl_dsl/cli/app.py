"""The argument parser (argparse: it costs nothing at start-up, unlike click/typer)."""

from __future__ import annotations

import argparse

from genhrl_dsl import __version__


def build_parser() -> argparse.ArgumentParser:
    from genhrl_dsl.cli import commands

    parser = argparse.ArgumentParser(
        prog="genhrlc",
        description="Check, format, compile and train .genhrl skill specifications.",
    )
    parser.add_argument("--version", action="version", version=f"genhrlc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def diagnostics_options(command: argparse.ArgumentParser) -> None:
        command.add_argument("files", nargs="+", metavar="FILE", help=".genhrl spec files")
        command.add_argument("--format", choices=("text", "json", "sarif", "github"), default="text", help="diagnostic output format (default: text)")
        command.add_argument("--color", choices=("auto", "always", "never"), default="auto", help="colour for text output (default: auto; NO_COLOR is honoured)")
        command.add_argument("--root", metavar="DIR", help="project folder that imports must stay inside (default: each spec's folder)")

    check = sub.add_parser("check", help="report errors and warnings", description="Parse, resolve and analyse specs; report errors and warnings.")
    diagnostics_options(check)
    check.set_defaults(handler=commands.check)

    lint = sub.add_parser("lint", help="check plus style lints", description="`check` plus style lints (unused names, magic numbers, formatting, naming).")
    diagnostics_options(lint)
    lint.add_argument("--fix", action="store_true", help="apply the safe fixes in place, then report what is left")
    lint.set_defaults(handler=commands.lint)

    fmt = sub.add_parser("fmt", help="format specs in place", description="Rewrite specs in the canonical layout (comments are kept).")
    fmt.add_argument("files", nargs="+", metavar="FILE")
    fmt.add_argument("--check", action="store_true", help="change nothing; exit 1 if a file is not formatted")
    fmt.add_argument("--diff", action="store_true", help="print a unified diff instead of writing")
    fmt.set_defaults(handler=commands.fmt)

    compile_ = sub.add_parser(
        "compile", help="compile a spec into a build folder",
        description="Compile a spec: DIR/scene.xml (the MuJoCo model with the task's objects), DIR/ir.json "
        "(the resolved program), DIR/manifest.json (observation layout, terms, action) and DIR/ir.schema.json.",
    )
    compile_.add_argument("file", metavar="FILE")
    compile_.add_argument("--emit", choices=("all", "ir"), default="all", help="`all` (default) or `ir`: only ir.json, without building the MuJoCo model")
    compile_.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder (created if missing)")
    compile_.add_argument("--force", action="store_true", help="overwrite the files of an existing build")
    compile_.add_argument("--root", metavar="DIR", help="project folder that imports must stay inside")
    compile_.add_argument("--color", choices=("auto", "always", "never"), default="auto")
    compile_.set_defaults(handler=commands.compile_spec)

    review = sub.add_parser("review", help="print a readable summary of a spec", description="Check a spec and print its scene, skill hierarchy and, per skill, its terms, success and failures.")
    review.add_argument("file", metavar="FILE")
    review.add_argument("--root", metavar="DIR")
    review.add_argument("--color", choices=("auto", "always", "never"), default="auto")
    review.set_defaults(handler=commands.review)

    explain = sub.add_parser("explain", help="document a diagnostic code", description="Print the documentation of a diagnostic code (e.g. GH201) or, with --list, all codes.")
    explain.add_argument("code", nargs="?", metavar="CODE")
    explain.add_argument("--list", action="store_true", help="list every code with its summary")
    explain.set_defaults(handler=commands.explain)

    from genhrl_dsl.cli.generate import add_generate_parser
    from genhrl_dsl.cli.train import add_train_parsers
    from genhrl_dsl.viz.cli import add_view_parser

    add_train_parsers(sub)
    add_view_parser(sub)
    add_generate_parser(sub)

    lsp = sub.add_parser("lsp", help="run the language server (stdio)", description="Run the .genhrl language server over stdin/stdout, for editors (see README, \"Editor support\").")
    lsp.add_argument("--stdio", action="store_true", help="accepted for editors that pass it; stdio is the only transport")
    lsp.add_argument("--log-level", choices=("error", "warning", "info", "debug"), default="warning", help="what the server logs to stderr (default: warning)")
    lsp.set_defaults(handler=commands.lsp)

    schema = sub.add_parser("schema", help="print the JSON Schema of the IR", description="Print the JSON Schema of the IR that `compile --emit ir` writes.")
    schema.set_defaults(handler=commands.schema)
    return parser
