"""The language server, driven as a subprocess over stdio by a JSON-RPC client
(`genhrl_dsl.lsp.client`), plus the pure position and edit arithmetic it relies on.

Every wait has a deadline. `$/genhrl/checked` tells when a version's diagnostics are final.
"""

from __future__ import annotations

import json
import os
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest
from lsprotocol import types
from pygls.uris import to_fs_path

from genhrl_dsl.check import check_text
from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.lsp.analysis import visible
from genhrl_dsl.lsp.client import LspClient, LspError
from genhrl_dsl.lsp.documents import UTF8, UTF16, UTF32, LineIndex, apply_changes
from genhrl_dsl.syntax.format import format_source
from tests.conftest import REPO, requires_g1

pytestmark = requires_g1

SPECS = REPO / "specs"
STANDARD = SPECS / "obstacle_course.genhrl"
ALTERNATE = SPECS / "alternate_course.genhrl"
TIMEOUT = 120.0
"""Generous: the first check of a session computes the G1's tables (MuJoCo compiles the MJCF)."""
SERVER = [sys.executable, "-m", "genhrl_dsl", "lsp"]
CLIENT_CAPABILITIES = {"textDocument": {"hover": {"contentFormat": ["markdown"]}}, "window": {}}


def start(command=SERVER) -> LspClient:
    client = LspClient(command, env=dict(os.environ), cwd=str(REPO))
    client.request("initialize", {"processId": os.getpid(), "rootUri": REPO.as_uri(), "capabilities": CLIENT_CAPABILITIES}, TIMEOUT)
    client.notify("initialized", {})
    return client


@pytest.fixture(scope="module")
def server():
    client = start()
    yield client
    client.kill()


def final_diagnostics(client: LspClient, uri: str, version: int, mark: int) -> list[dict]:
    """The diagnostics of `version` once the server says they are final."""
    checked = client.wait_for("$/genhrl/checked", lambda p: p["uri"] == uri and p["version"] == version, after=mark, timeout=TIMEOUT)
    published = []
    for notification in client.notifications[mark:]:
        if notification is checked:
            break
        if notification.method == "textDocument/publishDiagnostics" and notification.params["uri"] == uri:
            published.append(notification.params)
    assert published and published[-1]["version"] == version
    return published[-1]["diagnostics"]


def open_document(client: LspClient, uri: str, text: str) -> list[dict]:
    mark = client.mark()
    client.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "genhrl", "version": 1, "text": text}})
    return final_diagnostics(client, uri, 1, mark)


def change(client: LspClient, uri: str, version: int, changes: list[dict]) -> int:
    mark = client.mark()
    client.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version}, "contentChanges": changes})
    return mark


def position(text: str, needle: str, delta: int = 0, nth: int = 0) -> dict:
    """LSP position of `needle` (ASCII text: code points are UTF-16 units) plus `delta`."""
    offset = [m.start() for m in re.finditer(re.escape(needle), text)][nth] + delta
    line = text.count("\n", 0, offset)
    return {"line": line, "character": offset - (text.rfind("\n", 0, offset) + 1)}


def at(uri: str, pos: dict) -> dict:
    return {"textDocument": {"uri": uri}, "position": pos}


@pytest.fixture(scope="module")
def standard(server):
    """The standard course, open under its own URI, checked."""
    text = STANDARD.read_text(encoding="utf-8")
    assert open_document(server, STANDARD.as_uri(), text) == []
    return STANDARD.as_uri(), text


# ---------------------------------------------------------------- diagnostics


def test_canonical_specs_check_clean(server, standard):
    assert open_document(server, ALTERNATE.as_uri(), ALTERNATE.read_text(encoding="utf-8")) == []


