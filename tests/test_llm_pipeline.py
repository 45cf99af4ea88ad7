"""`genhrlc generate` end to end against the scripted local server, for each provider's protocol."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from genhrl_dsl.cli import main
from tests.llm_server import Answer, Failure, ScriptedServer, Stall

KEY = "sk-test-4f9c2a7e1b0d"
PLAN = """genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }

scene hallway {
  object wall : box { size [0.3, 4.0, 1.2] m; pos [3.15, 0, 0.6] m; static; }
}

skill walk_to_wall level 0 {
  observe [wall];
}

train { envs 4096; budget 100_000_000 steps or 2000 successes; seed 0; }
"""
BLOCK = """skill walk_to_wall level 0 {
  observe [wall];
  let stop_x = wall.front.x - 0.6 m;
  reward {
    main approach = -abs(g1.pelvis.pos.x - stop_x) scale 1 m clip [-4, 0];
    shape centre = -abs(g1.pelvis.pos.y - wall.pos.y) scale 0.5 m clip [-3, 0] weight 0.2;
    penalty effort = sum_sq(g1.action) weight 0.01;
  }
  success abs(g1.pelvis.pos.x - stop_x) < 0.15 m
      and abs(g1.pelvis.pos.y - wall.pos.y) < 0.3 m
      and g1.pelvis.pos.z > 0.65 m
      and upright(g1, 15 deg)
      for 1 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  timeout 10 s;
}
"""
SYNTAX_ERROR = BLOCK.replace("and upright(g1, 15 deg)", "and and upright(g1, 15 deg)")
MISSING_SEMICOLON = BLOCK.replace("timeout 10 s;", "timeout 10 s")
UNKNOWN_BODY = BLOCK.replace("g1.pelvis.pos.z < 0.35 m", "g1.tail_link.pos.z < 0.35 m")
MISSPELT_BODY = BLOCK.replace("g1.pelvis.pos.z < 0.35 m", "g1.pelvs.pos.z < 0.35 m")
UNIT_MISMATCH = BLOCK.replace("g1.pelvis.pos.z > 0.65 m", "g1.pelvis.pos.z > 0.65 s")
BROKEN_OUTPUTS = {"syntax": SYNTAX_ERROR, "misspelt_body": MISSPELT_BODY, "unknown_body": UNKNOWN_BODY, "unit_mismatch": UNIT_MISMATCH}
ENVIRONMENT = {"openai": "OPENAI_API_KEY", "anthropic": "ANTHROPIC_API_KEY", "gemini": "GEMINI_API_KEY"}


def fenced(text: str) -> str:
    return f"Here it is.\n\n```genhrl\n{text}```\n"


def base_url(provider: str, server: ScriptedServer) -> str:
    return server.root + "/v1" if provider == "openai" else server.root


def user_messages(provider: str, request) -> list[str]:
    """The user turns of a request, in the provider's own JSON."""
    if provider == "gemini":
        return [p["text"] for c in request.body["contents"] if c["role"] == "user" for p in c["parts"]]
    return [m["content"] for m in request.body["messages"] if m["role"] == "user"]


def key_header(provider: str, request) -> str:
    """Where each SDK puts the key (this anthropic release sends `Authorization: Bearer`, older ones `x-api-key`)."""
    if provider == "gemini":
        return request.headers["x-goog-api-key"]
    return request.headers.get("x-api-key") or request.headers["authorization"]


@pytest.fixture
def keys(monkeypatch):
    for variable in ("OPENAI_API_KEY", "ANTHROPIC_API_KEY", "GEMINI_API_KEY", "GOOGLE_API_KEY"):
        monkeypatch.delenv(variable, raising=False)
    for variable in ENVIRONMENT.values():
        monkeypatch.setenv(variable, KEY)


def run(provider: str, server: ScriptedServer, output: Path, *extra: str) -> int:
    return main([
        "generate", "The robot walks up to a wall and stops in front of it.", "--provider", provider,
        "--model", "scripted-model", "--base-url", base_url(provider, server), "-o", str(output),
        "--timeout", "1", "--retries", "2", "--max-retry-wait", "0.05", "--rounds", "2", *extra,
    ])


@pytest.mark.parametrize("provider", ["openai", "anthropic", "gemini"])
def test_valid_first_try_writes_spec_and_record_without_the_key(provider, keys, tmp_path, capsys):
    output = tmp_path / "walk.genhrl"
    with ScriptedServer([Answer(fenced(PLAN)), Answer(fenced(BLOCK))]) as server:
        assert run(provider, server, output) == 0
    assert len(server.requests) == 2
    assert all(KEY in key_header(provider, r) for r in server.requests)
    assert "walk_to_wall level 0" in output.read_text()
    assert "main approach" in output.read_text()
    record_text = (tmp_path / "walk.generation.json").read_text()
    record = json.loads(record_text)
    assert KEY not in record_text and KEY not in capsys.readouterr().err
    assert record["outcome"] == "written" and record["provider"] == provider
    assert [s["stage"] for s in record["stages"]] == ["the plan", "the block of skill `walk_to_wall`"]
    assert record["tokens"]["output"] > 0
    assert "The robot walks up to a wall" in user_messages(provider, server.requests[0])[0]
    assert "Stage 2 of 2" in user_messages(provider, server.requests[1])[0]


