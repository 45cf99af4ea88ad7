"""The product's promise on bad input: a diagnostic and exit 1 or 2, never a traceback or a hang.

Everything here goes through the real command line in a fresh process (`python -m genhrl_dsl`),
because a traceback, a RecursionError or a hang is a property of the whole program, not of one
function. Every run has a timeout.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import requires_g1

REPO = Path(__file__).resolve().parents[1]
TIMEOUT_S = 60

G1_SPEC = """genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }

scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
}

skill cross level 0 {
  reward {
    main cross = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0.5];
  }
  success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and upright(g1, 20 deg) for 0.5 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  timeout 10 s;
}
"""

SMALL_SPEC = """genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

skill reach level 0 {
  let goal = [1.2, -0.8, 0.1] m;
  reward {
    main approach = -dist_xy(pm, goal) scale 1 m clip [-3, 0];
  }
  success dist_xy(pm, goal) < 0.1 m for 0.5 s;
  timeout 5 s;
}
"""


def genhrlc(*arguments: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run the real CLI in a fresh process (the environment carries MENAGERIE_ROOT and the
    session's private GENHRL_CACHE_DIR, set by conftest)."""
    return subprocess.run(
        [sys.executable, "-m", "genhrl_dsl", *map(str, arguments)],
        cwd=cwd,
        env={**os.environ, "NO_COLOR": "1", "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )


def assert_reported(run: subprocess.CompletedProcess[str], *codes: str, exit_code: int | None = None) -> str:
    """The run ended with a diagnostic (1) or a usage problem (2), never with a traceback."""
    output = run.stdout + run.stderr
    assert "Traceback" not in output and "internal error" not in output, output
    assert run.returncode in {1, 2}, (run.returncode, output)
    if exit_code is not None:
        assert run.returncode == exit_code, output
    for code in codes:
        assert f"[{code}]" in output, output
    return output


@pytest.fixture
def spec(tmp_path: Path):
    def write(content: str | bytes, name: str = "spec.genhrl") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        return path

    return write


# ---------------------------------------------------------------- bytes that are not a spec


@pytest.mark.parametrize("size", [1, 64, 4096, 1 << 20])
def test_random_bytes(spec, tmp_path: Path, size: int) -> None:
    path = spec(os.urandom(size))
    output = assert_reported(genhrlc("check", path, cwd=tmp_path), exit_code=1)
    assert "error[GH0" in output


def test_invalid_utf8(spec, tmp_path: Path) -> None:
    path = spec(b"genhrl 0.1;\nskill a level 0 { timeout 1 s; }\n// caf\xe9\n")
    output = assert_reported(genhrlc("check", path, cwd=tmp_path), "GH007", exit_code=1)
    assert "0xe9" in output and ":3:" in output


def test_nul_byte(spec, tmp_path: Path) -> None:
    path = spec(b"genhrl 0.1;\x00skill a level 0 {}")
    output = assert_reported(genhrlc("check", path, cwd=tmp_path), "GH007", exit_code=1)
    assert "offset 11" in output


def test_ten_megabyte_file_is_refused_fast(spec, tmp_path: Path) -> None:
    path = spec(b"genhrl 0.1;\n" + b"// padding padding padding padding\n" * 300_000)
    assert path.stat().st_size > 10_000_000
    start = time.perf_counter()
    run = genhrlc("check", path, cwd=tmp_path)
    elapsed = time.perf_counter() - start
    assert_reported(run, "GH006", exit_code=1)
    assert elapsed < 5.0


def test_endless_device_file_is_refused_not_read_forever(tmp_path: Path) -> None:
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero here")
    assert_reported(genhrlc("check", "/dev/zero", cwd=tmp_path), "GH006", exit_code=1)


def test_empty_file(spec, tmp_path: Path) -> None:
    assert_reported(genhrlc("check", spec(""), cwd=tmp_path), "GH004", exit_code=1)


# ---------------------------------------------------------------- deep, wide and odd expressions


def test_five_thousand_nested_parentheses(spec, tmp_path: Path) -> None:
    path = spec("genhrl 0.1;\nskill a level 0 { let x = " + "(" * 5000 + "1" + ")" * 5000 + "; timeout 1 s; }\n")
    output = assert_reported(genhrlc("check", path, cwd=tmp_path), "GH006", exit_code=1)
    assert "RecursionError" not in output


def flat_sum_spec(terms: int) -> str:
    total = " + ".join(["g1.pelvis.pos.x"] * terms)
    return G1_SPEC.replace("  reward {\n", f"  let total = {total};\n  reward {{\n").replace(
        "  }\n  success", "    shape everything = total scale 1 m clip [0, 1] weight 0.1;\n  }\n  success"
    )


@functools.cache
def deepest_accepted_sum() -> int:
    """The longest flat sum the parser accepts without GH006 (the depth limit, found by bisection)."""
    from genhrl_dsl.syntax.parser import parse_text

    low, high = 1, 3000
    while low < high:
        middle = (low + high + 1) // 2
        if any(d.code == "GH006" for d in parse_text(flat_sum_spec(middle)).diagnostics):
            high = middle - 1
        else:
            low = middle
    return low


COMMANDS = [("check",), ("lint",), ("fmt", "--check"), ("review",)]


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_three_thousand_term_sum_is_a_diagnostic_in_every_stage(spec, tmp_path: Path, command) -> None:
    path = spec(flat_sum_spec(3000))
    run = genhrlc(*command, path, cwd=tmp_path)
    output = run.stdout + run.stderr
    assert "Traceback" not in output and "internal error" not in output and "RecursionError" not in output
    assert run.returncode == 1 and "GH006" in output, output


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_the_deepest_accepted_sum_passes_every_stage(spec, tmp_path: Path, command) -> None:
    terms = deepest_accepted_sum()
    assert terms > 100
    path = spec(flat_sum_spec(terms))
    run = genhrlc(*command, path, cwd=tmp_path)
    output = run.stdout + run.stderr
    assert "Traceback" not in output and "internal error" not in output, output[-2000:]
    assert run.returncode in {0, 1}, output[-2000:]


def test_the_deepest_accepted_sum_compiles_to_ir(spec, tmp_path: Path) -> None:
    path = spec(flat_sum_spec(deepest_accepted_sum()))
    run = genhrlc("compile", "--emit", "ir", "-o", tmp_path / "out", path, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-2000:]


@pytest.mark.parametrize(
    ("statement", "code"),
    [("timeout 1e999 s;", "GH008"), ("let big = 1e999 m;", "GH008"), ("let x = nan; timeout 1 s;", "GH101")],
)
def test_non_finite_literals(spec, tmp_path: Path, statement: str, code: str) -> None:
    path = spec(G1_SPEC.replace("  timeout 10 s;\n", f"  {statement}\n"))
    assert_reported(genhrlc("check", path, cwd=tmp_path), code, exit_code=1)


def test_many_syntax_errors_are_capped(spec, tmp_path: Path) -> None:
    path = spec("genhrl 0.1;\n" + "skill a level 0 { timeout 1 s }\n" * 200)
    output = assert_reported(genhrlc("check", path, cwd=tmp_path), "GH001", exit_code=1)
    assert output.count("error[GH001]") <= 25


# ---------------------------------------------------------------- files that cannot be read


def test_a_directory(tmp_path: Path) -> None:
    (tmp_path / "specs").mkdir()
    output = assert_reported(genhrlc("check", "specs", cwd=tmp_path), "GH010", exit_code=2)
    assert "is a directory" in output


def test_a_missing_file(tmp_path: Path) -> None:
    output = assert_reported(genhrlc("check", "nowhere.genhrl", cwd=tmp_path), "GH010", exit_code=2)
    assert "no such file" in output


def test_an_unreadable_file(spec, tmp_path: Path) -> None:
    path = spec(SMALL_SPEC)
    path.chmod(0)
    try:
        if os.access(path, os.R_OK):
            pytest.skip("this user (root) reads files whatever their permissions")
        output = assert_reported(genhrlc("check", path, cwd=tmp_path), "GH010", exit_code=2)
        assert "permission denied" in output
    finally:
        path.chmod(0o644)


def test_one_bad_file_among_good_ones_still_reports_the_others(spec, tmp_path: Path) -> None:
    good = spec(SMALL_SPEC, "good.genhrl")
    broken = spec(SMALL_SPEC.replace("timeout 5 s;", "timeout 5 sec;"), "broken.genhrl")
    output = assert_reported(genhrlc("check", good, "missing.genhrl", broken, cwd=tmp_path), "GH010", "GH009", exit_code=2)
    assert "broken.genhrl:" in output


# ---------------------------------------------------------------- imports confined to the project


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A project folder with a library spec inside and a secret spec just outside it."""
    root = tmp_path / "project"
    (root / "lib").mkdir(parents=True)
    (root / "lib" / "skills.genhrl").write_text("genhrl 0.1;\n// a library with nothing in it yet\n")
    (tmp_path / "outside.genhrl").write_text(SMALL_SPEC)
    return root


def importing(project: Path, target: str) -> Path:
    path = project / "main.genhrl"
    path.write_text(SMALL_SPEC.replace("genhrl 0.1;\n", f'genhrl 0.1;\n\nimport "{target}";\n'))
    return path


def test_import_inside_the_project_is_read(project: Path) -> None:
    run = genhrlc("check", importing(project, "lib/skills.genhrl"), cwd=project)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.parametrize("target", ["../outside.genhrl", "lib/../../outside.genhrl"])
def test_import_escaping_with_dot_dot(project: Path, target: str) -> None:
    output = assert_reported(genhrlc("check", importing(project, target), cwd=project), "GH010", exit_code=2)
    assert "leaves the project folder" in output


def test_import_of_an_absolute_path(project: Path) -> None:
    target = str(project.parent / "outside.genhrl")
    output = assert_reported(genhrlc("check", importing(project, target), cwd=project), "GH010", exit_code=2)
    assert "relative to the importing file" in output


def test_import_through_a_symlink_out_of_the_project(project: Path) -> None:
    (project / "lib" / "link.genhrl").symlink_to(project.parent / "outside.genhrl")
    output = assert_reported(genhrlc("check", importing(project, "lib/link.genhrl"), cwd=project), "GH010", exit_code=2)
    assert "leaves the project folder" in output


def test_import_of_a_missing_file(project: Path) -> None:
    output = assert_reported(genhrlc("check", importing(project, "lib/none.genhrl"), cwd=project), "GH010", exit_code=2)
    assert "main.genhrl:3:1" in output  # the import statement is the place reported


def test_import_cycle(project: Path) -> None:
    (project / "a.genhrl").write_text('genhrl 0.1;\nimport "b.genhrl";\n')
    (project / "b.genhrl").write_text('genhrl 0.1;\nimport "a.genhrl";\n')
    output = assert_reported(genhrlc("check", project / "a.genhrl", cwd=project), "GH010", exit_code=2)
    assert "forms a cycle" in output


# ---------------------------------------------------------------- writes never destroy a user's file


def test_compile_onto_an_existing_file_leaves_it_alone(spec, tmp_path: Path) -> None:
    path = spec(SMALL_SPEC)
    precious = tmp_path / "notes.txt"
    precious.write_text("my notes\n")
    output = assert_reported(genhrlc("compile", "--emit", "ir", "-o", precious, path, cwd=tmp_path), exit_code=2)
    assert "is not a folder" in output
    assert precious.read_text() == "my notes\n"


def test_compile_does_not_overwrite_ir_without_force(spec, tmp_path: Path) -> None:
    path = spec(SMALL_SPEC)
    out = tmp_path / "out"
    out.mkdir()
    (out / "ir.json").write_text("{}\n")
    output = assert_reported(genhrlc("compile", "--emit", "ir", "-o", out, path, cwd=tmp_path), exit_code=2)
    assert "--force" in output and (out / "ir.json").read_text() == "{}\n"
    forced = genhrlc("compile", "--emit", "ir", "-o", out, "--force", path, cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert json.loads((out / "ir.json").read_text())["skills"][0]["name"] == "reach"


def test_compile_into_a_folder_below_a_file(spec, tmp_path: Path) -> None:
    path = spec(SMALL_SPEC)
    (tmp_path / "blocker").write_text("x\n")
    output = assert_reported(genhrlc("compile", "--emit", "ir", "-o", tmp_path / "blocker" / "out", path, cwd=tmp_path), exit_code=2)
    assert "genhrlc:" in output and (tmp_path / "blocker").read_text() == "x\n"


def test_compile_into_an_unwritable_folder(spec, tmp_path: Path) -> None:
    path = spec(SMALL_SPEC)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("this user (root) writes anywhere")
        output = assert_reported(genhrlc("compile", "--emit", "ir", "-o", locked, path, cwd=tmp_path), exit_code=2)
        assert "cannot write" in output and list(locked.iterdir()) == []
    finally:
        locked.chmod(0o755)


@pytest.mark.parametrize(
    "content",
    [
        "genhrl 0.1;\nskill a level 0 {\n  timeout 10 s\n  success x > 1 m;\n",
        "skill a level 0 { timeout 10 s; }\n",
        "genhrl 0.1;\nskill a level 0 { timeout 0.5 sec; }\n",
        b"genhrl 0.1;\nskill a level 0 { timeout 1 s; }\n\xff\xfe\n",
        b"genhrl 0.1;\x00\n",
        b"genhrl 0.1;\n" + b"// padding padding padding padding\n" * 150_000,
    ],
    ids=["missing-semicolon", "no-header", "unknown-unit", "bad-utf8", "nul", "too-large"],
)
def test_fmt_never_touches_a_file_it_cannot_read_whole(spec, tmp_path: Path, content) -> None:
    path = spec(content)
    before = path.read_bytes()
    for command in (("fmt",), ("fmt", "--diff")):
        run = genhrlc(*command, path, cwd=tmp_path)
        assert_reported(run, exit_code=1)
        assert path.read_bytes() == before, command


# ---------------------------------------------------------------- start-up stays light


@requires_g1
def test_check_imports_no_numeric_or_physics_library_on_a_warm_cache(spec, tmp_path: Path) -> None:
    g1 = spec(G1_SPEC, "g1.genhrl")
    small = spec(SMALL_SPEC, "small.genhrl")
    program = (
        "import sys\n"
        "from genhrl_dsl.cli import main\n"
        f"codes = [main(['check', {str(g1)!r}, {str(small)!r}]) for _ in range(2)]\n"
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('jax', 'numpy', 'trimesh', 'mujoco', 'fcl', 'scipy'))\n"
        "print('EXIT', codes)\n"
        "print('HEAVY', heavy)\n"
    )
    genhrlc("check", g1, cwd=tmp_path)  # warm the caches (lark tables, robot tables)
    run = subprocess.run(
        [sys.executable, "-c", program], cwd=tmp_path, capture_output=True, text=True, timeout=TIMEOUT_S,
        env={**os.environ, "NO_COLOR": "1", "PYTHONPATH": str(REPO)},
    )
    assert "EXIT [0, 0]" in run.stdout, run.stdout + run.stderr
    assert "HEAVY []" in run.stdout, run.stdout