def test_typo_gets_its_code_range_hover_and_a_fix_that_applies(server):
    uri = (SPECS / "lsp_typo_case.genhrl").as_uri()
    text = STANDARD.read_text(encoding="utf-8")
    assert open_document(server, uri, text) == []
    start = position(text, "dist_xy(g1, block)", len("dist_xy(g1, "))
    end = {"line": start["line"], "character": start["character"] + len("block")}
    mark = change(server, uri, 2, [{"range": {"start": start, "end": end}, "text": "blokc"}])
    diagnostics = final_diagnostics(server, uri, 2, mark)
    assert [(d["code"], d["range"]) for d in diagnostics] == [("GH101", {"start": start, "end": end})]
    assert diagnostics[0]["message"].startswith("unknown name `blokc`")
    assert "did you mean `block`?" in diagnostics[0]["message"]

    hover = server.request("textDocument/hover", at(uri, {"line": start["line"], "character": start["character"] + 2}))
    assert "**GH101** `unknown-name`" in hover["contents"]["value"]
    assert "## What it does" in hover["contents"]["value"]

    actions = server.request("textDocument/codeAction", {
        "textDocument": {"uri": uri}, "range": {"start": start, "end": start}, "context": {"diagnostics": diagnostics},
    })
    rename = next(a for a in actions if a["kind"] == "quickfix")
    assert rename["title"] == "rename to `block`" and rename["isPreferred"] is True
    edits = rename["edit"]["changes"][uri]
    assert edits == [{"range": {"start": start, "end": end}, "newText": "block"}]
    mark = change(server, uri, 3, [{"range": edits[0]["range"], "text": edits[0]["newText"]}])
    assert final_diagnostics(server, uri, 3, mark) == []

    mark = change(server, uri, 4, [{"range": {"start": start, "end": end}, "text": "blokc"}])
    assert len(final_diagnostics(server, uri, 4, mark)) == 1
    mark = server.mark()
    server.notify("textDocument/didClose", {"textDocument": {"uri": uri}})
    cleared = server.wait_for("textDocument/publishDiagnostics", lambda p: p["uri"] == uri, after=mark, timeout=TIMEOUT)
    assert cleared.params["diagnostics"] == []


def test_utf16_ranges_after_characters_outside_the_bmp(server):
    uri = (SPECS / "lsp_emoji_case.genhrl").as_uri()
    text = "genhrl 0.1;\nrobot g1 : unitree_g1 { ctrl_dt 0.02 s; } \U0001F916 \U0001F916\n"
    diagnostics = open_document(server, uri, text)
    assert [d["code"] for d in diagnostics] == ["GH002"]
    column = len("robot g1 : unitree_g1 { ctrl_dt 0.02 s; } ")
    assert diagnostics[0]["range"] == {"start": {"line": 1, "character": column}, "end": {"line": 1, "character": column + 2}}


def test_invalid_utf8_and_lone_surrogates_become_diagnostics(server):
    uri = (SPECS / "lsp_bad_bytes.genhrl").as_uri()
    message = {"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {
        "uri": uri, "languageId": "genhrl", "version": 1, "text": "genhrl 0.1;\nPLACEHOLDER robot",
    }}}
    mark = server.mark()
    server.send_raw(json.dumps(message).encode("utf-8").replace(b"PLACEHOLDER", b"\xff"))
    diagnostics = final_diagnostics(server, uri, 1, mark)
    assert [d["code"] for d in diagnostics] == ["GH007"]
    assert "0xff" in diagnostics[0]["message"]
    assert diagnostics[0]["range"]["start"] == {"line": 1, "character": 0}

    mark = change(server, uri, 2, [{"text": "genhrl 0.1;\n\ud800 robot"}])
    diagnostics = final_diagnostics(server, uri, 2, mark)
    assert [d["code"] for d in diagnostics] == ["GH007"]
    assert diagnostics[0]["range"]["start"] == {"line": 1, "character": 0}


def test_enormous_pastes_are_diagnosed_and_the_server_keeps_serving(server, standard):
    uri = (SPECS / "lsp_paste_case.genhrl").as_uri()
    assert open_document(server, uri, "genhrl 0.1;\nrobot g1 : unitree_g1 { ctrl_dt 0.02 s; }\n") == []
    mark = change(server, uri, 2, [{"text": "genhrl 0.1;\n" + "// padding\n" * 500_000}])
    assert [d["code"] for d in final_diagnostics(server, uri, 2, mark)] == ["GH006"]
    mark = change(server, uri, 3, [{"range": {"start": {"line": 1, "character": 0}, "end": {"line": 1, "character": 0}}, "text": "@#$%^&" * 200_000}])
    codes = [d["code"] for d in final_diagnostics(server, uri, 3, mark)]
    assert codes and set(codes) <= {"GH001", "GH002", "GH003", "GH006"}
    hover = server.request("textDocument/hover", at(standard[0], position(standard[1], "low_wall.back", 1)))
    assert "**object** `low_wall`" in hover["contents"]["value"]


def _naive_offset(text: str, pos: dict) -> int:
    """An independent reading of an LSP position (lines at \\r\\n, \\r, \\n; UTF-16 units)."""
    lines = re.split(r"(?<=\r\n)|(?<=\r)(?!\n)|(?<=\n)", text)
    offset = sum(len(line) for line in lines[: pos["line"]])
    line = re.sub(r"(\r\n|\r|\n)$", "", lines[pos["line"]]) if pos["line"] < len(lines) else ""
    units = 0
    for index, char in enumerate(line):
        if units >= pos["character"]:
            return offset + index
        units += 2 if ord(char) > 0xFFFF else 1
    return offset + len(line)