@pytest.mark.parametrize("provider", ["openai", "anthropic", "gemini"])
@pytest.mark.parametrize("broken, code_prefix", [("syntax", "GH0"), ("unknown_body", "GH1"), ("unit_mismatch", "GH2")])
def test_an_error_is_fed_back_and_the_fix_accepted(provider, broken, code_prefix, keys, tmp_path):
    output = tmp_path / "walk.genhrl"
    steps = [Answer(fenced(PLAN)), Answer(fenced(BROKEN_OUTPUTS[broken])), Answer(fenced(BLOCK))]
    with ScriptedServer(steps) as server:
        assert run(provider, server, output) == 0
    repair = user_messages(provider, server.requests[2])[-1]
    fed_back = json.loads(repair.split("```json\n", 1)[1].split("\n```", 1)[0])
    assert fed_back["diagnostics"] and all(d["code"].startswith(code_prefix) for d in fed_back["diagnostics"])
    record = json.loads((tmp_path / "walk.generation.json").read_text())
    rounds = record["stages"][1]["rounds"]
    assert len(rounds) == 2 and rounds[0]["diagnostics"] and rounds[1]["diagnostics"] == []


@pytest.mark.parametrize("broken, fixed, code", [(MISSING_SEMICOLON, "timeout 10 s;", "GH001"), (MISSPELT_BODY, "g1.pelvis.pos.z < 0.35 m", "GH102")])
def test_a_safe_fix_is_applied_without_asking_the_model(broken, fixed, code, keys, tmp_path):
    output = tmp_path / "walk.genhrl"
    with ScriptedServer([Answer(fenced(PLAN)), Answer(fenced(broken))]) as server:
        assert run("openai", server, output) == 0
    assert len(server.requests) == 2 and fixed in output.read_text()
    record = json.loads((tmp_path / "walk.generation.json").read_text())
    assert record["stages"][1]["rounds"][0]["auto_fixed"] == [code]


def test_never_fixed_stops_after_the_bounded_rounds_and_saves_the_best_attempt(keys, tmp_path, capsys):
    output = tmp_path / "walk.genhrl"
    steps = [Answer(fenced(PLAN))] + [Answer(fenced(UNKNOWN_BODY))] * 3 + [Answer(fenced(UNKNOWN_BODY))] * 3
    with ScriptedServer(steps) as server:
        assert run("anthropic", server, output) == 1
    assert len(server.requests) == 1 + 3 + 3  # plan, 1 + 2 repairs of the block, 1 + 2 of the whole spec
    assert not output.exists()
    assert "g1.tail_link" in (tmp_path / "walk.best.genhrl").read_text()
    codes = [d["code"] for d in json.loads((tmp_path / "walk.best.diagnostics.json").read_text())["diagnostics"]]
    assert codes and all(c.startswith("GH1") for c in codes)
    assert json.loads((tmp_path / "walk.generation.json").read_text())["outcome"] == "failed"
    assert "best attempt" in capsys.readouterr().err


@pytest.mark.parametrize("provider", ["openai", "anthropic", "gemini"])
def test_429_waits_for_retry_after_then_succeeds(provider, keys, tmp_path):
    output = tmp_path / "walk.genhrl"
    steps = [Failure(429, {"retry-after": "0.02"}), Answer(fenced(PLAN)), Failure(500), Answer(fenced(BLOCK))]
    with ScriptedServer(steps) as server:
        assert run(provider, server, output) == 0
    assert len(server.requests) == 4
    record = json.loads((tmp_path / "walk.generation.json").read_text())
    plan_round, block_round = record["stages"][0]["rounds"][0], record["stages"][1]["rounds"][0]
    assert plan_round["attempts"] == 2 and plan_round["retry_waits_s"] == [0.02]
    assert block_round["attempts"] == 2 and block_round["retry_waits_s"] == [0.05]  # 1 s backoff, capped


@pytest.mark.parametrize("provider", ["openai", "anthropic", "gemini"])
@pytest.mark.parametrize("step, words", [(Failure(500), "server error (HTTP 500)"), (Stall(3), "within 1 s")])
def test_persistent_failure_is_one_line_after_bounded_retries(provider, step, words, keys, tmp_path, capsys):
    with ScriptedServer([step] * 3) as server:
        assert run(provider, server, tmp_path / "walk.genhrl") == 2
    assert len(server.requests) == 3
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and words in error and KEY not in error


