"""lark parse tree -> `ast` nodes, with a span on every node.

A hand-written builder rather than lark's Transformer: it dispatches on the rule name, turns
literal problems (a number that overflows) into diagnostics instead of exceptions, and is only
ever called on trees whose depth `too_deep_expression` has bounded.
"""

from __future__ import annotations

import math
from typing import Callable

from lark import Token, Tree

from genhrl_dsl.diagnostics import Diagnostic, SourceFile, Span
from genhrl_dsl.syntax import ast, codes


EXPRESSION_RULES = frozenset(
    {"number", "vector", "name", "member", "call", "true", "false", "unary", "not_op", "binary", "and_op", "or_op", "compare"}
)


def too_deep_expression(tree: Tree, limit: int) -> Tree | None:
    """The outermost expression holding a node deeper than `limit`, if any (else that node).

    Iterative, so a 10,000-term expression cannot overflow the Python stack.
    """
    stack: list[tuple[Tree, int, Tree | None]] = [(tree, 1, None)]
    while stack:
        node, depth, outer = stack.pop()
        if outer is None and node.data in EXPRESSION_RULES:
            outer = node
        if depth > limit:
            return outer if outer is not None else node
        stack.extend((child, depth + 1, outer) for child in node.children if isinstance(child, Tree))
    return None


