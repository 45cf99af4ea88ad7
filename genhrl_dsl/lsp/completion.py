"""Completion from the grammar itself: what the LALR parser accepts at the cursor.

The text before the cursor (less the word being typed) is parsed with lark's error recovery,
followed by a character no token can start with; where the lexer stops on it, the interactive
parser's `accepts()` is the exact set of terminals that may come next. Keywords and units come
straight from that set. Where a name may come, the parser's stack says which kind: a skill in
`children [...]` and `init after`, an object in `observe [...]`, a body after `alias x = body`,
otherwise a value (the skill's `let`s, objects, the robot, `floor`, builtins). After `name.` the
members of what the chain denotes are offered instead (`members.World`).

Only the enclosing top-level item is parsed (from the last line that starts with `skill`,
`scene`, ...), so completion costs the same at the end of a 5,000-line spec as at its start.
"""

from __future__ import annotations

import contextlib
import re

from lark import Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lsprotocol import types

from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.units import UNITS, describe
from genhrl_dsl.lsp.members import Member, World
from genhrl_dsl.robots.binding import BINDINGS
from genhrl_dsl.syntax.grammar import LANGUAGE_VERSION, parser, terminal_literals

END_SENTINEL = "\x00"
"""No terminal matches NUL, so the lexer always stops at the cursor."""
MAX_RECOVERIES = 50
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_CHAIN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*(?:[ \t]*\.[ \t]*[A-Za-z_][A-Za-z0-9_]*)*)[ \t]*\.[ \t]*\Z")
_ITEM_START = re.compile(r"^(?=(?:import|robot|scene|skill|train)\b)", re.M)
_COMMENT_OR_STRING = re.compile(r'"[^"\n]*"?|//[^\n]*')

Kind = types.CompletionItemKind
_MEMBER_KINDS = {"body": Kind.Field, "site": Kind.Field, "joint": Kind.Field, "alias": Kind.Reference, "attribute": Kind.Property, "component": Kind.Property}


def complete(text: str, offset: int, world: World) -> list[types.CompletionItem]:
    """The completions at character `offset` of `text`."""
    head = text[:offset]
    if _inside_comment_or_string(head):
        return []
    word = _WORD.search(head)
    head = head[: len(head) - len(word.group())] if word else head
    chain = _CHAIN.search(head)
    if chain is not None:
        path = tuple(part.strip() for part in chain.group(1).split("."))
        target = world.resolve(path)
        return [_member_item(m) for m in world.members(target)] if target is not None else []
    accepted, stack = expected_terminals(_window(head))
    items = _keyword_and_unit_items(accepted)
    if "NAME" in accepted:
        items += _name_items(name_context(stack), world, offset)
    return items


def expected_terminals(prefix: str) -> tuple[frozenset[str], list]:
    """The terminals the parser accepts after `prefix`, and its value stack there."""
    found: dict[str, object] = {}
    errors = 0

    def on_error(error: UnexpectedInput) -> bool:
        nonlocal errors
        at_end = (isinstance(error, UnexpectedCharacters) and error.pos_in_stream >= len(prefix)) or (
            isinstance(error, UnexpectedToken) and error.token.type == "$END"
        )
        if at_end and error.interactive_parser is not None:
            found["accepts"] = error.interactive_parser.accepts()
            found["stack"] = list(error.interactive_parser.parser_state.value_stack)
            return False
        errors += 1
        return errors < MAX_RECOVERIES

    with contextlib.suppress(UnexpectedInput):
        parser().parse(prefix + END_SENTINEL, on_error=on_error)
    return frozenset(found.get("accepts", ())), found.get("stack", [])


