"""lark's reductions -> `ast` nodes: the parser builds the syntax tree as it reduces.

lark calls `SyntaxTreeBuilder`'s method named after a rule (or its alias) with the rule's
children: every token, punctuation included (the parser keeps them so a span can cover them),
and what the methods returned for sub-rules. Building here spares the intermediate parse tree,
its position bookkeeping and a second walk over it; positions come straight from the tokens.

lark binds these methods once, when the cached parser is loaded, so what one parse needs (the
file name for spans, its number problems, its depth records) lives in a `BuildContext` that
`building()` makes current for the duration of that parse.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from dataclasses import dataclass, field
from typing import Any, Iterator

from lark import Token

from genhrl_dsl.diagnostics import Diagnostic, Span
from genhrl_dsl.syntax import ast, codes

Position = tuple[int, int, int]
"""(offset, line, column) of a place in the text, lines and columns 1-based."""


@dataclass(frozen=True, slots=True)
class Piece:
    """What a rule that is no node of its own reduces to (a unit, a name list, a `for` dwell, a
    parenthesised expression...): its value and where its text begins and ends."""

    rule: str
    value: Any
    begin: Position
    end: Position


@dataclass
class BuildContext:
    """What one parse collects besides the tree."""

    file: str
    max_depth: int
    too_deep: Span | None = None
    """The first expression (outermost) holding a node nested deeper than `max_depth`."""
    _number_problems: dict[int, Diagnostic] = field(default_factory=dict)
    _depths: dict[int, tuple[int, ast.Node]] = field(default_factory=dict)

    @property
    def number_problems(self) -> list[Diagnostic]:
        """Numbers too large to be a finite float, in text order. Keyed by offset, because the
        error recovery's trial reductions may build the same number twice."""
        return [self._number_problems[offset] for offset in sorted(self._number_problems)]

    def report_number(self, token: Token, diagnostic: Diagnostic) -> None:
        self._number_problems[token.start_pos] = diagnostic

    def depth(self, node: ast.Node) -> int:
        return self._depths.get(id(node), (1, node))[0]

    def note_depth(self, node: ast.Node, children: tuple) -> ast.Node:
        """Record a node's expression depth (1 + its deepest operand). The node is kept with its
        depth, so its id cannot be reused by another node during the parse."""
        depth = 1 + max((self.depth(child) for child in children), default=0)
        if depth > 1:
            self._depths[id(node)] = (depth, node)
        return node


_CURRENT: contextvars.ContextVar[BuildContext] = contextvars.ContextVar("genhrl_syntax_build")


@contextlib.contextmanager
def building(file: str, max_depth: int) -> Iterator[BuildContext]:
    """Make a fresh `BuildContext` current while the body parses one file."""
    context = BuildContext(file, max_depth)
    token = _CURRENT.set(context)
    try:
        yield context
    finally:
        _CURRENT.reset(token)


def begin(value) -> Position:
    if isinstance(value, Token):
        return value.start_pos, value.line, value.column
    if isinstance(value, Piece):
        return value.begin
    if isinstance(value, ast.Node):
        span = value.span
        return span.start, span.line, span.column
    return begin(value.children[0])  # lark's own tree of an inlined repetition (`item*`)


def end(value) -> Position:
    if isinstance(value, Token):
        if value.end_pos is None:  # a token the error recovery's trial copied (lark drops its end)
            return value.start_pos + len(value), value.line, value.column + len(value)
        return value.end_pos, value.end_line, value.end_column
    if isinstance(value, Piece):
        return value.end
    if isinstance(value, ast.Node):
        span = value.span
        return span.end, span.end_line, span.end_column
    return end(value.children[-1])


def _span(children: list) -> Span:
    file = _CURRENT.get().file
    if not children:
        return Span.trusted(file=file, start=0, end=0, line=1, column=1, end_line=1, end_column=1)
    (start, line, column), (stop, end_line, end_column) = begin(children[0]), end(children[-1])
    return Span.trusted(file=file, start=start, end=stop, line=line, column=column, end_line=end_line, end_column=end_column)