@pytest.mark.parametrize("provider", ["openai", "anthropic", "gemini"])
def test_401_is_one_clear_line_without_retries(provider, keys, tmp_path, capsys):
    with ScriptedServer([Failure(401)]) as server:
        assert run(provider, server, tmp_path / "walk.genhrl") == 2
    assert len(server.requests) == 1
    assert capsys.readouterr().err == f"genhrlc: {provider} rejected the API key (HTTP 401)\n"


def test_a_missing_key_stops_before_any_request(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("ANTHROPIC_API_KEY", raising=False)
    assert main(["generate", "walk", "--provider", "anthropic", "-o", str(tmp_path / "w.genhrl")]) == 2
    assert capsys.readouterr().err == "genhrlc: no API key for anthropic: set ANTHROPIC_API_KEY\n"


def test_an_existing_spec_is_not_overwritten_without_force(keys, tmp_path):
    output = tmp_path / "walk.genhrl"
    output.write_text("// mine\n")
    with ScriptedServer([Answer(fenced(PLAN)), Answer(fenced(BLOCK))]) as server:
        assert run("openai", server, output) == 2
        assert server.requests == []
        assert run("openai", server, output, "--force") == 0
    assert "walk_to_wall" in output.read_text()


@pytest.mark.parametrize("answer, written", [("n\n", False), ("y\n", True)])
def test_review_asks_before_writing(answer, written, keys, tmp_path, monkeypatch, capsys):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO(answer))
    output = tmp_path / "walk.genhrl"
    with ScriptedServer([Answer(fenced(PLAN)), Answer(fenced(BLOCK))]) as server:
        assert run("gemini", server, output, "--review") == (0 if written else 1)
    shown = capsys.readouterr().out
    assert "skill walk_to_wall" in shown and "main" in shown and "write " in shown
    assert output.exists() is written


def test_openai_custom_tool_sends_the_grammar_and_reads_the_tool_call(keys, tmp_path):
    output = tmp_path / "walk.genhrl"
    with ScriptedServer([Answer(PLAN), Answer(BLOCK)]) as server:
        assert run("openai", server, output, "--grammar", "openai-tool") == 0
    tool = server.requests[1].body["tools"][0]
    assert tool["type"] == "custom" and tool["custom"]["format"]["grammar"]["syntax"] == "lark"
    definition = tool["custom"]["format"]["grammar"]["definition"]
    assert '"walk_to_wall"' in definition and '"pelvis"' in definition
    assert server.requests[1].body["tool_choice"] == {"type": "custom", "custom": {"name": "write_genhrl"}}
    assert "main approach" in output.read_text()


def test_vllm_structured_outputs_carry_the_grammar(keys, tmp_path):
    with ScriptedServer([Answer(PLAN), Answer(BLOCK)]) as server:
        assert run("openai", server, tmp_path / "walk.genhrl", "--grammar", "vllm") == 0
    assert "skill_decl" in server.requests[1].body["structured_outputs"]["grammar"]


PM_PLAN = """genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

scene yard {
  object goal : sphere { radius 0.05 m; pos [1.0, 0.5, 0.05] m; marker; }
}

skill reach_goal level 0 {
  observe [goal];
}

train { envs 256; budget 1_000_000 steps or 500 successes; seed 0; }
"""
PM_BLOCK = """skill reach_goal level 0 {
  observe [goal];
  reward {
    main approach = -dist_xy(pm, goal) scale 1 m clip [-3, 0];
  }
  success dist_xy(pm, goal) < 0.1 m for 0.5 s;
  timeout 5 s;
}
"""


def test_the_point_mass_gets_its_own_tables_name_and_example(keys, tmp_path):
    output = tmp_path / "reach.genhrl"
    with ScriptedServer([Answer(fenced(PM_PLAN)), Answer(fenced(PM_BLOCK))]) as server:
        assert run("openai", server, output, "--robot", "point_mass") == 0
    system = [m["content"] for m in server.requests[0].body["messages"] if m["role"] in ("system", "developer")][0]
    robot = system.split("# The robot `point_mass`", 1)[1].split("# Diagnostics", 1)[0]
    assert "Root body `mass`" in robot and "pelvis" not in robot
    assert "03_two_level_reach.genhrl" in system
    assert "robot pm : point_mass" in user_messages("openai", server.requests[0])[0]
    assert "main approach" in output.read_text()


def test_an_unknown_robot_is_a_usage_error(keys, tmp_path, capsys):
    assert main(["generate", "reach", "--provider", "openai", "--robot", "spot", "-o", str(tmp_path / "x.genhrl")]) == 2
    assert "invalid choice: 'spot'" in capsys.readouterr().err
    assert not (tmp_path / "x.genhrl").exists()
