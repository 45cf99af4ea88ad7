"""The renderers: exact text layout, JSON round trip, schema-valid SARIF, exact GitHub lines."""

from __future__ import annotations

import copy
import hashlib
import json
import re
from pathlib import Path

import jsonschema
import pytest

from genhrl_dsl.diagnostics import (
    Applicability,
    CodeInfo,
    Diagnostic,
    Edit,
    Fix,
    Label,
    Severity,
    SourceFile,
    Span,
    define_code,
)
from genhrl_dsl.diagnostics.render import (
    FORMATS,
    render,
    render_github,
    render_json,
    render_sarif,
    render_text,
    summary_counts,
)

SCHEMA_PATH = Path(__file__).parent / "data" / "sarif" / "sarif-schema-2.1.0.json"
# The OASIS SARIF 2.1.0 errata01 schema, byte for byte.
SCHEMA_SHA256 = "c3b4bb2d6093897483348925aaa73af03b3e3f4bd4ca38cef26dcb4212a2682e"
ANSI = re.compile(r"\x1b\[[0-9;]*m")

TEXT = "genhrl 0.1;\nskill a level 0 {\n  timeout 5 m;\n}\n"
SOURCE = SourceFile("skills/a.genhrl", TEXT)
SOURCES = {SOURCE.name: SOURCE}

MINUTES = define_code(
    "GH901",
    "timeout-in-minutes",
    Severity.ERROR,
    "A timeout is written in minutes.",
    "Timeouts are compared with episode lengths in seconds.",
    category="test",
)
NO_ROOT = define_code(
    "GH902",
    "no-root-skill",
    Severity.WARNING,
    "No skill is marked as the root.",
    "Training starts from the root skill.",
    category="test",
)


def span_of(needle: str, source: SourceFile = SOURCE, length: int | None = None) -> Span:
    start = source.text.index(needle)
    return source.span(start, start + (len(needle) if length is None else length))


def timeout_error() -> Diagnostic:
    return MINUTES.at(
        span_of("5 m"),
        "timeout is in minutes",
        labels=(Label(span=span_of("a level", length=1), message="skill `a` declared here"),),
        help="timeouts are written in seconds",
        fix=Fix(
            message="write the timeout in seconds",
            edits=(Edit(span=span_of("5 m"), replacement="300 s"),),
        ),
    )


def no_root_warning() -> Diagnostic:
    return NO_ROOT.at(None, "no skill is marked as the root", help="add `root` to one skill")


# ---------------------------------------------------------------- text


def test_text_layout_is_exact() -> None:
    out = render_text([timeout_error(), no_root_warning()], SOURCES)
    assert out == (
        "warning[GH902]: no skill is marked as the root\n"
        "  = help: add `root` to one skill\n"
        "\n"
        "error[GH901]: timeout is in minutes\n"
        " --> skills/a.genhrl:3:11\n"
        "  |\n"
        "2 | skill a level 0 {\n"
        "  |       - skill `a` declared here\n"
        "3 |   timeout 5 m;\n"
        "  |           ^^^\n"
        "  |\n"
        "  = help: timeouts are written in seconds\n"
        "  = fix (safe): write the timeout in seconds\n"
        "  |\n"
        "3 -   timeout 5 m;\n"
        "3 +   timeout 300 s;\n"
        "\n"
        "1 error, 1 warning\n"
    )


def test_text_carets_sit_under_the_span() -> None:
    lines = render_text([MINUTES.at(span_of("timeout"), "here")], SOURCES).splitlines()
    row = next(line for line in lines if line.startswith("3 |"))
    carets = lines[lines.index(row) + 1]
    assert carets.index("^") == row.index("timeout")
    assert carets.count("^") == len("timeout")


def test_text_multi_line_span_marks_first_line_and_says_it_continues() -> None:
    start = TEXT.index("skill")
    span = SOURCE.span(start, TEXT.index("}") + 1)
    lines = render_text([MINUTES.at(span, "whole skill")], SOURCES).splitlines()
    assert lines[1:5] == [
        " --> skills/a.genhrl:2:1",
        "  |",
        "2 | skill a level 0 {",
        "  | " + "^" * len("skill a level 0 {") + " (continues to line 4)",
    ]