def _position_in_units(text: str, offset: int) -> dict:
    before = text[:offset]
    breaks = list(re.finditer(r"\r\n|\r|\n", before))
    line_start = breaks[-1].end() if breaks else 0
    return {"line": len(breaks), "character": sum(2 if ord(c) > 0xFFFF else 1 for c in before[line_start:])}


def _outside_crlf(text: str, offset: int) -> int:
    """`offset`, moved off the middle of a `\\r\\n` (no LSP position is there)."""
    return offset + 1 if text[offset - 1 : offset + 1] == "\r\n" and offset > 0 else offset


def test_any_edit_sequence_keeps_the_servers_text_in_step(server):
    """Random incremental edits, with \\r, \\r\\n, U+2028, form feeds and emoji; the server must end
    with exactly the text the client has, as its diagnostics for that text show."""
    uri = (SPECS / "lsp_random_edits.genhrl").as_uri()
    text = STANDARD.read_text(encoding="utf-8")[:3000]
    open_document(server, uri, text)
    pieces = ["a", " ", "\n", "\r\n", "\r", "\u2028", "\x0c", "\U0001F916", "é", "{", "}", ";", "low_wall", ""]
    rng = random.Random(20240607)
    version = 1
    for _ in range(300):
        start = _outside_crlf(text, rng.randrange(len(text) + 1))
        end = _outside_crlf(text, min(len(text), start + rng.choice([0, 0, 1, 2, 5, 40])))
        replacement = "".join(rng.choice(pieces) for _ in range(rng.randrange(4)))
        version += 1
        lsp_range = {"start": _position_in_units(text, start), "end": _position_in_units(text, end)}
        assert _naive_offset(text, lsp_range["start"]) == start and _naive_offset(text, lsp_range["end"]) == end
        server.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"range": lsp_range, "text": replacement}]})
        text = text[:start] + replacement + text[end:]
    mark = change(server, uri, version + 1, [])
    diagnostics = final_diagnostics(server, uri, version + 1, mark)
    expected = visible(check_text(text, str(SPECS / "lsp_random_edits.genhrl"), spec_dir=SPECS, passes=False).diagnostics)
    assert [(d["code"], d["range"]["start"]) for d in diagnostics][:5] == [
        (d.code, _position_in_units(text, d.span.start)) for d in expected if d.span is not None
    ][:5]


# ---------------------------------------------------------------- hover, completion, navigation


def hover_text(server, uri: str, pos: dict) -> str:
    return server.request("textDocument/hover", at(uri, pos))["contents"]["value"]


def test_hover_over_object_body_builtin_and_quantity(server, standard):
    uri, text = standard
    obj = hover_text(server, uri, position(text, "low_wall.back.x", 2))
    assert "**object** `low_wall`: box, static" in obj and "- size `[0.3, 5.0, 0.5] m`" in obj
    body = hover_text(server, uri, position(text, "g1.left_ankle_roll_link", 5))
    assert "**body** `left_ankle_roll_link` of robot `g1`" in body
    assert "- parent: `left_ankle_pitch_link`" in body and "collision geoms:" in body
    builtin = hover_text(server, uri, position(text, "dist_xy(", 2))
    assert BUILTINS["dist_xy"].signature in builtin and BUILTINS["dist_xy"].doc in builtin
    quantity = hover_text(server, uri, position(text, "20 deg", 1))
    assert "= 0.349066 rad" in quantity


def completion_labels(server, uri: str, version: int, text: str, insert_after: str, typed: str) -> set[str]:
    edited = text.replace(insert_after, insert_after + typed, 1)
    change(server, uri, version, [{"text": edited}])
    result = server.request("textDocument/completion", at(uri, position(edited, insert_after + typed, len(insert_after + typed))))
    return {item["label"] for item in result["items"]}


