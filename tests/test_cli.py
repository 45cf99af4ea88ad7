"""`genhrlc` end to end: every subcommand in a fresh process, its exit code and its output.

The specs are written here (small point-mass programs) so the command line is tested apart
from the canonical specs; each run has a timeout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

from genhrl_dsl.check.catalogue import load_all
from genhrl_dsl.check.ir import Program
from genhrl_dsl.diagnostics import lookup_code
from genhrl_dsl.syntax.parser import parse_text

REPO = Path(__file__).resolve().parents[1]
SARIF_SCHEMA = REPO / "tests" / "data" / "sarif" / "sarif-schema-2.1.0.json"
TIMEOUT_S = 60

CLEAN = """genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

skill tour level 1 {
  children [to_a, to_b];
  success dist_xy(pm, [1, 1, 0.1] m) < 0.1 m for 0.5 s;
  timeout 10 s;
}

skill to_a level 0 {
  reward {
    main approach = -dist_xy(pm, [1, 0, 0.1] m) scale 1 m clip [-3, 0];
  }
  success dist_xy(pm, [1, 0, 0.1] m) < 0.1 m for 0.5 s;
  timeout 5 s;
}

skill to_b level 0 {
  init after to_a;
  reward {
    main approach = -dist_xy(pm, [1, 1, 0.1] m) scale 1 m clip [-3, 0];
    penalty effort = sum_sq(pm.action) weight 0.05;
  }
  success dist_xy(pm, [1, 1, 0.1] m) < 0.1 m for 0.5 s;
  timeout 5 s;
}
"""

WITH_CRATE = """genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

scene room {
  object crate : box { size [0.4, 0.4, 0.4] m; pos [2, 0, HEIGHT] m; static; }
}

