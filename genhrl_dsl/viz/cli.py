"""`genhrlc view SPEC`: a spec's compiled scene in meshcat, served live or written as a page.

    genhrlc view SPEC [--html FILE [--force]] [--replay ROLLOUT.npz] [--host 127.0.0.1] [--port N] [--open]

The spec is checked and its scene compiled as for training; errors are reported as diagnostics
(exit 1) and a bad rollout, an existing `--html` file or a port in use as one line (exit 2),
never as a traceback. Importing this module is cheap (argparse only), so `genhrlc`'s parser can
add the sub-command without loading meshcat, MuJoCo or NumPy.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_ERRORS, EXIT_USAGE = 0, 1, 2
"""genhrlc's exit codes: clean, diagnostics at error level, usage or I/O problems."""


def add_view_parser(subparsers) -> argparse.ArgumentParser:
    """Add `view` to genhrlc's sub-command parsers."""
    view = subparsers.add_parser(
        "view", help="show the compiled scene in meshcat",
        description="Compile a spec's scene and show it in meshcat: served on 127.0.0.1 until Ctrl-C, "
        "or written as a self-contained HTML page with --html. --replay animates a saved rollout.",
    )
    view.add_argument("file", metavar="SPEC", help=".genhrl spec file")
    view.add_argument("--html", metavar="FILE", help="write a static page that works offline, instead of serving")
    view.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    view.add_argument("--replay", metavar="ROLLOUT.npz", help="animate a rollout saved by genhrl_dsl.viz.save_rollout")
    view.add_argument("--host", default="127.0.0.1", help="address to serve on (default: 127.0.0.1, this machine only)")
    view.add_argument("--port", type=_port, metavar="N", help="HTTP port (default: the first free one from 7000)")
    view.add_argument("--open", action="store_true", help="open the page in a web browser")
    view.add_argument("--root", metavar="DIR", help="project folder that imports must stay inside")
    view.add_argument("--color", choices=("auto", "always", "never"), default="auto")
    view.set_defaults(handler=view_command)
    return view


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number (1 to 65535)")
    return int(text)


def view_command(arguments: argparse.Namespace) -> int:
    """Run `genhrlc view`; returns the exit code."""
    from genhrl_dsl.viz.meshcat_import import import_meshcat

    spec = Path(arguments.file)
    page = Path(arguments.html) if arguments.html else None
    if page is not None and page.exists() and not arguments.force:
        return _fail(f"{page} exists; pass --force to overwrite it")
    try:
        import_meshcat()
    except ImportError as error:
        return _fail(f"genhrlc view needs meshcat ({error}): pip install meshcat")
    from genhrl_dsl.check import check_path
    from genhrl_dsl.compile import build_model
    from genhrl_dsl.viz.replay import RolloutError

    result = check_path(spec, root=Path(arguments.root) if arguments.root else None)
    diagnostics = _reported(result.diagnostics)
    _show(diagnostics, result.sources, arguments.color)
    if result.program is None or _has_errors(diagnostics):
        return EXIT_USAGE if any(d.code == "GH010" for d in diagnostics) else EXIT_ERRORS
    build = build_model(result.program, spec_dir=spec.parent)
    _show(list(build.diagnostics), result.sources, arguments.color)
    if build.scene is None:
        return EXIT_ERRORS
    try:
        commands = _commands(result.program, build.scene, spec, arguments.replay)
    except RolloutError as error:
        return _fail(str(error))
    if page is not None:
        return _write_page(page, commands, spec, arguments.open)
    return _serve(commands, arguments.host, arguments.port, arguments.open)


def _commands(program, compiled, spec: Path, replay: str | None) -> list:
    from genhrl_dsl.compile.scene import robot_mjcf
    from genhrl_dsl.robots import RobotResolutionError
    from genhrl_dsl.viz.meshcat_scene import build_viewer_scene, scene_commands
    from genhrl_dsl.viz.replay import load_rollout, replay_commands, skill_segments

    try:
        mjcf = robot_mjcf(program.robot, spec.parent)
    except RobotResolutionError:
        mjcf = None
    scene = build_viewer_scene(compiled, mjcf)
    for note in (scene.robot_note, *(f"cannot draw {geom}" for geom in scene.skipped)):
        if note:
            print(f"genhrlc: note: {note}", file=sys.stderr)
    commands = scene_commands(scene)
    if replay is None:
        return commands
    rollout = load_rollout(Path(replay), model=compiled.model, skills=[skill.name for skill in program.skills])
    print(f"replaying {rollout.steps} steps ({rollout.steps * rollout.ctrl_dt:.2f} s) of {replay}", file=sys.stderr)
    for name, first, last in skill_segments(rollout):
        print(f"  {name}: steps {first}-{last}", file=sys.stderr)
    return commands + replay_commands(scene, compiled.model, rollout)


def _write_page(page: Path, commands: list, spec: Path, open_browser: bool) -> int:
    from genhrl_dsl.atomic import write_atomic
    from genhrl_dsl.viz.publish import static_page

    text = static_page(commands, title=f"genhrlc view {spec.name}")
    try:
        write_atomic(page, text)
    except OSError as error:
        return _fail(f"cannot write {page}: {error.strerror or error}")
    print(f"wrote {page} ({len(text.encode('utf-8')) / 2**20:.1f} MiB)", file=sys.stderr)
    if open_browser:
        import webbrowser

        webbrowser.open(page.resolve().as_uri())
    return EXIT_OK


def _serve(commands: list, host: str, port: int | None, open_browser: bool) -> int:
    from genhrl_dsl.viz.publish import ServeError, serve

    def ready(url: str) -> None:
        print(f"meshcat viewer at {url} (Ctrl-C to stop)", flush=True)
        if open_browser:
            import webbrowser

            webbrowser.open(url)

    try:
        serve(commands, host, port, ready)
    except ServeError as error:
        return _fail(str(error))
    print("viewer stopped", file=sys.stderr)
    return EXIT_OK


def _reported(diagnostics) -> list:
    """The diagnostics `genhrlc check` reports: lint-only codes are left to `genhrlc lint`."""
    from genhrl_dsl.diagnostics import lookup_code

    return [d for d in diagnostics if not ((info := lookup_code(d.code)) and info.lint_only)]


def _has_errors(diagnostics) -> bool:
    from genhrl_dsl.diagnostics import Severity

    return any(d.severity is Severity.ERROR for d in diagnostics)


def _show(diagnostics: list, sources, color: str) -> None:
    if not diagnostics:
        return
    from genhrl_dsl.diagnostics.render import render_text

    use_color = color == "always" or (color == "auto" and not os.environ.get("NO_COLOR") and sys.stderr.isatty())
    sys.stderr.write(render_text(diagnostics, sources, color=use_color))


def _fail(message: str) -> int:
    print(f"genhrlc: {message}", file=sys.stderr)
    return EXIT_USAGE