def _ident(token: Token) -> ast.Ident:
    return ast.Ident.trusted(span=_span([token]), name=str(token))


def _number_literal(token: Token, span: Span, unit: str | None = None) -> ast.NumberLit:
    value = float(str(token).replace("_", ""))
    if not math.isfinite(value):
        problem = codes.INVALID_NUMBER.at(_span([token]), f"number {str(token)!r} is too large to be a finite float")
        _CURRENT.get().report_number(token, problem)
        value = 0.0
    return ast.NumberLit.trusted(span=span, text=str(token), value=value, unit=unit)


def _piece(rule: str, value, children: list) -> Piece:
    return Piece(rule, value, begin(children[0]), end(children[-1]))


def _nodes(children: list, kind: type) -> tuple:
    return tuple(child for child in children if isinstance(child, kind))


def _named(children: list, rule: str) -> Piece | None:
    return next((c for c in children if isinstance(c, Piece) and c.rule == rule), None)


def _operand(value):
    """An expression below another one: a parenthesised expression is its content."""
    return value.value if isinstance(value, Piece) else value


def _value(value) -> ast.Node:
    """An expression a statement holds (the outermost of its tree): checked against the depth limit."""
    node = _operand(value)
    context = _CURRENT.get()
    if context.too_deep is None and context.depth(node) > context.max_depth:
        context.too_deep = node.span
    return node


def _expression(node: ast.Node, *operands) -> ast.Node:
    return _CURRENT.get().note_depth(node, operands)


def _word_piece(rule: str):
    """The reduction of a `!rule` of words: its one word, as written."""

    def reduce(self, children: list) -> Piece:
        return _piece(rule, str(children[0]), children)

    return reduce


def _rule_piece(rule: str):
    """The reduction of an alternative that only says which one it is (`box`, `body`, ...)."""

    def reduce(self, children: list) -> Piece:
        return _piece(rule, rule, children)

    return reduce