def test_text_span_ending_at_a_line_break_stays_on_its_line() -> None:
    start = TEXT.index("  timeout")
    span = SOURCE.span(start, TEXT.index("}"))
    assert (span.end_line, span.end_column) == (4, 1)
    lines = render_text([MINUTES.at(span, "line")], SOURCES).splitlines()
    assert lines[4] == "  | " + "^" * len("  timeout 5 m;")


def test_text_expands_tabs_and_wide_characters_consistently() -> None:
    source = SourceFile("t.genhrl", 'genhrl 0.1;\n\t"日本e\u0301"\tx;\n')
    lines = render_text([MINUTES.at(span_of("x;", source), "x")], {source.name: source})
    rows = lines.splitlines()
    # tab -> 4 columns, CJK characters 2 each, a combining accent 0, the second tab stops at 12.
    assert rows[3] == '2 |     "日本e\u0301" x;'
    assert rows[4] == "  | " + " " * 12 + "^^"


def test_text_empty_span_gets_one_caret_and_crlf_is_not_shown() -> None:
    source = SourceFile("w.genhrl", "genhrl 0.1;\r\nskill a level 0 {}\r\n")
    at = source.text.index("{")
    rows = render_text([MINUTES.at(source.span(at, at), "x")], {source.name: source})
    assert rows.splitlines()[3:5] == ["2 | skill a level 0 {}", "  |                 ^"]
    (entry,) = json.loads(
        render_json([MINUTES.at(source.span(at, at), "x")], {source.name: source})
    )["diagnostics"]
    assert entry["source_line"] == "skill a level 0 {}"
    whole = render_text([MINUTES.at(source.span(0, 13), "line 1")], {source.name: source})
    assert whole.splitlines()[4] == "  | " + "^" * len("genhrl 0.1;")


def test_text_primary_underline_comes_before_labels_on_its_line() -> None:
    label = Label(span=span_of("timeout"), message="this field")
    rows = render_text([MINUTES.at(span_of("5 m"), "x", labels=(label,))], SOURCES).splitlines()
    assert rows[3:6] == [
        "3 |   timeout 5 m;",
        "  |           ^^^",
        "  |   ------- this field",
    ]


def test_text_gaps_between_rows() -> None:
    source = SourceFile("g.genhrl", "one\ntwo\nthree\nfour\nfive\nsix\n")
    near = MINUTES.at(
        span_of("three", source),
        "near",
        labels=(Label(span=span_of("one", source), message="first"),),
    )
    far = MINUTES.at(
        span_of("six", source), "far", labels=(Label(span=span_of("one", source), message="first"),)
    )
    near_rows = render_text([near], {source.name: source}).splitlines()
    far_rows = render_text([far], {source.name: source}).splitlines()
    assert near_rows[3:7] == ["1 | one", "  | --- first", "2 | two", "3 | three"]
    assert far_rows[3:7] == ["1 | one", "  | --- first", "...", "6 | six"]


def test_text_label_in_another_file_gets_its_own_block() -> None:
    other = SourceFile("robots/go2.genhrl", "robot go2: unitree_go2 {}\n")
    label = Label(span=span_of("go2", other), message="robot defined here")
    diagnostic = MINUTES.at(span_of("5 m"), "mismatch", labels=(label,))
    rows = render_text([diagnostic], {**SOURCES, other.name: other}).splitlines()
    assert rows[1:9] == [
        " --> skills/a.genhrl:3:11",
        "  |",
        "3 |   timeout 5 m;",
        "  |           ^^^",
        " ::: robots/go2.genhrl:1:7",
        "  |",
        "1 | robot go2: unitree_go2 {}",
        "  |       --- robot defined here",
    ]


