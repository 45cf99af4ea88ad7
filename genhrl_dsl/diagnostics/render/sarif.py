"""SARIF 2.1.0 logs, the format GitHub code scanning and IDE viewers ingest.

Each registered code becomes a rule (so viewers can show its documentation), each diagnostic a
result; labels become related locations and fixes become SARIF fixes a viewer can apply. Columns
are code points, 1-based with an exclusive end, exactly as `Span` counts them, which the run
declares with `columnKind`.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any
from urllib.parse import quote

from genhrl_dsl.diagnostics import CodeInfo, Diagnostic, Edit, Fix, SourceFile, Span

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"
SARIF_VERSION = "2.1.0"
TOOL_NAME = "genhrlc"


def artifact_uri(path: str) -> str:
    """A path as given, with forward slashes, percent-encoded into a valid URI reference."""
    return quote(path.replace("\\", "/"), safe="/")


def _region(span: Span, sources: Mapping[str, SourceFile]) -> dict[str, Any]:
    region: dict[str, Any] = {
        "startLine": span.line,
        "startColumn": span.column,
        "endLine": span.end_line,
        "endColumn": span.end_column,
    }
    source = sources.get(span.file)
    if source is not None:
        region["snippet"] = {"text": source.slice(span)}
    return region


def _physical(span: Span, sources: Mapping[str, SourceFile]) -> dict[str, Any]:
    return {
        "physicalLocation": {
            "artifactLocation": {"uri": artifact_uri(span.file)},
            "region": _region(span, sources),
        }
    }


def _rule(info: CodeInfo) -> dict[str, Any]:
    return {
        "id": info.code,
        "name": info.name,
        "shortDescription": {"text": info.summary},
        "fullDescription": {"text": info.doc},
        "help": {"text": info.doc},
        "defaultConfiguration": {"level": info.severity.value},
        "properties": {"tags": [info.category]},
    }


def _replacement(edit: Edit) -> dict[str, Any]:
    deleted = {
        "startLine": edit.span.line,
        "startColumn": edit.span.column,
        "endLine": edit.span.end_line,
        "endColumn": edit.span.end_column,
    }
    return {"deletedRegion": deleted, "insertedContent": {"text": edit.replacement}}


def _fix(fix: Fix) -> dict[str, Any]:
    """One SARIF fix; edits are grouped per file, since SARIF changes one artifact at a time."""
    by_file: dict[str, list[Edit]] = {}
    for edit in sorted(fix.edits, key=lambda e: (e.span.file, e.span.start, e.span.end)):
        by_file.setdefault(edit.span.file, []).append(edit)
    return {
        "description": {"text": fix.message},
        "artifactChanges": [
            {
                "artifactLocation": {"uri": artifact_uri(file)},
                "replacements": [_replacement(edit) for edit in edits],
            }
            for file, edits in by_file.items()
        ],
        "properties": {"applicability": fix.applicability.value},
    }


def _result(
    diagnostic: Diagnostic, sources: Mapping[str, SourceFile], rule_index: Mapping[str, int]
) -> dict[str, Any]:
    text = diagnostic.message
    if diagnostic.help is not None:
        text = f"{text}\nhelp: {diagnostic.help}"
    result: dict[str, Any] = {"ruleId": diagnostic.code}
    if diagnostic.code in rule_index:
        result["ruleIndex"] = rule_index[diagnostic.code]
    result["level"] = diagnostic.severity.value
    result["message"] = {"text": text}
    if diagnostic.span is not None:
        result["locations"] = [_physical(diagnostic.span, sources)]
    if diagnostic.labels:
        result["relatedLocations"] = [
            {"id": index, **_physical(label.span, sources), "message": {"text": label.message}}
            for index, label in enumerate(diagnostic.labels)
        ]
    if diagnostic.fix is not None and diagnostic.fix.edits:
        result["fixes"] = [_fix(diagnostic.fix)]
    return result


def _unique_rules(rules: Iterable[CodeInfo]) -> list[CodeInfo]:
    """Rules in the order given, first definition of a code winning (SARIF wants them unique)."""
    seen: dict[str, CodeInfo] = {}
    for info in rules:
        seen.setdefault(info.code, info)
    return list(seen.values())


def render_sarif(
    diagnostics: list[Diagnostic],
    sources: Mapping[str, SourceFile],
    *,
    tool_version: str,
    rules: Sequence[CodeInfo],
) -> str:
    """A SARIF log with one run of `genhrlc`; results follow source order."""
    driver_rules = _unique_rules(rules)
    rule_index = {info.code: index for index, info in enumerate(driver_rules)}
    log = {
        "$schema": SARIF_SCHEMA,
        "version": SARIF_VERSION,
        "runs": [
            {
                "tool": {
                    "driver": {
                        "name": TOOL_NAME,
                        "version": tool_version,
                        "rules": [_rule(info) for info in driver_rules],
                    }
                },
                "columnKind": "unicodeCodePoints",
                "results": [
                    _result(d, sources, rule_index)
                    for d in sorted(diagnostics, key=Diagnostic.sort_key)
                ],
            }
        ],
    }
    return json.dumps(log, indent=2, ensure_ascii=False) + "\n"
