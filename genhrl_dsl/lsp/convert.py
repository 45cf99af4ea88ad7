"""Our diagnostics, fixes and symbols in LSP terms.

A diagnostic keeps its code, severity and message; its `help` becomes a second line of the
message (the LSP has no field for it) and its labels become related information. A fix becomes a
quick-fix code action; a safe one is marked preferred, so an editor's "apply preferred fix" (and
`source.fixAll`) takes only the fixes `genhrlc lint --fix` would apply.
"""

from __future__ import annotations

from typing import Iterable

from lsprotocol import types

from genhrl_dsl.diagnostics.fixes import safe_edits
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Fix, Severity, lookup_code
from genhrl_dsl.lsp.documents import LineIndex
from genhrl_dsl.lsp.symbols import SymbolIndex, parents
from genhrl_dsl.syntax import ast

SOURCE = "genhrlc"
FIX_ALL_KIND = "source.fixAll.genhrl"

_SEVERITY = {
    Severity.ERROR: types.DiagnosticSeverity.Error,
    Severity.WARNING: types.DiagnosticSeverity.Warning,
    Severity.NOTE: types.DiagnosticSeverity.Information,
}


def lsp_diagnostic(diagnostic: Diagnostic, lines: LineIndex, uri: str, name: str) -> types.Diagnostic:
    message = diagnostic.message + (f"\nhelp: {diagnostic.help}" if diagnostic.help else "")
    related = [
        types.DiagnosticRelatedInformation(
            location=types.Location(uri=uri, range=lines.span_range(label.span)), message=label.message
        )
        for label in diagnostic.labels
        if label.span.file == name
    ]
    info = lookup_code(diagnostic.code)
    unnecessary = info is not None and info.name.startswith("unused")
    return types.Diagnostic(
        range=lines.span_range(diagnostic.span),
        message=message,
        severity=_SEVERITY[diagnostic.severity],
        code=diagnostic.code,
        source=SOURCE,
        related_information=related or None,
        tags=[types.DiagnosticTag.Unnecessary] if unnecessary else None,
    )


def internal_error_diagnostic(error: BaseException) -> types.Diagnostic:
    """What the user sees when the checker itself fails on their text: a bug to report."""
    return types.Diagnostic(
        range=types.Range(start=types.Position(line=0, character=0), end=types.Position(line=0, character=0)),
        message=f"genhrlc failed while checking this file ({type(error).__name__}: {error}); please report it",
        severity=types.DiagnosticSeverity.Error,
        code="internal-error",
        source=SOURCE,
    )


def text_edits(fix: Fix, lines: LineIndex) -> list[types.TextEdit]:
    return [types.TextEdit(range=lines.span_range(edit.span), new_text=edit.replacement) for edit in fix.edits]


def code_actions(
    diagnostics: Iterable[Diagnostic], wanted: types.Range, lines: LineIndex, uri: str, name: str
) -> list[types.CodeAction]:
    """A quick fix for each fixable diagnostic touching `wanted`, then one action for all safe fixes."""
    start, end = lines.offsets(wanted)
    shown = list(diagnostics)
    actions = []
    for diagnostic in shown:
        fix, span = diagnostic.fix, diagnostic.span
        if fix is None or span is None or fix.applicability is Applicability.DISPLAY_ONLY:
            continue
        if span.file != name or any(edit.span.file != name for edit in fix.edits):
            continue
        if span.end < start or span.start > end:
            continue
        safe = fix.applicability is Applicability.SAFE
        actions.append(
            types.CodeAction(
                title=fix.message if safe else f"{fix.message} (unsafe: review the change)",
                kind=types.CodeActionKind.QuickFix,
                diagnostics=[lsp_diagnostic(diagnostic, lines, uri, name)],
                is_preferred=safe,
                edit=types.WorkspaceEdit(changes={uri: text_edits(fix, lines)}),
            )
        )
    every_safe = safe_edits([d for d in shown if d.span is not None and d.span.file == name]).get(name, [])
    if every_safe:
        actions.append(
            types.CodeAction(
                title="Apply all safe genhrlc fixes",
                kind=FIX_ALL_KIND,
                edit=types.WorkspaceEdit(changes={uri: [
                    types.TextEdit(range=lines.span_range(edit.span), new_text=edit.replacement) for edit in every_safe
                ]}),
            )
        )
    return actions


def document_symbols(module: ast.Module | None, index: SymbolIndex, lines: LineIndex) -> list[types.DocumentSymbol]:
    """The outline: the robot, the scene with its objects, each skill with its parts, `train`.

    Skills stay in file order with their place in the hierarchy as detail: the LSP wants a
    symbol's children inside its range, and a child skill is not inside its parent's text.
    """
    if module is None:
        return []
    parent_of = parents(module)

    def symbol(name: str, kind: types.SymbolKind, node: ast.Node, selection, detail: str | None = None, children=None):
        whole = lines.span_range(node.span)
        chosen = lines.span_range(selection.span) if selection is not None else whole
        return types.DocumentSymbol(name=name, kind=kind, range=whole, selection_range=chosen, detail=detail, children=children)

    found = []
    for item in module.items:
        if isinstance(item, ast.RobotDecl):
            found.append(symbol(item.name.name, types.SymbolKind.Module, item, item.name, f"robot: {item.source.value}"))
        elif isinstance(item, ast.SceneDecl):
            objects = [
                symbol(o.name.name, types.SymbolKind.Object, o, o.name, f"{o.shape}, {_mobility(o)}")
                for o in item.objects
            ]
            found.append(symbol(item.name.name, types.SymbolKind.Namespace, item, item.name, "scene", objects))
        elif isinstance(item, ast.SkillDecl):
            parent = parent_of.get(item.name.name)
            detail = f"level {item.level.text}, " + (f"child of {parent}" if parent else "root")
            found.append(symbol(item.name.name, types.SymbolKind.Class, item, item.name, detail, _skill_parts(item, symbol)))
        elif isinstance(item, ast.TrainDecl):
            found.append(symbol("train", types.SymbolKind.Struct, item, None, "training budget"))
        elif isinstance(item, ast.Import):
            found.append(symbol(item.path, types.SymbolKind.File, item, None, "import"))
    return found


def _skill_parts(decl: ast.SkillDecl, symbol) -> list[types.DocumentSymbol]:
    parts = []
    for statement in decl.body:
        if isinstance(statement, ast.Let):
            parts.append(symbol(statement.name.name, types.SymbolKind.Variable, statement, statement.name, "let"))
        elif isinstance(statement, ast.Reward):
            for item in statement.items:
                if isinstance(item, ast.Term):
                    parts.append(symbol(item.name.name, types.SymbolKind.Field, item, item.name, f"{item.term_kind} term"))
                else:
                    parts.append(symbol("auto_shape", types.SymbolKind.Field, item, None, "shape term from success"))
        elif isinstance(statement, ast.Success):
            parts.append(symbol("success", types.SymbolKind.Event, statement, None, "success predicate"))
        elif isinstance(statement, ast.Failure):
            parts.append(symbol(statement.name.name, types.SymbolKind.Event, statement, statement.name, "failure"))
    return parts


def _mobility(decl: ast.ObjectDecl) -> str:
    """How the checker reads the object: a marker, else free, else static (the default)."""
    flags = {field.key.name for field in decl.fields if field.value is None}
    return next((flag for flag in ("marker", "free") if flag in flags), "static")