def test_text_fix_inserting_a_line_shows_the_new_lines() -> None:
    at_brace = TEXT.index("}")
    fix = Fix(
        message="mark the skill as root",
        edits=(Edit(span=SOURCE.span(at_brace, at_brace), replacement="  root;\n"),),
        applicability=Applicability.UNSAFE,
    )
    diagnostic = NO_ROOT.at(
        SOURCE.span(TEXT.index("skill"), TEXT.index("skill") + 5), "no root", fix=fix
    )
    rows = render_text([diagnostic], SOURCES).splitlines()
    assert rows[6:11] == [
        "  = fix (unsafe): mark the skill as root",
        "  |",
        "4 - }",
        "4 +   root;",
        "5 + }",
    ]


def test_text_without_the_source_prints_locations_only() -> None:
    out = render_text([timeout_error()], {})
    assert out == (
        "error[GH901]: timeout is in minutes\n"
        " --> skills/a.genhrl:3:11\n"
        "  = note: skill `a` declared here (skills/a.genhrl:2:7)\n"
        "  = help: timeouts are written in seconds\n"
        "  = fix (safe): write the timeout in seconds\n"
        '    replace skills/a.genhrl:3:11-3:14 with "300 s"\n'
        "\n"
        "1 error\n"
    )


def test_text_color_only_when_asked() -> None:
    diagnostics = [
        timeout_error(),
        no_root_warning(),
        MINUTES.at(None, "fyi", severity=Severity.NOTE),
    ]
    plain = render_text(diagnostics, SOURCES)
    colored = render_text(diagnostics, SOURCES, color=True)
    assert "\x1b" not in plain
    assert "\x1b[1;31merror[GH901]\x1b[0m" in colored
    assert "\x1b[1;33mwarning[GH902]\x1b[0m" in colored
    assert "\x1b[1;36mnote[GH901]\x1b[0m" in colored
    assert "\x1b[1m: timeout is in minutes\x1b[0m" in colored
    assert "\x1b[1;34m3 |\x1b[0m   timeout 5 m;\n" in colored
    assert ANSI.sub("", colored) == plain


def test_text_orders_diagnostics_by_position() -> None:
    early = MINUTES.at(span_of("skill"), "zz first by position")
    out = render_text([timeout_error(), early, no_root_warning()], SOURCES)
    headers = [line for line in out.splitlines() if line.startswith(("error[", "warning["))]
    assert headers == [
        "warning[GH902]: no skill is marked as the root",
        "error[GH901]: zz first by position",
        "error[GH901]: timeout is in minutes",
    ]


def test_text_summary_line() -> None:
    assert render_text([], {}) == "no problems found\n"
    diagnostics = [timeout_error(), timeout_error(), no_root_warning()]
    assert render_text(diagnostics, SOURCES).splitlines()[-1] == "2 errors, 1 warning"
    assert summary_counts(diagnostics) == {"errors": 2, "warnings": 1, "notes": 0}


# ---------------------------------------------------------------- json


def test_json_round_trips_every_value() -> None:
    original = timeout_error()
    document = json.loads(render_json([original, no_root_warning()], SOURCES))
    assert document["version"] == 1
    assert document["summary"] == {"errors": 1, "warnings": 1, "notes": 0}
    spanless, entry = document["diagnostics"]
    assert spanless["span"] is None and spanless["file"] is None and spanless["source_line"] is None
    assert spanless["name"] == "no-root-skill"
    assert (entry["code"], entry["name"], entry["severity"]) == (
        "GH901",
        "timeout-in-minutes",
        "error",
    )
    assert entry["message"] == original.message and entry["help"] == original.help
    assert entry["source_line"] == "  timeout 5 m;"
    assert Span(file=entry["file"], **entry["span"]) == original.span
    assert entry["span"] == {
        "start": 40,
        "end": 43,
        "line": 3,
        "column": 11,
        "end_line": 3,
        "end_column": 14,
    }
    labels = tuple(
        Label(span=Span(file=lb["file"], **lb["span"]), message=lb["message"])
        for lb in entry["labels"]
    )
    assert labels == original.labels
    fix = entry["fix"]
    edits = tuple(
        Edit(span=Span(file=e["file"], **e["span"]), replacement=e["replacement"])
        for e in fix["edits"]
    )
    rebuilt = Fix(
        message=fix["message"], edits=edits, applicability=Applicability(fix["applicability"])
    )
    assert rebuilt == original.fix


