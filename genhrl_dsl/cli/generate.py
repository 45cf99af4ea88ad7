"""`genhrlc generate`: a task description in, a checked spec and its generation record out.

A provider failure (missing key, 401, 429 or 5xx after the bounded retries, timeout, unreachable
server) is one line on stderr and exit 2; a spec that still has errors after the repair rounds
is not written: its best attempt and that attempt's diagnostics are saved beside it, exit 1.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_ERRORS, EXIT_USAGE = 0, 1, 2


def add_generate_parser(subparsers) -> None:
    command = subparsers.add_parser(
        "generate", help="write a spec from a task description with a language model",
        description="Generate a checked .genhrl spec from a task description: scene and hierarchy first, "
        "then each skill, every answer checked and repaired from the compiler's diagnostics.",
    )
    command.add_argument("task", metavar="TASK", help="the task, in words")
    command.add_argument("--provider", required=True, choices=("gemini", "anthropic", "openai"),
                         help="the SDK to talk through; `openai` with --base-url covers vLLM, llama.cpp and Ollama")
    command.add_argument("--model", help="model name (default: the provider's current flagship)")
    command.add_argument("--robot", choices=_robot_ids(), default="unitree_g1",
                         help="the built-in robot the spec is for (default: unitree_g1; point_mass trains in minutes on a CPU)")
    command.add_argument("--base-url", metavar="URL", help="an API endpoint other than the provider's own (e.g. http://127.0.0.1:8000/v1)")
    command.add_argument("-o", "--output", required=True, metavar="FILE", help="the spec to write (FILE.genhrl); the record goes to FILE.generation.json")
    command.add_argument("--force", action="store_true", help="overwrite existing output files")
    command.add_argument("--rounds", type=int, default=3, metavar="N", help="repair rounds per stage (default: 3)")
    command.add_argument("--grammar", choices=("off", "openai-tool", "vllm"), default="off",
                         help="grammar-constrained decoding: an OpenAI custom tool with a Lark grammar, or vLLM structured outputs (default: off)")
    command.add_argument("--timeout", type=float, default=120.0, metavar="SECONDS", help="per request (default: 120)")
    command.add_argument("--retries", type=int, default=3, metavar="N", help="retries on 429, 5xx, timeouts (default: 3)")
    command.add_argument("--max-retry-wait", type=float, default=60.0, metavar="SECONDS", help="longest wait before a retry, whatever Retry-After says (default: 60)")
    command.add_argument("--max-tokens", type=int, default=8192, metavar="N", help="per answer (default: 8192)")
    command.add_argument("--review", action="store_true", help="show the checked spec's summary and ask before writing it (or edit it first)")
    command.set_defaults(handler=generate_command)


def generate_command(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.llm.providers import DEFAULT_MODELS, ProviderConfig, ProviderError, connect
    from genhrl_dsl.llm.records import best_attempt_paths, record_path

    spec = Path(arguments.output)
    if spec.suffix != ".genhrl":
        return _fail(f"{spec}: the output must end in .genhrl", EXIT_USAGE)
    outputs = [spec, record_path(spec), *best_attempt_paths(spec)]
    existing = [path for path in outputs if path.exists()]
    if existing and not arguments.force:
        return _fail(f"{existing[0]} exists; pass --force to overwrite", EXIT_USAGE)
    if arguments.rounds < 0 or arguments.retries < 0:
        return _fail("--rounds and --retries must be at least 0", EXIT_USAGE)
    config = ProviderConfig(
        arguments.provider, arguments.model or DEFAULT_MODELS[arguments.provider], arguments.base_url,
        arguments.timeout, arguments.retries, arguments.max_retry_wait, arguments.max_tokens, arguments.grammar,
    )
    from genhrl_dsl.robots import get_binding

    binding = get_binding(arguments.robot)
    tables = _tables(binding)
    if isinstance(tables, str):
        return _fail(tables, EXIT_USAGE)
    started = time.monotonic()
    try:
        model = connect(config)
        generation = _generate(model, tables, binding, arguments, spec)
    except ProviderError as error:
        return _fail(str(error), EXIT_USAGE)
    return _finish(generation, config, arguments, spec, time.monotonic() - started)


def _robot_ids() -> tuple[str, ...]:
    from genhrl_dsl.robots.binding import BINDINGS

    return tuple(BINDINGS)


def _tables(binding):
    from genhrl_dsl.robots import RobotResolutionError, load_tables

    try:
        return load_tables(binding)
    except RobotResolutionError as error:
        return f"cannot load the robot: {error}"


def _generate(model, tables, binding, arguments, spec: Path):
    from genhrl_dsl.llm.pipeline import Settings, generate

    settings = Settings(
        arguments.task, spec.name, spec.parent.resolve(), robot_name=binding.spec_name, robot_binding=binding.id,
        repair_rounds=arguments.rounds, constrain=arguments.grammar != "off",
    )
    return generate(model, tables, settings)


def _finish(generation, config, arguments, spec: Path, seconds: float) -> int:
    from genhrl_dsl.atomic import write_atomic
    from genhrl_dsl.diagnostics.render import render_text
    from genhrl_dsl.llm.records import best_attempt_paths, build_record, diagnostics_json, record_path, write_record

    rounds = sum(len(stage.rounds) for stage in generation.stages)
    if not generation.clean:
        best, best_diagnostics = best_attempt_paths(spec)
        write_atomic(best, generation.spec)
        write_atomic(best_diagnostics, diagnostics_json(generation))
        write_record(record_path(spec), build_record(generation, config, arguments.task, "failed", seconds))
        sys.stderr.write(render_text(generation.check.diagnostics, generation.check.sources))
        return _fail(f"no clean spec after {rounds} answers; best attempt in {best}, diagnostics in {best_diagnostics}, record in {record_path(spec)}", EXIT_ERRORS)
    text = generation.spec
    if arguments.review:
        text = _review(generation, spec)
        if text is None:
            write_record(record_path(spec), build_record(generation, config, arguments.task, "rejected", seconds))
            return _fail(f"not written; record in {record_path(spec)}", EXIT_ERRORS)
    write_atomic(spec, text)
    outcome = "written" if text == generation.spec else "written after edits"
    write_record(record_path(spec), build_record(generation, config, arguments.task, outcome, seconds))
    print(f"wrote {spec} ({rounds} answers) and {record_path(spec)}", file=sys.stderr)
    return EXIT_OK


def _review(generation, spec: Path) -> str | None:
    """The paper's human check: show the summary, then write, edit (re-checked) or drop the spec."""
    from genhrl_dsl.check import check_text
    from genhrl_dsl.cli.review import render_review
    from genhrl_dsl.diagnostics.render import render_text

    text, result = generation.spec, generation.check
    while True:
        if result.program is not None:
            sys.stdout.write(render_review(result.program))
        if result.diagnostics:
            sys.stdout.write(render_text(result.diagnostics, result.sources))
        answer = _ask(f"write {spec}? [y]es, [e]dit, [n]o: ")
        if answer in ("y", "yes") and not result.errors:
            return text
        if answer in ("e", "edit"):
            text = _edit(text)
            result = check_text(text, spec.name, spec_dir=spec.parent.resolve())
            continue
        if answer in ("n", "no", None):
            return None
        if result.errors:
            print("the spec has errors: edit it or answer n", file=sys.stderr)


def _ask(question: str) -> str | None:
    sys.stdout.write(question)
    sys.stdout.flush()
    line = sys.stdin.readline()
    return line.strip().lower() if line else None


def _edit(text: str) -> str:
    # Imported here: `genhrlc`'s parser imports this module for every command, `check` included.
    import shlex
    import subprocess
    import tempfile

    editor = shlex.split(os.environ.get("VISUAL") or os.environ.get("EDITOR") or "vi")
    with tempfile.TemporaryDirectory(prefix="genhrlc-review-") as folder:
        path = Path(folder) / "spec.genhrl"
        path.write_text(text, encoding="utf-8")
        subprocess.run([*editor, str(path)], check=False)
        return path.read_text(encoding="utf-8")


def _fail(message: str, code: int) -> int:
    print(f"genhrlc: {message}", file=sys.stderr)
    return code
