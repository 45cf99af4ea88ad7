"""The typed, immutable syntax tree of a .genhrl file.

Every node carries the `span` it was parsed from. Spans are excluded from equality and from
`model_dump()`, so two trees that differ only in layout compare equal (the formatter's round-trip
property is `parse(fmt(x)) == parse(x)`). Nodes keep what the author wrote (units, keyword names,
duplicate fields); meaning is given later by `genhrl_dsl.check`.
"""

# Annotations are evaluated eagerly (no `from __future__ import annotations`): as strings, pydantic
# would compile each one when the classes are made, a noticeable part of `genhrlc check`'s start-up.
from typing import Annotated, Literal, Union

from pydantic import ConfigDict, Field

from genhrl_dsl.diagnostics import Span
from genhrl_dsl.diagnostics.model import ValueModel


class Node(ValueModel):
    # The parser builds every node with `trusted`, so `genhrlc check` never builds a validator
    # of the tree (`defer_build`: one is built only if a node is ever validated).
    model_config = ConfigDict(frozen=True, extra="forbid", defer_build=True)

    span: Span = Field(exclude=True, repr=False)

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.model_dump() == other.model_dump()  # type: ignore[union-attr]

    def __hash__(self) -> int:
        return hash((type(self).__name__, repr(self.model_dump())))


class Ident(Node):
    """A name as written, with its own span (for go-to-definition and did-you-mean fixes)."""

    name: str


# ---------------------------------------------------------------- expressions


class NumberLit(Node):
    kind: Literal["number"] = "number"
    text: str
    value: float
    unit: str | None = None


class BoolLit(Node):
    kind: Literal["bool"] = "bool"
    value: bool


class VectorLit(Node):
    kind: Literal["vector"] = "vector"
    elements: tuple["Expr", ...]
    unit: str | None = None


class NameRef(Node):
    kind: Literal["name"] = "name"
    name: str


class Member(Node):
    """`base.name`: a body of a robot, an attribute of an object or body, or a component."""

    kind: Literal["member"] = "member"
    base: "Expr"
    name: Ident


class Call(Node):
    kind: Literal["call"] = "call"
    func: Ident
    args: tuple["Expr", ...]


class Unary(Node):
    kind: Literal["unary"] = "unary"
    op: Literal["-", "+", "not"]
    operand: "Expr"


class Binary(Node):
    kind: Literal["binary"] = "binary"
    op: Literal["+", "-", "*", "/", "^", "and", "or"]
    left: "Expr"
    right: "Expr"


class Compare(Node):
    """A comparison chain `a < b <= c`, meaning `a < b and b <= c`."""

    kind: Literal["compare"] = "compare"
    operands: tuple["Expr", ...]
    ops: tuple[Literal["<", "<=", ">", ">=", "==", "!="], ...]


Expr = Annotated[
    Union[NumberLit, BoolLit, VectorLit, NameRef, Member, Call, Unary, Binary, Compare],
    Field(discriminator="kind"),
]


# ---------------------------------------------------------------- declarations


class Field_(Node):
    """`key value;` inside a robot, object or train block. `value` is None for flags (`static;`)."""

    key: Ident
    value: Expr | None = None


class Header(Node):
    version: str


class Import(Node):
    kind: Literal["import"] = "import"
    path: str


class RobotSource(Node):
    """Where the robot's MJCF comes from: a menagerie model name or a path relative to the spec."""

    kind: Literal["menagerie", "mjcf"]
    value: str


class Alias(Node):
    name: Ident
    target_kind: Literal["body", "site", "joint"]
    target: Ident


class RobotDecl(Node):
    kind: Literal["robot"] = "robot"
    name: Ident
    source: RobotSource
    fields: tuple[Field_, ...] = ()
    aliases: tuple[Alias, ...] = ()


class ObjectDecl(Node):
    name: Ident
    shape: Literal["box", "sphere", "cylinder", "capsule"]
    shape_span: Span = Field(exclude=True, repr=False)
    fields: tuple[Field_, ...] = ()


class SceneDecl(Node):
    kind: Literal["scene"] = "scene"
    name: Ident
    objects: tuple[ObjectDecl, ...] = ()


class Budget(Node):
    steps: NumberLit | None = None
    successes: NumberLit | None = None


class TrainDecl(Node):
    kind: Literal["train"] = "train"
    fields: tuple[Field_, ...] = ()
    budgets: tuple[Budget, ...] = ()


class Modifier(Node):
    """`weight W`, `scale S`, `clip [lo, hi]` or `when P` after a reward term."""

    key: Ident
    value: Expr


class Term(Node):
    kind: Literal["term"] = "term"
    term_kind: Literal["main", "shape", "penalty"]
    name: Ident
    value: Expr
    modifiers: tuple[Modifier, ...] = ()


class AutoShape(Node):
    """`auto_shape ...;`: a dense term derived from the success predicate (STL robustness)."""

    kind: Literal["auto_shape"] = "auto_shape"
    modifiers: tuple[Modifier, ...] = ()


RewardItem = Annotated[Union[Term, AutoShape], Field(discriminator="kind")]


class Children(Node):
    kind: Literal["children"] = "children"
    names: tuple[Ident, ...]


class Init(Node):
    kind: Literal["init"] = "init"
    after: Ident | None = None


class Observe(Node):
    kind: Literal["observe"] = "observe"
    names: tuple[Ident, ...]


class Let(Node):
    kind: Literal["let"] = "let"
    name: Ident
    value: Expr


class Reward(Node):
    kind: Literal["reward"] = "reward"
    items: tuple[RewardItem, ...]


class Success(Node):
    kind: Literal["success"] = "success"
    predicate: Expr
    dwell: Expr | None = None


class Failure(Node):
    kind: Literal["failure"] = "failure"
    name: Ident
    predicate: Expr
    dwell: Expr | None = None


class Timeout(Node):
    kind: Literal["timeout"] = "timeout"
    value: Expr


class SkillTrain(Node):
    kind: Literal["skill_train"] = "skill_train"
    train: TrainDecl


SkillStmt = Annotated[
    Union[Children, Init, Observe, Let, Reward, Success, Failure, Timeout, SkillTrain],
    Field(discriminator="kind"),
]


class SkillDecl(Node):
    kind: Literal["skill"] = "skill"
    name: Ident
    level: NumberLit
    body: tuple[SkillStmt, ...] = ()


Item = Annotated[
    Union[Import, RobotDecl, SceneDecl, SkillDecl, TrainDecl], Field(discriminator="kind")
]


class Module(Node):
    """One parsed file. `header` is None when the version line is missing (a diagnostic says so)."""

    header: Header | None
    items: tuple[Item, ...] = ()


class Comment(Node):
    """A `//` comment; kept beside the tree (not in it) for the formatter and the language server."""

    text: str