def test_json_is_deterministic_and_sorted() -> None:
    late = MINUTES.at(span_of("skill"), "zzz comes last by message, first by position")
    diagnostics = [timeout_error(), late, no_root_warning()]
    out = render_json(diagnostics, SOURCES)
    lines = [d["span"] and d["span"]["line"] for d in json.loads(out)["diagnostics"]]
    assert lines == [None, 2, 3]
    assert render_json(list(reversed(diagnostics)), SOURCES) == out
    assert out == json.dumps(json.loads(out), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def test_json_unregistered_code_and_missing_source() -> None:
    diagnostic = Diagnostic(code="ZZ999", severity=Severity.NOTE, message="m", span=span_of("5 m"))
    (entry,) = json.loads(render_json([diagnostic], {}))["diagnostics"]
    assert entry["name"] is None and entry["source_line"] is None and entry["fix"] is None
    # a code spelled like another code's name is not that code
    named = diagnostic.model_copy(update={"code": "no-root-skill"})
    assert json.loads(render_json([named], {}))["diagnostics"][0]["name"] is None


# ---------------------------------------------------------------- sarif


@pytest.fixture(scope="module")
def sarif_validator() -> jsonschema.protocols.Validator:
    raw = SCHEMA_PATH.read_bytes()
    assert hashlib.sha256(raw).hexdigest() == SCHEMA_SHA256
    schema = json.loads(raw)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema, format_checker=cls.FORMAT_CHECKER)


def sarif_of(diagnostics: list[Diagnostic], sources=SOURCES) -> dict:
    return json.loads(
        render_sarif(diagnostics, sources, tool_version="1.2.3", rules=[MINUTES, NO_ROOT])
    )


def test_sarif_is_valid_against_the_official_schema(sarif_validator) -> None:
    multi = MINUTES.at(SOURCE.span(TEXT.index("skill"), len(TEXT)), "m", severity=Severity.NOTE)
    log = sarif_of([timeout_error(), no_root_warning(), multi])
    sarif_validator.validate(log)
    regions = [
        r.get("locations", [{}])[0].get("physicalLocation") for r in log["runs"][0]["results"]
    ]
    assert [r and r["region"]["startLine"] for r in regions] == [None, 2, 3]
    assert sarif_validator.is_valid(sarif_of([]))
    broken = copy.deepcopy(log)
    broken["runs"][0]["results"][0]["level"] = "fatal"
    assert not sarif_validator.is_valid(broken)


def test_sarif_values() -> None:
    log = sarif_of([timeout_error(), no_root_warning()])
    assert log["$schema"] == "https://json.schemastore.org/sarif-2.1.0.json"
    assert log["version"] == "2.1.0"
    (run,) = log["runs"]
    driver = run["tool"]["driver"]
    assert (driver["name"], driver["version"]) == ("genhrlc", "1.2.3")
    assert [r["id"] for r in driver["rules"]] == ["GH901", "GH902"]
    rule = driver["rules"][1]
    assert rule["name"] == "no-root-skill"
    assert rule["shortDescription"] == {"text": "No skill is marked as the root."}
    assert rule["fullDescription"] == {"text": "Training starts from the root skill."}
    assert rule["defaultConfiguration"] == {"level": "warning"}
    spanless, located = run["results"]
    assert (spanless["ruleId"], spanless["ruleIndex"], spanless["level"]) == ("GH902", 1, "warning")
    assert "locations" not in spanless
    assert (
        spanless["message"]["text"]
        == "no skill is marked as the root\nhelp: add `root` to one skill"
    )
    assert (located["ruleId"], located["ruleIndex"], located["level"]) == ("GH901", 0, "error")
    (location,) = located["locations"]
    physical = location["physicalLocation"]
    assert physical["artifactLocation"] == {"uri": "skills/a.genhrl"}
    region = physical["region"]
    assert (region["startLine"], region["startColumn"], region["endLine"], region["endColumn"]) == (
        3,
        11,
        3,
        14,
    )
    assert region["snippet"] == {"text": "5 m"}
    (related,) = located["relatedLocations"]
    assert related["message"] == {"text": "skill `a` declared here"}
    assert related["physicalLocation"]["region"]["startColumn"] == 7
    (fix,) = located["fixes"]
    assert fix["description"] == {"text": "write the timeout in seconds"}
    (change,) = fix["artifactChanges"]
    assert change["artifactLocation"] == {"uri": "skills/a.genhrl"}
    (replacement,) = change["replacements"]
    assert replacement["insertedContent"] == {"text": "300 s"}
    assert replacement["deletedRegion"] == {
        "startLine": 3,
        "startColumn": 11,
        "endLine": 3,
        "endColumn": 14,
    }