class TreeBuilder:
    def __init__(self, source: SourceFile) -> None:
        self.source = source
        self.diagnostics: list[Diagnostic] = []
        self._expr: dict[str, Callable[[Tree], ast.Expr]] = {
            "number": self._number,
            "vector": self._vector,
            "name": self._name,
            "member": self._member,
            "call": self._call,
            "true": lambda t: ast.BoolLit.trusted(span=self._span(t), value=True),
            "false": lambda t: ast.BoolLit.trusted(span=self._span(t), value=False),
            "unary": self._unary,
            "not_op": self._not,
            "binary": self._binary,
            "and_op": self._logical("and"),
            "or_op": self._logical("or"),
            "compare": self._compare,
        }

    # ------------------------------------------------------------ helpers

    def _span(self, node: Tree | Token) -> Span:
        if isinstance(node, Token):
            return self.source.span(node.start_pos, node.end_pos)
        if node.meta.empty:
            return self.source.span(0, 0)
        return self.source.span(node.meta.start_pos, node.meta.end_pos)

    def _ident(self, token: Token) -> ast.Ident:
        return ast.Ident.trusted(span=self._span(token), name=str(token))

    def _keyword(self, tree: Tree) -> ast.Ident:
        """A `!rule` of keywords (robot_key, term_key, ...) keeps its one token."""
        return self._ident(tree.children[0])

    @staticmethod
    def _trees(node: Tree, *names: str) -> list[Tree]:
        return [c for c in node.children if isinstance(c, Tree) and c.data in names]

    def _number_value(self, token: Token) -> float:
        text = str(token).replace("_", "")
        value = float(text)
        if not math.isfinite(value):
            self.diagnostics.append(
                codes.INVALID_NUMBER.at(
                    self._span(token),
                    f"number {str(token)!r} is too large to be a finite float",
                )
            )
            return 0.0
        return value

    # ------------------------------------------------------------ declarations

    def module(self, tree: Tree) -> ast.Module:
        header: ast.Header | None = None
        items: list = []
        for child in tree.children:
            if not isinstance(child, Tree):
                continue
            if child.data == "header":
                header = ast.Header.trusted(span=self._span(child), version=str(child.children[0]))
                continue
            build = getattr(self, "_" + child.data, None)
            if build is not None:
                items.append(build(child))
        return ast.Module.trusted(span=self._span(tree), header=header, items=tuple(items))

    def _import_decl(self, tree: Tree) -> ast.Import:
        return ast.Import.trusted(span=self._span(tree), path=str(tree.children[0])[1:-1])

    def _robot_decl(self, tree: Tree) -> ast.RobotDecl:
        name, source_tree, *stmts = tree.children
        kind = "menagerie" if source_tree.data == "menagerie_source" else "mjcf"
        raw = str(source_tree.children[0])
        source = ast.RobotSource.trusted(
            span=self._span(source_tree), kind=kind, value=raw if kind == "menagerie" else raw[1:-1]
        )
        fields, aliases = [], []
        for stmt in stmts:
            if stmt.data == "robot_field":
                key_tree, value = stmt.children
                fields.append(
                    ast.Field_.trusted(span=self._span(stmt), key=self._keyword(key_tree), value=self.expr(value))
                )
            else:
                alias_name, kind_tree, target = stmt.children
                aliases.append(
                    ast.Alias.trusted(
                        span=self._span(stmt),
                        name=self._ident(alias_name),
                        target_kind=kind_tree.data,
                        target=self._ident(target),
                    )
                )
        return ast.RobotDecl.trusted(
            span=self._span(tree),
            name=self._ident(name),
            source=source,
            fields=tuple(fields),
            aliases=tuple(aliases),
        )

    def _scene_decl(self, tree: Tree) -> ast.SceneDecl:
        name, *objects = tree.children
        return ast.SceneDecl.trusted(
            span=self._span(tree),
            name=self._ident(name),
            objects=tuple(self._object(o) for o in objects),
        )

    def _object(self, tree: Tree) -> ast.ObjectDecl:
        name, shape, *stmts = tree.children
        fields = []
        for stmt in stmts:
            if stmt.data == "object_field":
                key_tree, value = stmt.children
                fields.append(
                    ast.Field_.trusted(span=self._span(stmt), key=self._keyword(key_tree), value=self.expr(value))
                )
            else:
                fields.append(ast.Field_.trusted(span=self._span(stmt), key=self._keyword(stmt.children[0])))
        return ast.ObjectDecl.trusted(
            span=self._span(tree),
            name=self._ident(name),
            shape=shape.data,
            shape_span=self._span(shape),
            fields=tuple(fields),
        )

    def _train_decl(self, tree: Tree) -> ast.TrainDecl:
        fields, budgets = [], []
        for stmt in tree.children:
            if stmt.data == "train_field":
                key_tree, number = stmt.children
                fields.append(
                    ast.Field_.trusted(span=self._span(stmt), key=self._keyword(key_tree), value=self._number_token(number))
                )
            else:
                steps = successes = None
                for item in stmt.children:
                    number, unit = item.children
                    literal = self._number_token(number)
                    if str(unit.children[0]) == "steps":
                        steps = literal
                    else:
                        successes = literal
                budgets.append(ast.Budget.trusted(span=self._span(stmt), steps=steps, successes=successes))
        return ast.TrainDecl.trusted(span=self._span(tree), fields=tuple(fields), budgets=tuple(budgets))

    def _number_token(self, token: Token) -> ast.NumberLit:
        return ast.NumberLit.trusted(span=self._span(token), text=str(token), value=self._number_value(token))

    def _skill_decl(self, tree: Tree) -> ast.SkillDecl:
        name, level, *stmts = tree.children
        body = [self._skill_stmt(stmt) for stmt in stmts]
        return ast.SkillDecl.trusted(
            span=self._span(tree),
            name=self._ident(name),
            level=self._number_token(level),
            body=tuple(body),
        )

    def _names(self, tree: Tree) -> tuple[ast.Ident, ...]:
        lists = self._trees(tree, "name_list")
        return tuple(self._ident(t) for t in lists[0].children) if lists else ()

    def _dwell(self, tree: Tree) -> ast.Expr | None:
        dwell = self._trees(tree, "dwell")
        return self.expr(dwell[0].children[0]) if dwell else None

    def _skill_stmt(self, stmt: Tree):
        span = self._span(stmt)
        kind = stmt.data
        children = stmt.children
        if kind == "children":
            return ast.Children.trusted(span=span, names=self._names(stmt))
        if kind == "observe":
            return ast.Observe.trusted(span=span, names=self._names(stmt))
        if kind == "init":
            source = children[0]
            after = self._ident(source.children[0]) if source.data == "init_after" else None
            return ast.Init.trusted(span=span, after=after)
        if kind == "let":
            return ast.Let.trusted(span=span, name=self._ident(children[0]), value=self.expr(children[1]))
        if kind == "reward":
            return ast.Reward.trusted(span=span, items=tuple(self._reward_item(item) for item in children))
        if kind == "success":
            return ast.Success.trusted(span=span, predicate=self.expr(children[0]), dwell=self._dwell(stmt))
        if kind == "failure":
            return ast.Failure.trusted(
                span=span,
                name=self._ident(children[0]),
                predicate=self.expr(children[1]),
                dwell=self._dwell(stmt),
            )
        if kind == "timeout":
            return ast.Timeout.trusted(span=span, value=self.expr(children[0]))
        return ast.SkillTrain.trusted(span=span, train=self._train_decl(children[0]))

    def _modifiers(self, trees: list) -> tuple[ast.Modifier, ...]:
        return tuple(
            ast.Modifier.trusted(span=self._span(m), key=self._keyword(m.children[0]), value=self.expr(m.children[1]))
            for m in trees
        )

    def _reward_item(self, tree: Tree):
        if tree.data == "auto_shape":
            return ast.AutoShape.trusted(span=self._span(tree), modifiers=self._modifiers(tree.children))
        kind_tree, name, value, *modifiers = tree.children
        return ast.Term.trusted(
            span=self._span(tree),
            term_kind=str(kind_tree.children[0]),
            name=self._ident(name),
            value=self.expr(value),
            modifiers=self._modifiers(modifiers),
        )

    # ------------------------------------------------------------ expressions

    def expr(self, node: Tree | Token) -> ast.Expr:
        if isinstance(node, Token):
            # A bare token only reaches here through an inlined rule: a name or a number.
            if node.type == "NUMBER":
                return self._number_token(node)
            return ast.NameRef.trusted(span=self._span(node), name=str(node))
        return self._expr[node.data](node)

    def _unit_of(self, children: list) -> tuple[list, str | None]:
        if children and isinstance(children[-1], Tree) and children[-1].data == "unit":
            return children[:-1], str(children[-1].children[0])
        return children, None

    def _number(self, tree: Tree) -> ast.NumberLit:
        children, unit = self._unit_of(tree.children)
        token = children[0]
        return ast.NumberLit.trusted(
            span=self._span(tree), text=str(token), value=self._number_value(token), unit=unit
        )

    def _vector(self, tree: Tree) -> ast.VectorLit:
        children, unit = self._unit_of(tree.children)
        return ast.VectorLit.trusted(
            span=self._span(tree), elements=tuple(self.expr(c) for c in children), unit=unit
        )

    def _name(self, tree: Tree) -> ast.NameRef:
        return ast.NameRef.trusted(span=self._span(tree), name=str(tree.children[0]))

    def _member(self, tree: Tree) -> ast.Member:
        base, name = tree.children
        return ast.Member.trusted(span=self._span(tree), base=self.expr(base), name=self._ident(name))

    def _call(self, tree: Tree) -> ast.Call:
        name, *args = tree.children
        return ast.Call.trusted(
            span=self._span(tree), func=self._ident(name), args=tuple(self.expr(a) for a in args)
        )

    def _unary(self, tree: Tree) -> ast.Unary:
        op, operand = tree.children
        return ast.Unary.trusted(span=self._span(tree), op=str(op), operand=self.expr(operand))

    def _not(self, tree: Tree) -> ast.Unary:
        return ast.Unary.trusted(span=self._span(tree), op="not", operand=self.expr(tree.children[0]))

    def _binary(self, tree: Tree) -> ast.Binary:
        left, op, right = tree.children
        return ast.Binary.trusted(
            span=self._span(tree), op=str(op), left=self.expr(left), right=self.expr(right)
        )

    def _logical(self, op: str) -> Callable[[Tree], ast.Binary]:
        def build(tree: Tree) -> ast.Binary:
            left, right = tree.children
            return ast.Binary.trusted(
                span=self._span(tree), op=op, left=self.expr(left), right=self.expr(right)
            )

        return build

    def _compare(self, tree: Tree) -> ast.Compare:
        operands = tree.children[0::2]
        ops = tree.children[1::2]
        return ast.Compare.trusted(
            span=self._span(tree),
            operands=tuple(self.expr(o) for o in operands),
            ops=tuple(str(o) for o in ops),
        )