skill reach level 0 {
  reward {
    main approach = -dist_xy(pm, crate) scale 1 m clip [-3, 0];
  }
  success dist_xy(pm, crate) < 0.5 m for 0.5 s;
  timeout 5 s;
}
"""
FLOATING = WITH_CRATE.replace("HEIGHT", "1.5")  # GH603, a warning
RESTING = WITH_CRATE.replace("HEIGHT", "0.2")
MISSPELT = RESTING.replace("-dist_xy(pm, crate)", "-dist_xy(pm, crat)")  # GH101 with a safe fix
ERRORS = CLEAN.replace("timeout 10 s;", "timeout 10 m;").replace("[1, 0, 0.1] m) < 0.1 m", "[1, 0, 0.1] m) < 0.1 s")


def every_code() -> list[str]:
    import genhrl_dsl.compile.codes  # noqa: F401  (the back end's codes are documented too)

    return [info.code for info in load_all() if info.category != "test"]  # not tests' own codes


def genhrlc(*arguments: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "genhrl_dsl", *map(str, arguments)],
        cwd=cwd,
        env={**os.environ, "NO_COLOR": "1", "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )


def clean_output(run: subprocess.CompletedProcess[str]) -> str:
    output = run.stdout + run.stderr
    assert "Traceback" not in output and "internal error" not in output, output
    return output


@pytest.fixture
def write(tmp_path: Path):
    def write(content: str, name: str = "spec.genhrl") -> Path:
        path = tmp_path / name
        path.write_text(content, encoding="utf-8")
        return path

    return write


# ---------------------------------------------------------------- check and its formats


def test_check_clean_spec_exits_0(write, tmp_path: Path) -> None:
    run = genhrlc("check", write(CLEAN), cwd=tmp_path)
    assert run.returncode == 0 and "no problems found" in clean_output(run)


def test_check_with_only_warnings_exits_0(write, tmp_path: Path) -> None:
    run = genhrlc("check", write(FLOATING), cwd=tmp_path)
    output = clean_output(run)
    assert run.returncode == 0, output
    assert "warning[GH603]" in output and "error[" not in output


def test_check_with_errors_exits_1(write, tmp_path: Path) -> None:
    run = genhrlc("check", write(ERRORS), cwd=tmp_path)
    output = clean_output(run)
    assert run.returncode == 1
    assert output.count("error[GH201]") == 2 and "spec.genhrl:8:" in output and "2 errors" in output


def test_json_format(write, tmp_path: Path) -> None:
    run = genhrlc("check", "--format", "json", write(ERRORS), cwd=tmp_path)
    assert run.returncode == 1
    document = json.loads(run.stdout)
    assert document["version"] == 1 and document["summary"]["errors"] == 2
    first = document["diagnostics"][0]
    assert set(first) == {"code", "name", "severity", "message", "file", "span", "source_line", "labels", "help", "fix"}
    assert (first["code"], first["name"], first["severity"]) == ("GH201", "dimension-mismatch", "error")
    assert first["file"] == "spec.genhrl"
    assert set(first["span"]) == {"start", "end", "line", "column", "end_line", "end_column"}
    assert first["source_line"] == ERRORS.splitlines()[first["span"]["line"] - 1]


@pytest.fixture(scope="module")
def sarif_validator() -> jsonschema.protocols.Validator:
    schema = json.loads(SARIF_SCHEMA.read_bytes())
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema, format_checker=cls.FORMAT_CHECKER)


def test_sarif_format_is_valid_and_lists_every_code(write, tmp_path: Path, sarif_validator) -> None:
    run = genhrlc("check", "--format", "sarif", write(ERRORS), write(FLOATING, "warn.genhrl"), cwd=tmp_path)
    assert run.returncode == 1
    log = json.loads(run.stdout)
    sarif_validator.validate(log)
    (sarif_run,) = log["runs"]
    rule_ids = [rule["id"] for rule in sarif_run["tool"]["driver"]["rules"]]
    assert rule_ids == every_code()
    assert len(rule_ids) == len(set(rule_ids))
    levels = sorted((r["ruleId"], r["level"]) for r in sarif_run["results"])
    assert levels == [("GH201", "error"), ("GH201", "error"), ("GH603", "warning")]


def test_github_format(write, tmp_path: Path) -> None:
    run = genhrlc("check", "--format", "github", write(ERRORS), write(FLOATING, "warn.genhrl"), cwd=tmp_path)
    assert run.returncode == 1
    lines = run.stdout.splitlines()
    assert len(lines) == 3
    assert all(line.startswith(("::error ", "::warning ")) for line in lines)
    assert lines[0].startswith("::error file=spec.genhrl,line=8,")
    assert lines[-1].startswith("::warning file=warn.genhrl,")


# ---------------------------------------------------------------- lint, fmt


def test_lint_fix_applies_the_safe_did_you_mean(write, tmp_path: Path) -> None:
    path = write(MISSPELT)
    before = genhrlc("check", path, cwd=tmp_path)
    assert before.returncode == 1 and "did you mean `crate`?" in clean_output(before)
    run = genhrlc("lint", "--fix", path, cwd=tmp_path)
    assert run.returncode == 0, clean_output(run)
    assert "fixed spec.genhrl" in run.stderr
    assert path.read_text() == RESTING
    after = genhrlc("check", path, cwd=tmp_path)
    assert after.returncode == 0 and "no problems found" in after.stdout


def test_lint_fix_goes_on_until_nothing_is_left_to_fix(write, tmp_path: Path) -> None:
    # the typo is an error, which hides the formatting lint until it is fixed
    path = write(MISSPELT.replace("  timeout 5 s;", "timeout   5 s ;"))
    run = genhrlc("lint", "--fix", path, cwd=tmp_path)
    assert run.returncode == 0 and "no problems found" in clean_output(run)
    assert run.stderr.count("fixed spec.genhrl") == 2
    assert path.read_text() == RESTING


def test_lint_fix_inserts_a_missing_semicolon(write, tmp_path: Path) -> None:
    path = write(CLEAN.replace("timeout 10 s;", "timeout 10 s"))
    run = genhrlc("lint", "--fix", path, cwd=tmp_path)
    assert run.returncode == 0, clean_output(run)
    assert path.read_text() == CLEAN


def test_fmt_check_then_fmt(write, tmp_path: Path) -> None:
    messy = CLEAN.replace("skill to_a level 0 {\n  reward {", "skill   to_a level 0 {\n\n\n  reward   {").replace("  timeout 5 s;", "timeout 5 s ;")
    path = write(messy)
    check = genhrlc("fmt", "--check", path, cwd=tmp_path)
    assert check.returncode == 1 and "would reformat" in clean_output(check)
    assert path.read_text() == messy
    diff = genhrlc("fmt", "--diff", path, cwd=tmp_path)
    assert diff.returncode == 1 and "+  timeout 5 s;" in diff.stdout and path.read_text() == messy
    fmt = genhrlc("fmt", path, cwd=tmp_path)
    assert fmt.returncode == 0, clean_output(fmt)
    assert path.read_text() == CLEAN
    assert parse_text(messy).module == parse_text(CLEAN).module
    again = genhrlc("fmt", "--check", path, cwd=tmp_path)
    assert again.returncode == 0 and again.stdout == ""


# ---------------------------------------------------------------- compile, review, explain, schema


def test_compile_ir_validates_against_its_schema_and_round_trips(write, tmp_path: Path) -> None:
    out = tmp_path / "build" / "ir"
    run = genhrlc("compile", "--emit", "ir", "-o", out, write(CLEAN), cwd=tmp_path)
    assert run.returncode == 0, clean_output(run)
    text = (out / "ir.json").read_text()
    schema = json.loads((out / "ir.schema.json").read_text())
    document = json.loads(text)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    cls(schema).validate(document)
    program = Program.model_validate_json(text)
    assert program.model_dump_json(indent=2) + "\n" == text
    assert [s.name for s in program.skills] and {s.name for s in program.skills} == {"tour", "to_a", "to_b"}
    assert program.robot.ctrl_dt == pytest.approx(0.02)
    printed = genhrlc("schema", cwd=tmp_path)
    assert printed.returncode == 0 and json.loads(printed.stdout) == schema


def test_compile_a_spec_with_errors_writes_nothing(write, tmp_path: Path) -> None:
    run = genhrlc("compile", "--emit", "ir", "-o", tmp_path / "out", write(ERRORS), cwd=tmp_path)
    assert run.returncode == 1 and "error[GH201]" in clean_output(run)
    assert not (tmp_path / "out").exists()


def test_review_prints_the_hierarchy_and_the_terms(write, tmp_path: Path) -> None:
    run = genhrlc("review", write(CLEAN), cwd=tmp_path)
    output = clean_output(run)
    assert run.returncode == 0
    lines = output.splitlines()
    tree = lines.index("  tour (level 1)")
    assert lines[tree + 1 : tree + 3] == ["  ├─ to_a (level 0)", "  └─ to_b (level 0)"]
    assert "skill to_b  level 0, init after to_a, timeout 5 s" in output
    assert "approach: -dist_xy(" in output and "effort: sum_sq(" in output
    assert "for 0.5 s (25 steps)" in output


def test_explain_prints_the_documentation(tmp_path: Path) -> None:
    run = genhrlc("explain", "GH201", cwd=tmp_path)
    output = clean_output(run)
    assert run.returncode == 0
    assert output.startswith("# GH201 dimension-mismatch (error, types)\n")
    assert lookup_code("GH201").doc in output
    for section in ("## What it does", "## Example", "## Use instead"):
        assert section in output
    by_name = genhrlc("explain", "dimension-mismatch", cwd=tmp_path)
    assert by_name.stdout == run.stdout


def test_explain_unknown_code_exits_2_with_a_hint(tmp_path: Path) -> None:
    run = genhrlc("explain", "GH999", cwd=tmp_path)
    assert run.returncode == 2 and "unknown diagnostic code 'GH999'" in clean_output(run)
    assert "explain --list" in run.stderr or "did you mean" in run.stderr
    near = genhrlc("explain", "GH2O1", cwd=tmp_path)
    assert near.returncode == 2 and "did you mean GH201" in near.stderr


def test_explain_list_lists_every_code(tmp_path: Path) -> None:
    run = genhrlc("explain", "--list", cwd=tmp_path)
    assert run.returncode == 0
    listed = [line.split()[0] for line in run.stdout.splitlines() if line.strip()]
    assert listed == every_code()


# ---------------------------------------------------------------- usage


SUBCOMMANDS = ["check", "lint", "fmt", "compile", "review", "explain", "schema"]


@pytest.mark.parametrize("command", [None, *SUBCOMMANDS])
def test_help_exits_0(tmp_path: Path, command: str | None) -> None:
    run = genhrlc(*([command] if command else []), "--help", cwd=tmp_path)
    assert run.returncode == 0 and run.stdout.startswith("usage: genhrlc")


@pytest.mark.parametrize(
    "arguments",
    [
        ("check", "--bogus", "x.genhrl"),
        ("check",),
        ("check", "--format", "xml", "x.genhrl"),
        ("compile", "x.genhrl"),
        ("frobnicate",),
        (),
    ],
    ids=["unknown-option", "no-file", "bad-format", "missing-emit", "unknown-command", "nothing"],
)
def test_bad_usage_exits_2(tmp_path: Path, arguments) -> None:
    run = genhrlc(*arguments, cwd=tmp_path)
    assert run.returncode == 2 and "usage: genhrlc" in clean_output(run)


def test_version(tmp_path: Path) -> None:
    run = genhrlc("--version", cwd=tmp_path)
    assert run.returncode == 0 and run.stdout.startswith("genhrlc ")