def test_sarif_uri_uses_forward_slashes_and_unknown_rules_have_no_index(sarif_validator) -> None:
    diagnostic = Diagnostic(
        code="ZZ999",
        severity=Severity.ERROR,
        message="m",
        span=SOURCE.span(0, 6).model_copy(update={"file": "skills\\my a.genhrl"}),
    )
    log = sarif_of([diagnostic], {})
    sarif_validator.validate(log)
    (result,) = log["runs"][0]["results"]
    assert "ruleIndex" not in result
    uri = result["locations"][0]["physicalLocation"]["artifactLocation"]["uri"]
    assert uri == "skills/my%20a.genhrl"


def test_sarif_rules_keep_the_first_definition_of_a_code() -> None:
    clash = CodeInfo("GH901", "other-name", Severity.NOTE, "s", "d", "test")
    log = json.loads(render_sarif([], SOURCES, tool_version="1", rules=[MINUTES, NO_ROOT, clash]))
    rules = log["runs"][0]["tool"]["driver"]["rules"]
    assert [(r["id"], r["name"]) for r in rules] == [
        ("GH901", "timeout-in-minutes"),
        ("GH902", "no-root-skill"),
    ]


# ---------------------------------------------------------------- github


def test_github_lines_are_exact() -> None:
    multi = MINUTES.at(
        SOURCE.span(TEXT.index("skill"), len(TEXT) - 1), "zz spans lines", severity=Severity.NOTE
    )
    out = render_github([timeout_error(), no_root_warning(), multi], SOURCES)
    assert out.splitlines() == [
        "::warning title=GH902 no-root-skill"
        "::no skill is marked as the root%0Ahelp: add `root` to one skill",
        "::notice file=skills/a.genhrl,line=2,endLine=4,title=GH901 timeout-in-minutes"
        "::zz spans lines",
        "::error file=skills/a.genhrl,line=3,col=11,endLine=3,endColumn=14,"
        "title=GH901 timeout-in-minutes"
        "::timeout is in minutes%0Ahelp: timeouts are written in seconds",
    ]
    assert render_github([], SOURCES) == ""


def test_github_escapes_messages_and_properties() -> None:
    span = SOURCE.span(40, 43).model_copy(update={"file": "dir,x/a:b.genhrl"})
    diagnostic = Diagnostic(
        code="ZZ999", severity=Severity.ERROR, message="50% done,\r\nnext: stop", span=span
    )
    assert render_github([diagnostic], {}) == (
        "::error file=dir%2Cx/a%3Ab.genhrl,line=3,col=11,endLine=3,endColumn=14,title=ZZ999"
        "::50%25 done,%0D%0Anext: stop\n"
    )


# ---------------------------------------------------------------- dispatch


def test_render_dispatches_by_name() -> None:
    diagnostics = [timeout_error(), no_root_warning()]
    assert FORMATS == ("text", "json", "sarif", "github")
    assert render("text", diagnostics, SOURCES, color=True) == render_text(
        diagnostics, SOURCES, color=True
    )
    assert render("json", diagnostics, SOURCES) == render_json(diagnostics, SOURCES)
    assert render("sarif", diagnostics, SOURCES, tool_version="9", rules=[MINUTES]) == render_sarif(
        diagnostics, SOURCES, tool_version="9", rules=[MINUTES]
    )
    assert render("github", diagnostics, SOURCES) == render_github(diagnostics, SOURCES)
    with pytest.raises(ValueError, match="unknown diagnostic format 'xml'"):
        render("xml", diagnostics, SOURCES)
