"""The subcommands. Each returns an exit code; heavy stages are imported inside the command."""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import sys
from pathlib import Path

from genhrl_dsl import __version__
from genhrl_dsl.diagnostics import Diagnostic, Severity, SourceFile

EXIT_OK, EXIT_ERRORS, EXIT_USAGE = 0, 1, 2
MAX_FIX_ROUNDS = 10


def _use_color(choice: str, stream=sys.stdout) -> bool:
    if choice == "always":
        return True
    if choice == "never" or os.environ.get("NO_COLOR"):
        return False
    return stream.isatty()


def _root(arguments) -> Path | None:
    return Path(arguments.root) if getattr(arguments, "root", None) else None


def _unreadable(diagnostics: list[Diagnostic]) -> bool:
    return any(d.code == "GH010" for d in diagnostics)


def _exit_code(diagnostics: list[Diagnostic]) -> int:
    if _unreadable(diagnostics):
        return EXIT_USAGE
    return EXIT_ERRORS if any(d.severity is Severity.ERROR for d in diagnostics) else EXIT_OK


@contextlib.contextmanager
def _no_cycle_collection(*, freeze: bool):
    """The checker frees what it builds by reference counting alone; the cyclic collector would
    only walk its many small objects (the syntax tree, the IR, sampled states) again and again,
    a fifth of the time of a large check. A short-lived command can leave it off meanwhile.

    With `freeze` (a process about to exit), what was built is then kept out of every later
    collection: re-enabled, the collector would walk all of it at the next allocation."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if freeze:
            gc.freeze()
        if enabled:
            gc.enable()


def _check_path(path: Path, arguments, *, lint: bool = False):
    with _no_cycle_collection(freeze=arguments.as_program):
        from genhrl_dsl.check import check_path

        return check_path(path, root=_root(arguments), lint=lint)


def _run_checks(arguments, *, lint: bool):
    diagnostics: list[Diagnostic] = []
    sources: dict[str, SourceFile] = {}
    results = []
    for name in arguments.files:
        result = _check_path(Path(name), arguments, lint=lint)
        results.append((Path(name), result))
        diagnostics.extend(result.diagnostics)
        sources.update(result.sources)
    return results, diagnostics, sources


def _every_code():
    """The whole code table: the checker's and the back end's (which `check` never imports)."""
    import genhrl_dsl.compile.codes  # noqa: F401
    from genhrl_dsl.check.catalogue import load_all

    return load_all()


def _report(arguments, diagnostics: list[Diagnostic], sources: dict[str, SourceFile]) -> None:
    from genhrl_dsl.diagnostics.render import render

    rules = _every_code() if arguments.format == "sarif" else ()
    text = render(
        arguments.format, diagnostics, sources,
        color=_use_color(arguments.color), tool_version=__version__, rules=rules,
    )
    if text:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")


def _without_lint_only(diagnostics: list[Diagnostic]) -> list[Diagnostic]:
    from genhrl_dsl.diagnostics import lookup_code

    return [d for d in diagnostics if not ((info := lookup_code(d.code)) and info.lint_only)]


def check(arguments: argparse.Namespace) -> int:
    _, diagnostics, sources = _run_checks(arguments, lint=False)
    diagnostics = _without_lint_only(diagnostics)
    _report(arguments, diagnostics, sources)
    return _exit_code(diagnostics)


def lint(arguments: argparse.Namespace) -> int:
    _, diagnostics, sources = _run_checks(arguments, lint=True)
    if arguments.fix:
        from genhrl_dsl.cli.fixes import apply_safe_fixes

        # A fix can uncover another (lints run only once the errors are gone), so fix until
        # nothing changes, as ruff does; the bound stops two fixes that undo each other.
        for _ in range(MAX_FIX_ROUNDS):
            changed = apply_safe_fixes(diagnostics, sources)
            if not changed:
                break
            for name in changed:
                print(f"fixed {name}", file=sys.stderr)
            _, diagnostics, sources = _run_checks(arguments, lint=True)
    _report(arguments, diagnostics, sources)
    return _exit_code(diagnostics)


def fmt(arguments: argparse.Namespace) -> int:
    import difflib

    from genhrl_dsl.atomic import write_atomic
    from genhrl_dsl.check.sources import display_name, read_spec
    from genhrl_dsl.diagnostics.render import render_text
    from genhrl_dsl.syntax.format import format_source
    from genhrl_dsl.syntax.parser import decode

    status = EXIT_OK
    for name in arguments.files:
        path = Path(name)
        data, problem = read_spec(path)
        if data is None:
            print(f"genhrlc: {problem}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        source, problems = decode(display_name(path), data)
        if source is None:
            # too large, binary or not UTF-8: never rewrite what could not be read whole
            sys.stderr.write(render_text(problems, {}, color=_use_color("auto", sys.stderr)))
            print(f"genhrlc: {name} not formatted", file=sys.stderr)
            status = max(status, EXIT_ERRORS)
            continue
        text = source.text
        result = format_source(text, display_name(path))
        if result.text is None:
            sources = {source.name: source}
            sys.stderr.write(render_text(list(result.diagnostics), sources, color=_use_color("auto", sys.stderr)))
            print(f"genhrlc: {name} has syntax errors; not formatted", file=sys.stderr)
            status = max(status, EXIT_ERRORS)
            continue
        if result.text == text:
            continue
        if arguments.diff or arguments.check:
            if arguments.diff:
                sys.stdout.writelines(difflib.unified_diff(
                    text.splitlines(keepends=True), result.text.splitlines(keepends=True),
                    fromfile=f"{name} (original)", tofile=f"{name} (formatted)",
                ))
            else:
                print(f"would reformat {name}")
            status = max(status, EXIT_ERRORS)
            continue
        write_atomic(path, result.text)
        print(f"reformatted {name}", file=sys.stderr)
    return status


def compile_spec(arguments: argparse.Namespace) -> int:
    """`--emit all` (default): scene.xml, ir.json, manifest.json; `--emit ir`: ir.json only."""
    from genhrl_dsl.atomic import write_atomic
    from genhrl_dsl.check.ir import program_json_schema
    from genhrl_dsl.diagnostics.render import render_text

    spec = Path(arguments.file)
    result = _check_path(spec, arguments)
    color = _use_color(arguments.color, sys.stderr)
    diagnostics = _without_lint_only(result.diagnostics)
    if diagnostics:
        sys.stderr.write(render_text(diagnostics, result.sources, color=color))
    if result.program is None:
        return _exit_code(diagnostics) or EXIT_ERRORS
    output = Path(arguments.output)
    if output.exists() and not output.is_dir():
        print(f"genhrlc: {output} exists and is not a folder", file=sys.stderr)
        return EXIT_USAGE
    names = ("ir.json",) if arguments.emit == "ir" else ("scene.xml", "ir.json", "manifest.json")
    existing = [name for name in names if (output / name).exists()]
    if existing and not arguments.force:
        print(f"genhrlc: {output / existing[0]} exists; pass --force to overwrite the build in {output}", file=sys.stderr)
        return EXIT_USAGE
    try:
        if arguments.emit == "ir":
            write_atomic(output / "ir.json", result.program.model_dump_json(indent=2) + "\n")
        else:
            from genhrl_dsl.compile import compile_program

            build = compile_program(result.program, output, spec_dir=spec.parent)
            if build.diagnostics:
                sys.stderr.write(render_text(list(build.diagnostics), result.sources, color=color))
            if not build.ok:
                return EXIT_ERRORS
        write_atomic(output / "ir.schema.json", json.dumps(program_json_schema(), indent=2) + "\n")
    except OSError as error:
        print(f"genhrlc: cannot write to {output}: {error.strerror or error}", file=sys.stderr)
        return EXIT_USAGE
    print(f"wrote {', '.join(str(output / name) for name in names)}", file=sys.stderr)
    return EXIT_OK


def review(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.cli.review import render_review
    from genhrl_dsl.diagnostics.render import render_text

    result = _check_path(Path(arguments.file), arguments)
    diagnostics = _without_lint_only(result.diagnostics)
    color = _use_color(arguments.color)
    if result.program is not None:
        sys.stdout.write(render_review(result.program, color=color))
    if diagnostics or result.program is None:
        sys.stdout.write(render_text(diagnostics, result.sources, color=color))
    return _exit_code(diagnostics)


def explain(arguments: argparse.Namespace) -> int:
    import difflib

    from genhrl_dsl.diagnostics import lookup_code

    codes = _every_code()
    if arguments.list or not arguments.code:
        for info in codes:
            print(f"{info.code}  {info.severity.value:<7}  {info.name:<34} {info.summary}")
        return EXIT_OK
    info = lookup_code(arguments.code)
    if info is None:
        close = difflib.get_close_matches(arguments.code.upper(), [c.code for c in codes] + [c.name for c in codes], n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else "; `genhrlc explain --list` lists them"
        print(f"genhrlc: unknown diagnostic code {arguments.code!r}{hint}", file=sys.stderr)
        return EXIT_USAGE
    lint_note = " (reported by `genhrlc lint` only)" if info.lint_only else ""
    print(f"# {info.code} {info.name} ({info.severity.value}, {info.category}){lint_note}\n")
    print(info.summary + "\n")
    print(info.doc)
    return EXIT_OK


def schema(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.check.ir import program_json_schema

    print(json.dumps(program_json_schema(), indent=2))
    return EXIT_OK


def lsp(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.lsp.server import serve

    return serve(arguments.log_level)