def test_completion_offers_what_the_grammar_and_the_names_allow(server):
    uri = (SPECS / "lsp_completion_case.genhrl").as_uri()
    text = STANDARD.read_text(encoding="utf-8")
    assert open_document(server, uri, text) == []
    reward = "skill jump_onto_block level 1 {\n  children [walk_to_block, prepare_for_jump_onto_block, execute_jump_onto_block];\n  init after kick_small_sphere_past_block;\n  observe [block];\n  reward {\n"
    assert reward in text
    value = completion_labels(server, uri, 2, text, reward, "    shape probe = ")
    assert {"low_wall", "block", "g1", "floor", "dist_xy", "abs", "not", "true"} <= value
    assert "walk_to_block" not in value and "success" not in value
    assert completion_labels(server, uri, 3, text, reward, "    shape probe = g1.pelvis.pos.") == {"x", "y", "z"}
    wall = completion_labels(server, uri, 4, text, reward, "    shape probe = low_wall.t")
    assert {"top", "front", "back", "pos", "size"} <= wall and not {"radius", "mass"} & wall
    robot = completion_labels(server, uri, 5, text, reward, "    shape probe = g1.")
    assert {"pelvis", "left_ankle_roll_link", "left_foot", "torso", "pos", "com"} <= robot
    units = completion_labels(server, uri, 6, text, reward, "    shape probe = 0.5 ")
    assert {"m", "s", "deg", "m/s", "kg", "scale", "weight", "clip", "when", "and"} <= units
    header = "skill jump_onto_block level 1 {\n"
    statements = completion_labels(server, uri, 7, text, header, "  ")
    assert {"children", "init", "observe", "let", "reward", "success", "failure", "timeout", "train"} <= statements
    assert not {"scene", "object", "low_wall"} & statements
    children = completion_labels(server, uri, 8, text, header, "  children [walk_to_block, ")
    assert {"prepare_for_jump_onto_block", "jump_over_low_wall"} <= children and "low_wall" not in children


def _code_occurrences(text: str, name: str) -> list[dict]:
    """Where `name` is written outside comments, as LSP positions."""
    found = []
    for number, line in enumerate(text.split("\n")):
        code = line.split("//")[0]
        found += [{"line": number, "character": m.start()} for m in re.finditer(rf"\b{name}\b", code)]
    return found


def test_definition_and_references_of_an_object_and_a_skill(server, standard):
    uri, text = standard
    where = position(text, "object low_wall", len("object "))
    found = server.request("textDocument/definition", at(uri, position(text, "low_wall.back.x", 3)))
    assert [(d["uri"], d["range"]["start"]) for d in found] == [(uri, where)]
    refs = server.request("textDocument/references", {**at(uri, where), "context": {"includeDeclaration": True}})
    assert sorted((r["range"]["start"]["line"], r["range"]["start"]["character"]) for r in refs) == sorted(
        (p["line"], p["character"]) for p in _code_occurrences(text, "low_wall")
    )

    skill = position(text, "skill jump_over_low_wall", len("skill "))
    found = server.request("textDocument/definition", at(uri, position(text, "init after jump_over_low_wall", len("init after ") + 1)))
    assert [d["range"]["start"] for d in found] == [skill]
    refs = server.request("textDocument/references", {**at(uri, skill), "context": {"includeDeclaration": False}})
    assert len(refs) == len(_code_occurrences(text, "jump_over_low_wall")) - 1 >= 2

    body = server.request("textDocument/definition", at(uri, position(text, "g1.pelvis", 4)))
    assert len(body) == 1 and body[0]["uri"].endswith("g1_mjx.xml")
    xml = Path(to_fs_path(body[0]["uri"])).read_text(encoding="utf-8").split("\n")
    assert 'name="pelvis"' in xml[body[0]["range"]["start"]["line"]]


def test_document_symbols_show_the_scene_and_the_skills(server, standard):
    uri, text = standard
    symbols = server.request("textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    names = [s["name"] for s in symbols]
    assert names[:3] == ["g1", "obstacle_course", "train"] and names.count("obstacle_course") == 2
    scene = symbols[1]
    assert [c["name"] for c in scene["children"]] == ["low_wall", "large_sphere", "high_wall", "small_sphere", "block"]
    assert scene["children"][1]["detail"] == "sphere, free"
    jump = next(s for s in symbols if s["name"] == "jump_over_low_wall")
    assert jump["detail"] == "level 1, child of obstacle_course"
    assert [c["name"] for c in jump["children"]] == ["landing_x", "cross", "tilt", "success", "fell"]
    assert jump["selectionRange"]["start"] == position(text, "skill jump_over_low_wall", len("skill "))


def test_formatting_rewrites_to_the_canonical_text(server):
    canonical = STANDARD.read_text(encoding="utf-8")
    assert format_source(canonical).text == canonical
    messy = canonical.replace("robot g1 : unitree_g1 { ctrl_dt 0.02 s; }", "robot g1:unitree_g1{ctrl_dt 0.02 s;}\n\n\n")
    uri = (SPECS / "lsp_format_case.genhrl").as_uri()
    open_document(server, uri, messy)
    edits = server.request("textDocument/formatting", {"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": True}})
    assert len(edits) == 1
    start, end = _naive_offset(messy, edits[0]["range"]["start"]), _naive_offset(messy, edits[0]["range"]["end"])
    assert messy[:start] + edits[0]["newText"] + messy[end:] == canonical
    change(server, uri, 2, [{"text": "genhrl 0.1;\nskill {"}])
    assert server.request("textDocument/formatting", {"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": True}}) == []