def name_context(stack: list) -> str:
    """Which kind of name the grammar position at the top of the parser's stack takes:
    "expression", "skill", "object", "body"/"site"/"joint", "keyframe", "robot_source" or
    "definition" (a new name: nothing to offer)."""
    bracket = colon = False
    for value in reversed(stack):
        if isinstance(value, Tree):
            if value.data in ("body", "site", "joint"):
                return value.data
            if value.data == "robot_key":
                return "keyframe" if str(value.children[0]) == "keyframe" else "expression"
            if value.data in ("object_key", "term_key"):
                return "expression"
            if value.data == "term_kind":
                return "definition"
            continue
        if not isinstance(value, Token) or value.type in ("NAME", "COMMA"):
            continue
        word = str(value)
        if value.type == "LSQB":
            bracket = True
        elif word in ("children", "after"):
            return "skill"
        elif word == "observe":
            return "object"
        elif bracket:
            return "expression"
        elif value.type == "COLON":
            colon = True
        elif word == "robot":
            return "robot_source" if colon else "definition"
        elif word in ("skill", "object", "scene", "let", "alias") or (word == "failure" and not colon):
            return "definition"
        else:
            return "expression"
    return "expression"


def _window(head: str) -> str:
    """The enclosing top-level item, under a header so the parser starts in the right state."""
    starts = [m.start() for m in _ITEM_START.finditer(head)]
    if not starts or starts[-1] == 0:
        return head
    return f"genhrl {LANGUAGE_VERSION};\n" + head[starts[-1] :]


def _inside_comment_or_string(head: str) -> bool:
    """Whether the cursor at the end of `head` is in a comment or an unterminated string."""
    line = head[head.rfind("\n") + 1 :]
    found = [m.group() for m in _COMMENT_OR_STRING.finditer(line) if m.end() == len(line)]
    return bool(found) and (found[-1].startswith("//") or len(found[-1]) == 1 or not found[-1].endswith('"'))


def _keyword_and_unit_items(accepted: frozenset[str]) -> list[types.CompletionItem]:
    literals = terminal_literals()
    items = []
    for terminal in accepted:
        literal = literals.get(terminal)
        if literal is None:
            continue
        if literal in UNITS:
            dim, factor = UNITS[literal]
            items.append(_item(literal, Kind.Unit, f"{factor:g} {describe(dim)}", group=0))
        elif literal.isidentifier():
            items.append(_item(literal, Kind.Keyword, "keyword", group=3))
    return items


def _name_items(context: str, world: World, offset: int) -> list[types.CompletionItem]:
    index, tables = world.index, world.tables
    if context == "skill":
        return [_item(name, Kind.Class, f"skill, level {decl.level.text}", group=1) for name, decl in index.skills.items()]
    if context == "object":
        return [_item(name, Kind.Struct, f"object: {decl.shape}", group=1) for name, decl in index.objects.items()]
    if context in ("body", "site", "joint"):
        table = {"body": tables.bodies, "site": tables.sites, "joint": tables.joints}[context] if tables else {}
        return [_item(name, Kind.Field, context, group=1) for name in table]
    if context == "keyframe":
        return [_item(name, Kind.Constant, "keyframe", group=1) for name in (tables.keyframes if tables else ())]
    if context == "robot_source":
        return [_item(name, Kind.Module, "robot model", group=1) for name in sorted(BINDINGS)]
    if context != "expression":
        return []
    skill = index.skill_at(offset)
    items = [_item(name, Kind.Variable, f"let in {skill}", group=1) for name in (index.lets(skill) if skill else ())]
    items += [_item(name, Kind.Struct, f"object: {decl.shape}", group=1) for name, decl in index.objects.items()]
    items += [_item(name, Kind.Module, "the robot", group=1) for name in index.robots[:1]]
    items.append(_item("floor", Kind.Constant, "the ground plane", group=2))
    items += [
        _item(name, Kind.Function, builtin.signature, group=2, documentation=builtin.doc)
        for name, builtin in BUILTINS.items()
    ]
    return items


def _member_item(member: Member) -> types.CompletionItem:
    return _item(member.name, _MEMBER_KINDS[member.kind], member.detail, group=0 if member.kind == "alias" else 1)


def _item(label: str, kind: Kind, detail: str, group: int, documentation: str | None = None) -> types.CompletionItem:
    return types.CompletionItem(label=label, kind=kind, detail=detail, documentation=documentation, sort_text=f"{group}{label}")