class SyntaxTreeBuilder:
    """The reduction of each rule (methods named after the grammar's rules and aliases)."""

    # ------------------------------------------------------------ declarations

    def start(self, children: list) -> ast.Module:
        header = next((c for c in children if isinstance(c, ast.Header)), None)
        items = tuple(c for c in children if isinstance(c, ast.Node) and not isinstance(c, ast.Header))
        return ast.Module.trusted(span=_span(children), header=header, items=items)

    def header(self, children: list) -> ast.Header:
        return ast.Header.trusted(span=_span(children), version=str(children[1]))

    def import_decl(self, children: list) -> ast.Import:
        return ast.Import.trusted(span=_span(children), path=str(children[1])[1:-1])

    def robot_decl(self, children: list) -> ast.RobotDecl:
        return ast.RobotDecl.trusted(
            span=_span(children),
            name=_ident(children[1]),
            source=children[3],
            fields=_nodes(children, ast.Field_),
            aliases=_nodes(children, ast.Alias),
        )

    def menagerie_source(self, children: list) -> ast.RobotSource:
        return ast.RobotSource.trusted(span=_span(children), kind="menagerie", value=str(children[0]))

    def mjcf_source(self, children: list) -> ast.RobotSource:
        return ast.RobotSource.trusted(span=_span(children), kind="mjcf", value=str(children[1])[1:-1])

    def robot_field(self, children: list) -> ast.Field_:
        return ast.Field_.trusted(span=_span(children), key=children[0], value=_value(children[1]))

    def alias(self, children: list) -> ast.Alias:
        return ast.Alias.trusted(
            span=_span(children), name=_ident(children[1]), target_kind=children[3].rule, target=_ident(children[4])
        )

    def scene_decl(self, children: list) -> ast.SceneDecl:
        return ast.SceneDecl.trusted(
            span=_span(children), name=_ident(children[1]), objects=_nodes(children, ast.ObjectDecl)
        )

    def object_decl(self, children: list) -> ast.ObjectDecl:
        shape = children[3]
        return ast.ObjectDecl.trusted(
            span=_span(children),
            name=_ident(children[1]),
            shape=shape.rule,
            shape_span=_span([shape]),
            fields=_nodes(children, ast.Field_),
        )

    def object_field(self, children: list) -> ast.Field_:
        return ast.Field_.trusted(span=_span(children), key=children[0], value=_value(children[1]))

    def mobility(self, children: list) -> ast.Field_:
        return ast.Field_.trusted(span=_span(children), key=children[0])

    def train_decl(self, children: list) -> ast.TrainDecl:
        return ast.TrainDecl.trusted(
            span=_span(children), fields=_nodes(children, ast.Field_), budgets=_nodes(children, ast.Budget)
        )

    def train_field(self, children: list) -> ast.Field_:
        number = children[1]
        return ast.Field_.trusted(span=_span(children), key=children[0], value=_number_literal(number, _span([number])))

    def budget(self, children: list) -> ast.Budget:
        steps = successes = None
        for item in children:
            if isinstance(item, Piece):
                literal, unit = item.value
                if unit == "steps":
                    steps = literal
                else:
                    successes = literal
        return ast.Budget.trusted(span=_span(children), steps=steps, successes=successes)

    def budget_item(self, children: list) -> Piece:
        number, unit = children
        return _piece("budget_item", (_number_literal(number, _span([number])), unit.value), children)

    def skill_decl(self, children: list) -> ast.SkillDecl:
        level = children[3]
        body = tuple(c for c in children[5:-1] if isinstance(c, ast.Node))
        return ast.SkillDecl.trusted(
            span=_span(children), name=_ident(children[1]), level=_number_literal(level, _span([level])), body=body
        )

    def children(self, children: list) -> ast.Children:
        return ast.Children.trusted(span=_span(children), names=self._names(children))

    def observe(self, children: list) -> ast.Observe:
        return ast.Observe.trusted(span=_span(children), names=self._names(children))

    @staticmethod
    def _names(children: list) -> tuple[ast.Ident, ...]:
        names = _named(children, "name_list")
        return names.value if names is not None else ()

    def name_list(self, children: list) -> Piece:
        return _piece("name_list", tuple(_ident(c) for c in children if c.type == "NAME"), children)

    def init(self, children: list) -> ast.Init:
        return ast.Init.trusted(span=_span(children), after=children[1].value)

    def init_after(self, children: list) -> Piece:
        return _piece("init_source", _ident(children[1]), children)

    def init_default(self, children: list) -> Piece:
        return _piece("init_source", None, children)

    def let(self, children: list) -> ast.Let:
        return ast.Let.trusted(span=_span(children), name=_ident(children[1]), value=_value(children[3]))

    def reward(self, children: list) -> ast.Reward:
        return ast.Reward.trusted(span=_span(children), items=_nodes(children, (ast.Term, ast.AutoShape)))

    def success(self, children: list) -> ast.Success:
        return ast.Success.trusted(span=_span(children), predicate=_value(children[1]), dwell=self._dwell(children))

    def failure(self, children: list) -> ast.Failure:
        return ast.Failure.trusted(
            span=_span(children), name=_ident(children[1]), predicate=_value(children[3]), dwell=self._dwell(children)
        )

    @staticmethod
    def _dwell(children: list) -> ast.Node | None:
        dwell = _named(children, "dwell")
        return dwell.value if dwell is not None else None

    def dwell(self, children: list) -> Piece:
        return _piece("dwell", _value(children[1]), children)

    def timeout(self, children: list) -> ast.Timeout:
        return ast.Timeout.trusted(span=_span(children), value=_value(children[1]))

    def skill_train(self, children: list) -> ast.SkillTrain:
        return ast.SkillTrain.trusted(span=_span(children), train=children[0])

    def term(self, children: list) -> ast.Term:
        return ast.Term.trusted(
            span=_span(children),
            term_kind=children[0].value,
            name=_ident(children[1]),
            value=_value(children[3]),
            modifiers=_nodes(children, ast.Modifier),
        )

    def auto_shape(self, children: list) -> ast.AutoShape:
        return ast.AutoShape.trusted(span=_span(children), modifiers=_nodes(children, ast.Modifier))

    def term_mod(self, children: list) -> ast.Modifier:
        return ast.Modifier.trusted(span=_span(children), key=children[0], value=_value(children[1]))

    # ------------------------------------------------------------ keywords (`!rule`s keep their token)

    def _keyword(self, children: list) -> ast.Ident:
        return _ident(children[0])

    robot_key = object_key = mobility_kind = term_key = train_key = _keyword
    term_kind, budget_unit, unit = _word_piece("term_kind"), _word_piece("budget_unit"), _word_piece("unit")
    body, site, joint = _rule_piece("body"), _rule_piece("site"), _rule_piece("joint")
    box, sphere, cylinder, capsule = _rule_piece("box"), _rule_piece("sphere"), _rule_piece("cylinder"), _rule_piece("capsule")

    # ------------------------------------------------------------ expressions

    def atom(self, children: list) -> Piece:
        """`( expr )`: the expression keeps its own span; what holds it spans the parentheses."""
        return _piece("parenthesised", _operand(children[1]), children)

    def number(self, children: list) -> ast.NumberLit:
        unit = children[1].value if len(children) > 1 else None
        return _number_literal(children[0], _span(children), unit)

    def vector(self, children: list) -> ast.VectorLit:
        unit = children[-1].value if isinstance(children[-1], Piece) and children[-1].rule == "unit" else None
        elements = tuple(_operand(c) for c in children[1 : -2 if unit is not None else -1] if not isinstance(c, Token))
        return _expression(ast.VectorLit.trusted(span=_span(children), elements=elements, unit=unit), *elements)

    def name(self, children: list) -> ast.NameRef:
        return ast.NameRef.trusted(span=_span(children), name=str(children[0]))

    def true(self, children: list) -> ast.BoolLit:
        return ast.BoolLit.trusted(span=_span(children), value=True)

    def false(self, children: list) -> ast.BoolLit:
        return ast.BoolLit.trusted(span=_span(children), value=False)

    def member(self, children: list) -> ast.Member:
        base = _operand(children[0])
        return _expression(ast.Member.trusted(span=_span(children), base=base, name=_ident(children[2])), base)

    def call(self, children: list) -> ast.Call:
        args = tuple(_operand(c) for c in children[2:-1] if not isinstance(c, Token))
        return _expression(ast.Call.trusted(span=_span(children), func=_ident(children[0]), args=args), *args)

    def unary(self, children: list) -> ast.Unary:
        operand = _operand(children[1])
        return _expression(ast.Unary.trusted(span=_span(children), op=str(children[0]), operand=operand), operand)

    def not_op(self, children: list) -> ast.Unary:
        operand = _operand(children[1])
        return _expression(ast.Unary.trusted(span=_span(children), op="not", operand=operand), operand)

    def binary(self, children: list) -> ast.Binary:
        return self._binary(children, str(children[1]))

    def and_op(self, children: list) -> ast.Binary:
        return self._binary(children, "and")

    def or_op(self, children: list) -> ast.Binary:
        return self._binary(children, "or")

    @staticmethod
    def _binary(children: list, op: str) -> ast.Binary:
        left, right = _operand(children[0]), _operand(children[2])
        return _expression(ast.Binary.trusted(span=_span(children), op=op, left=left, right=right), left, right)

    def compare(self, children: list) -> ast.Compare:
        operands = tuple(_operand(c) for c in children[0::2])
        ops = tuple(str(c) for c in children[1::2])
        return _expression(ast.Compare.trusted(span=_span(children), operands=operands, ops=ops), *operands)
