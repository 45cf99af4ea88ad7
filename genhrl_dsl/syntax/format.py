"""`genhrlc fmt`: the one canonical layout of a .genhrl file, keeping every comment.

The canonical text is a function of the syntax tree, the comments and where the author left
blank lines, so formatting is idempotent and `parse(fmt(x))` equals `parse(x)`. Layout:

- The header `genhrl 0.1;` comes first; exactly one blank line separates top-level items; the
  file ends with one newline. Two spaces indent each block level; one statement per line.
- Items and statements keep their order (robot fields and aliases, train fields and budgets too).
- Short blocks (`robot`, `object`, `train`, also a skill's `train`) stay on one line,
  `object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }`, when that
  line fits in 100 columns and the block holds no comment; otherwise one field per line.
  `scene`, `skill` and `reward` blocks are always multi-line. An empty block prints `{}`.
- A statement longer than 100 columns wraps onto continuation lines indented 4 more spaces: its
  modifiers (`scale`, `clip`, `weight`, `when`, the dwell `for`) move after the expression,
  filled greedily into lines of 100 columns; if `lead expression` alone is still too long, the
  expression also breaks before each operator of its top-level `and`/`or`/`+ -`/`* /` chain, one
  operand a line (a conjunction reads as a checklist). Trailing comments never count towards the
  width.
- Expressions: see `format_expr` (minimal parentheses, spacing, numbers as written).
- Blank lines: inside a multi-line block a single blank line between two statements (or comments)
  is kept where the author had one or more; never one after `{` or before `}`.
- Comments (`//`, trailing whitespace removed): a comment on its own line stays on its own line
  before the item or statement that follows it, at that item's indentation (before `}` at the
  block's inner indentation when nothing follows). A comment after code stays at the end of the
  line of the statement it followed, two spaces after it; one inside a statement (in a multi-line
  expression) moves to the end of that statement's last line; one inside a block header (before
  its `{`) goes to the end of the header line. Several on one line are joined by two spaces.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

from genhrl_dsl.diagnostics import Diagnostic, SourceFile
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.format_expr import chain_pieces, render_expr
from genhrl_dsl.syntax.parser import parse_text

MAX_WIDTH = 100
INDENT = 2
CONTINUATION = 4


@dataclass(frozen=True)
class FormatResult:
    """The canonical text, or None (with the parser's diagnostics) when the input does not parse."""

    text: str | None
    diagnostics: tuple[Diagnostic, ...]


def format_source(text: str, name: str = "<input>") -> FormatResult:
    parsed = parse_text(text, name)
    if not parsed.ok:
        return FormatResult(None, parsed.diagnostics)
    return FormatResult(format_module(parsed.module, parsed.comments, parsed.source), ())


def format_module(module: ast.Module, comments: tuple[ast.Comment, ...], source: SourceFile) -> str:
    root = _Block(start=0, end=len(source.text), open_end=0, header=None, children=_module_units(module, source))
    for comment in comments:
        _attach(root, comment, source.text)
    lines: list[str] = []
    _emit_body(root, 0, source.text, lines, top_level=True)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- layout units
# A file becomes a tree of statements and blocks carrying their source offsets; each call of
# `format_module` builds a fresh one, hands every comment to one of its units, then prints it.


@dataclass
class _Stmt:
    """One `;`-terminated statement: `lead expr tail...;`, the tails being wrap points."""

    start: int
    end: int
    lead: str
    expr: ast.Expr | None = None
    tails: tuple[str, ...] = ()
    leading: list[ast.Comment] = field(default_factory=list)
    trailing: list[str] = field(default_factory=list)


@dataclass
class _Block:
    """`header { children }`; the root of a file is a block without a header or braces."""

    start: int
    end: int
    open_end: int
    header: str | None
    children: list["_Stmt | _Block"]
    inline: bool = False
    leading: list[ast.Comment] = field(default_factory=list)
    trailing: list[str] = field(default_factory=list)
    after_open: list[str] = field(default_factory=list)
    before_close: list[ast.Comment] = field(default_factory=list)
    child_starts: list[int] = field(init=False)

    def __post_init__(self) -> None:
        self.child_starts = [child.start for child in self.children]


def _module_units(module: ast.Module, source: SourceFile) -> list[_Stmt | _Block]:
    units: list[_Stmt | _Block] = []
    if module.header is not None:
        units.append(_stmt(module.header, f"genhrl {module.header.version}"))
    units.extend(_item(item, source.text) for item in module.items)
    return units


def _stmt(node: ast.Node, lead: str, expr: ast.Expr | None = None, tails: tuple[str, ...] = ()) -> _Stmt:
    return _Stmt(start=node.span.start, end=node.span.end, lead=lead, expr=expr, tails=tails)


def _block(node: ast.Node, header: str, children: list, text: str, inline: bool) -> _Block:
    start = node.span.start
    return _Block(
        start=start, end=node.span.end, open_end=_open_brace_end(text, start),
        header=header, children=children, inline=inline,
    )


def _by_position(nodes) -> list:
    return sorted(nodes, key=lambda node: node.span.start)


def _item(item, text: str) -> _Stmt | _Block:
    if isinstance(item, ast.Import):
        return _stmt(item, f'import "{item.path}"')
    if isinstance(item, ast.RobotDecl):
        source = item.source.value if item.source.kind == "menagerie" else f'mjcf "{item.source.value}"'
        children = [_robot_stmt(s) for s in _by_position(item.fields + item.aliases)]
        return _block(item, f"robot {item.name.name} : {source}", children, text, inline=True)
    if isinstance(item, ast.SceneDecl):
        objects = [_object(o, text) for o in item.objects]
        return _block(item, f"scene {item.name.name}", objects, text, inline=False)
    if isinstance(item, ast.SkillDecl):
        body = [_skill_stmt(s, text) for s in item.body]
        return _block(item, f"skill {item.name.name} level {item.level.text}", body, text, inline=False)
    return _train(item, text)


def _field(node: ast.Field_) -> _Stmt:
    return _stmt(node, node.key.name, node.value)


def _robot_stmt(node: ast.Field_ | ast.Alias) -> _Stmt:
    if isinstance(node, ast.Field_):
        return _field(node)
    return _stmt(node, f"alias {node.name.name} = {node.target_kind} {node.target.name}")


def _object(node: ast.ObjectDecl, text: str) -> _Block:
    fields = [_field(f) for f in node.fields]
    return _block(node, f"object {node.name.name} : {node.shape}", fields, text, inline=True)


def _train(node: ast.TrainDecl, text: str) -> _Block:
    children = [_field(s) if isinstance(s, ast.Field_) else _budget(s) for s in _by_position(node.fields + node.budgets)]
    return _block(node, "train", children, text, inline=True)


def _budget(node: ast.Budget) -> _Stmt:
    limits = [(n.span.start, f"{n.text} {unit}") for n, unit in ((node.steps, "steps"), (node.successes, "successes")) if n]
    return _stmt(node, "budget " + " or ".join(limit for _, limit in sorted(limits)))


def _names(names: tuple[ast.Ident, ...]) -> str:
    return "[" + ", ".join(name.name for name in names) + "]"


def _modifiers(modifiers: tuple[ast.Modifier, ...]) -> tuple[str, ...]:
    return tuple(f"{m.key.name} {render_expr(m.value)}" for m in modifiers)


def _dwell(dwell: ast.Expr | None) -> tuple[str, ...]:
    return () if dwell is None else (f"for {render_expr(dwell)}",)


def _skill_stmt(node, text: str) -> _Stmt | _Block:
    if isinstance(node, ast.Children):
        return _stmt(node, "children " + _names(node.names))
    if isinstance(node, ast.Observe):
        return _stmt(node, "observe " + _names(node.names))
    if isinstance(node, ast.Init):
        return _stmt(node, "init default" if node.after is None else f"init after {node.after.name}")
    if isinstance(node, ast.Let):
        return _stmt(node, f"let {node.name.name} =", node.value)
    if isinstance(node, ast.Reward):
        return _block(node, "reward", [_reward_item(i) for i in node.items], text, inline=False)
    if isinstance(node, ast.Success):
        return _stmt(node, "success", node.predicate, _dwell(node.dwell))
    if isinstance(node, ast.Failure):
        return _stmt(node, f"failure {node.name.name}:", node.predicate, _dwell(node.dwell))
    if isinstance(node, ast.Timeout):
        return _stmt(node, "timeout", node.value)
    return _train(node.train, text)


def _reward_item(node: ast.Term | ast.AutoShape) -> _Stmt:
    if isinstance(node, ast.AutoShape):
        return _stmt(node, "auto_shape", tails=_modifiers(node.modifiers))
    return _stmt(node, f"{node.term_kind} {node.name.name} =", node.value, _modifiers(node.modifiers))


def _open_brace_end(text: str, offset: int) -> int:
    """The offset just after the `{` that opens the block starting at `offset`."""
    while offset < len(text):
        char = text[offset]
        if char == "{":
            return offset + 1
        if char == '"':
            offset = text.find('"', offset + 1)
        elif text.startswith("//", offset):
            offset = text.find("\n", offset)
        if offset < 0:
            break
        offset += 1
    return len(text)


# ---------------------------------------------------------------- comments


def _attach(block: _Block, comment: ast.Comment, text: str) -> None:
    """Give `comment` to the unit it belongs to (see the module docstring for the rules)."""
    start = comment.span.start
    body = comment.text.rstrip()
    while True:
        if block.header is not None and start < block.open_end:
            block.after_open.append(body)
            return
        index = bisect.bisect_right(block.child_starts, start) - 1
        inside = block.children[index] if index >= 0 and start < block.children[index].end else None
        if isinstance(inside, _Block):
            block = inside
            continue
        if inside is not None:
            inside.trailing.append(body)
        elif _on_own_line(text, start) or (index < 0 and block.header is None):
            following = block.children[index + 1] if index + 1 < len(block.children) else None
            (following.leading if following is not None else block.before_close).append(comment)
        elif index >= 0:
            block.children[index].trailing.append(body)
        else:
            block.after_open.append(body)
        return


def _on_own_line(text: str, offset: int) -> bool:
    line_start = text.rfind("\n", 0, offset) + 1
    return not text[line_start:offset].strip()


def _holds_comments(block: _Block) -> bool:
    return bool(block.after_open or block.before_close) or any(
        child.leading or child.trailing or (isinstance(child, _Block) and _holds_comments(child))
        for child in block.children
    )


# ---------------------------------------------------------------- printing


def _with_comments(line: str, comments: list[str]) -> str:
    return "  ".join([line, *comments]) if comments else line


def _blank_between(text: str, start: int, end: int) -> bool:
    """Whether the author left an empty line between offsets `start` and `end`."""
    lines = text[start:end].split("\n")
    return any(not line.strip() for line in lines[1:-1])


def _one_line(stmt: _Stmt) -> str:
    head = stmt.lead if stmt.expr is None else f"{stmt.lead} {render_expr(stmt.expr)}"
    return " ".join([head, *stmt.tails]) + ";"


def _stmt_lines(stmt: _Stmt, indent: int) -> list[str]:
    """The statement on one line, else its head, its expression chain and its packed tails."""
    pad = " " * indent
    line = _one_line(stmt)
    if indent + len(line) <= MAX_WIDTH:
        return [pad + line]
    continuation = " " * (indent + CONTINUATION)
    if stmt.expr is None:
        first, *rest = _pack((stmt.lead, *stmt.tails), MAX_WIDTH - indent, MAX_WIDTH - len(continuation))
        return [pad + first, *(continuation + packed for packed in rest)]
    head = f"{stmt.lead} {render_expr(stmt.expr)}"
    if indent + len(head) <= MAX_WIDTH:
        lines = [pad + head]
    else:
        first, *rest = chain_pieces(stmt.expr)
        lines = [f"{pad}{stmt.lead} {first}", *(continuation + piece for piece in rest)]
    if not stmt.tails:
        lines[-1] += ";"
    width = MAX_WIDTH - len(continuation)
    lines.extend(continuation + packed for packed in _pack(stmt.tails, width, width))
    return lines


def _pack(pieces: tuple[str, ...], first_width: int, width: int) -> list[str]:
    """Pieces filled greedily into lines (the first `first_width` wide); the last gets the `;`."""
    packed: list[str] = []
    for index, piece in enumerate(pieces):
        piece += ";" if index == len(pieces) - 1 else ""
        limit = width if len(packed) > 1 else first_width
        if packed and len(packed[-1]) + 1 + len(piece) <= limit:
            packed[-1] += " " + piece
        else:
            packed.append(piece)
    return packed


def _inline_text(block: _Block) -> str | None:
    """The block on one line, if it may be written so."""
    if not block.inline or _holds_comments(block):
        return None
    fields = " ".join(_one_line(child) for child in block.children if isinstance(child, _Stmt))
    return f"{block.header} {{ {fields} }}"


def _emit(unit: _Stmt | _Block, indent: int, text: str, lines: list[str]) -> None:
    if isinstance(unit, _Stmt):
        out = _stmt_lines(unit, indent)
        out[-1] = _with_comments(out[-1], unit.trailing)
        lines.extend(out)
        return
    pad = " " * indent
    if not unit.children and not unit.after_open and not unit.before_close:
        lines.append(_with_comments(f"{pad}{unit.header} {{}}", unit.trailing))
        return
    inline = _inline_text(unit)
    if inline is not None and indent + len(inline) <= MAX_WIDTH:
        lines.append(_with_comments(pad + inline, unit.trailing))
        return
    lines.append(_with_comments(f"{pad}{unit.header} {{", unit.after_open))
    _emit_body(unit, indent + INDENT, text, lines, top_level=False)
    lines.append(_with_comments(pad + "}", unit.trailing))


def _emit_body(block: _Block, indent: int, text: str, lines: list[str], top_level: bool) -> None:
    """The children of `block` with their own-line comments, and the blank lines between them.

    At the top level a blank line always follows an item; elsewhere (and after a comment) one is
    kept where the author had one.
    """
    pad = " " * indent
    previous_end: int | None = None
    previous_is_unit = False

    def separate(start: int) -> None:
        if previous_end is None:
            return
        if (top_level and previous_is_unit) or _blank_between(text, previous_end, start):
            lines.append("")

    for child in block.children:
        for comment in child.leading:
            separate(comment.span.start)
            lines.append(pad + comment.text.rstrip())
            previous_end, previous_is_unit = comment.span.end, False
        separate(child.start)
        _emit(child, indent, text, lines)
        previous_end, previous_is_unit = child.end, True
    for comment in block.before_close:
        separate(comment.span.start)
        lines.append(pad + comment.text.rstrip())
        previous_end, previous_is_unit = comment.span.end, False