# ---------------------------------------------------------------- failures and the end of a session

RAISING_SERVER = """
import sys
from genhrl_dsl.lsp.server import build_server, guarded

server = build_server()


@server.feature("genhrl/test/raise")
@guarded
def explode(ls, params):
    return 1 / 0


server.start_io(sys.stdin.buffer, sys.stdout.buffer)
"""


def test_a_request_that_raises_is_reported_and_the_server_keeps_serving():
    client = start([sys.executable, "-c", RAISING_SERVER])
    try:
        mark = client.mark()
        with pytest.raises(LspError) as failure:
            client.request("genhrl/test/raise", {}, TIMEOUT)
        assert failure.value.code == -32603
        logged = client.wait_for("window/logMessage", lambda p: "ZeroDivisionError" in p["message"], after=mark, timeout=TIMEOUT)
        assert "Traceback" in logged.params["message"] and logged.params["type"] == 1
        client.send_raw(b'{"jsonrpc": "2.0", "id": 999, "method": "textDocument/hover", "params": {"textDocument": {}}}')
        client.send_raw(b"{ this is not json")
        uri = (SPECS / "lsp_after_crash.genhrl").as_uri()
        text = STANDARD.read_text(encoding="utf-8")
        assert open_document(client, uri, text) == []
        assert "**object** `block`" in hover_text(client, uri, position(text, "block.top.z", 1))
        assert client.shutdown(TIMEOUT) == 0
    finally:
        client.kill()


def test_the_server_imports_neither_jax_nor_mujoco_on_a_warm_cache():
    text = STANDARD.read_text(encoding="utf-8")
    check_text(text, str(STANDARD), spec_dir=SPECS, passes=False)
    probe = f"""
import json, sys
from pathlib import Path
from genhrl_dsl.lsp import server
from genhrl_dsl.lsp.analysis import resolve, run_passes
text = Path({str(STANDARD)!r}).read_text()
analysis = run_passes(resolve("u", 1, text, {str(STANDARD)!r}, Path({str(SPECS)!r})), lambda: True)
assert analysis.complete and analysis.diagnostics == (), analysis.diagnostics
print(json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in ("jax", "jaxlib", "mujoco", "mujoco_mjx", "brax"))))
"""
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=TIMEOUT, env=dict(os.environ), cwd=str(REPO))
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout) == []


# ---------------------------------------------------------------- positions and edits


def test_line_index_counts_lines_and_code_units_as_the_lsp_does():
    text = "a\U0001F916b\r\nc\rd\u2028e\x0cf\n"
    for encoding, column in ((UTF16, 4), (UTF8, 6), (UTF32, 3)):
        lines = LineIndex(text, encoding)
        assert lines.position(3) == types.Position(line=0, character=column)
        assert lines.offset(types.Position(line=0, character=column)) == 3
    lines = LineIndex(text)
    assert lines.position(text.index("c")) == types.Position(line=1, character=0)
    assert lines.position(text.index("d")) == types.Position(line=2, character=0)
    assert lines.position(text.index("f")) == types.Position(line=2, character=4)
    assert lines.offset(types.Position(line=0, character=2)) == 1
    assert lines.offset(types.Position(line=0, character=99)) == text.index("\r")
    assert lines.offset(types.Position(line=40, character=0)) == len(text)


def test_incremental_changes_apply_in_order():
    changes = [
        types.TextDocumentContentChangePartial(range=types.Range(start=types.Position(line=1, character=0), end=types.Position(line=1, character=3)), text="x"),
        types.TextDocumentContentChangePartial(range=types.Range(start=types.Position(line=0, character=2), end=types.Position(line=0, character=2)), text="\U0001F916"),
        types.TextDocumentContentChangeWholeDocument(text="whole"),
        types.TextDocumentContentChangePartial(range=types.Range(start=types.Position(line=0, character=5), end=types.Position(line=0, character=5)), text="!"),
    ]
    assert apply_changes("ab\r\ncdef", changes[:2]) == "ab\U0001F916\r\nxf"
    assert apply_changes("ab\r\ncdef", changes) == "whole!"
