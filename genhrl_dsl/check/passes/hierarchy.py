"""Hierarchy checks (GH5xx): the shape of the skill tree and the order its skills run in.

Levels: 0 is a primitive skill (it outputs joint targets); a skill of level n > 0 chooses among
children of level n - 1; the task is the highest level. Skills run depth first, so at every
level the skills of that level run in the left-to-right order of a depth-first walk from the
task roots, and `init after X` must name the skill of the same level that ran just before; a
skill with no `init` that runs after another would train from the robot's keyframe instead.

Roots are the skills no `children` list names. They must all stand at the highest level: the
task-level policy chooses among them, so they must be options of one kind. A program of only
level-0 skills is fine (each primitive is a task of its own). A parentless skill below the
highest level is reported: a primitive as an orphan (GH503, a warning: a leftover or a draft
costs one wasted training run), a composite skill as a second hierarchy of another depth
(GH504, an error: a whole sub-task is missing from the task, or its level is wrong).
"""

from __future__ import annotations

from genhrl_dsl.check import ir
from genhrl_dsl.check.passes import hierarchy_codes as codes
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, Label, Severity, Span
from genhrl_dsl.syntax import ast


def run(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    skills = {skill.name: skill for skill in program.skills}
    decls = context.skill_decls
    cycles = find_cycles(skills)
    cycle_edges = {edge for cycle in cycles for edge in zip(cycle, cycle[1:] + cycle[:1])}
    diagnostics = [_cycle(cycle, decls) for cycle in cycles]
    diagnostics += _shared_children(skills, decls)
    diagnostics += _level_discipline(skills, decls, cycle_edges)
    diagnostics += _roots(program, skills, decls)
    diagnostics += _missing_success(program, decls)
    diagnostics += _composite_actions(program)
    diagnostics += _invalid_inits(skills, decls)
    if not any(d.severity is Severity.ERROR for d in diagnostics):
        diagnostics += _init_order(program, skills, decls)
    return diagnostics


# ---------------------------------------------------------------- structure


def find_cycles(skills: dict[str, ir.Skill]) -> list[list[str]]:
    """Each cycle of `children` once (as the skills along it, from where the walk entered it)."""
    cycles: list[list[str]] = []
    seen: set[frozenset[str]] = set()
    done: set[str] = set()
    for start in skills:
        if start in done:
            continue
        path: list[str] = [start]
        on_path = {start}
        stack = [iter(skills[start].children)]
        while stack:
            child = next(stack[-1], None)
            if child is None:
                stack.pop()
                done.add(path[-1])
                on_path.discard(path.pop())
                continue
            if child in on_path:
                cycle = path[path.index(child):]
                if frozenset(cycle) not in seen:
                    seen.add(frozenset(cycle))
                    cycles.append(cycle)
            elif child not in done:
                path.append(child)
                on_path.add(child)
                stack.append(iter(skills[child].children))
    return cycles


def _cycle(cycle: list[str], decls: dict[str, ast.SkillDecl]) -> Diagnostic:
    links = list(zip(cycle, cycle[1:] + cycle[:1]))
    closing_parent, closing_child = links[-1]
    labels = tuple(Label(span=_child_ident(decls[p], c).span, message=f"`{p}` runs `{c}`") for p, c in links[:-1])
    path = " -> ".join(cycle + cycle[:1])
    return codes.CYCLE.at(
        _child_ident(decls[closing_parent], closing_child).span,
        f"skills form a cycle: {path}",
        labels=labels,
        help="a hierarchy bottoms out in level-0 skills; remove one link of the cycle",
    )


def _shared_children(skills: dict[str, ir.Skill], decls: dict[str, ast.SkillDecl]) -> list[Diagnostic]:
    first: dict[str, ast.Ident] = {}
    diagnostics = []
    for parent in skills:
        for ident in _children_idents(decls[parent]):
            if ident.name in first:
                diagnostics.append(codes.SHARED_CHILD.at(
                    ident.span, f"`{ident.name}` is already a child elsewhere",
                    labels=(Label(span=first[ident.name].span, message="first listed here"),),
                    help="a skill has one place in the execution order; give each place its own skill",
                ))
            else:
                first[ident.name] = ident
    return diagnostics


def _level_discipline(skills: dict[str, ir.Skill], decls: dict[str, ast.SkillDecl], cycle_edges: set) -> list[Diagnostic]:
    diagnostics = []
    for skill in skills.values():
        decl = decls[skill.name]
        if skill.level == 0 and skill.children:
            diagnostics.append(codes.LEVEL_DISCIPLINE.at(
                _statement(decl, ast.Children).span,
                f"`{skill.name}` is level 0 (a primitive, it outputs joint targets) but has children",
                help=f"a skill choosing among level-{_child_level(skill, skills)} children is level {_child_level(skill, skills) + 1}",
            ))
            continue
        if skill.level > 0 and not skill.children:
            diagnostics.append(codes.LEVEL_DISCIPLINE.at(
                decl.level.span,
                f"`{skill.name}` is level {skill.level} but has no children",
                help="a primitive skill (one that outputs joint targets) is level 0",
                fix=_unsafe_replacement("make it level 0", decl.level.span, "0"),
            ))
            continue
        for child in dict.fromkeys(skill.children):
            if (skill.name, child) in cycle_edges or skills[child].level == skill.level - 1:
                continue
            diagnostics.append(codes.LEVEL_DISCIPLINE.at(
                _child_ident(decl, child).span,
                f"`{child}` is level {skills[child].level}; the children of level-{skill.level} `{skill.name}` are level {skill.level - 1}",
                labels=(Label(span=decls[child].level.span, message=f"`{child}` is declared level {skills[child].level} here"),),
                help="children are exactly one level below their parent",
            ))
    return diagnostics


def _child_level(skill: ir.Skill, skills: dict[str, ir.Skill]) -> int:
    return max(skills[child].level for child in skill.children)


def _roots(program: ir.Program, skills: dict[str, ir.Skill], decls: dict[str, ast.SkillDecl]) -> list[Diagnostic]:
    top = max((skill.level for skill in program.skills), default=0)
    diagnostics = []
    for name in program.roots:
        skill = skills[name]
        if skill.level == top:
            continue
        span = decls[name].name.span
        parents = [s.name for s in program.skills if s.level == skill.level + 1]
        where = f"list it in the `children` of a level-{skill.level + 1} skill" + (f" (e.g. `{parents[0]}`)" if parents else "")
        if skill.level == 0:
            diagnostics.append(codes.ORPHAN.at(span, f"no skill runs `{name}`: it is not in any `children` list", help=f"{where}, or delete it"))
        else:
            diagnostics.append(codes.ROOT_BELOW_TOP.at(
                span, f"`{name}` (level {skill.level}) has no parent, but the task is level {top}",
                help=f"{where}; all roots stand at the highest level",
            ))
    return diagnostics


def _missing_success(program: ir.Program, decls: dict[str, ast.SkillDecl]) -> list[Diagnostic]:
    diagnostics = []
    for skill in program.skills:
        if skill.success is not None or (skill.parent is None and skill.level > 0):
            continue
        diagnostics.append(codes.MISSING_SUCCESS.at(
            decls[skill.name].name.span, f"skill `{skill.name}` has no `success` predicate",
            help="success ends the skill and gives the next skill its start states, e.g. `success <predicate> for 0.5 s;`",
        ))
    return diagnostics


def _composite_actions(program: ir.Program) -> list[Diagnostic]:
    diagnostics = []
    for skill in program.skills:
        if skill.level == 0:
            continue
        reads = [node for expr in _expressions(skill) for node in walk(expr) if isinstance(node, ir.State) and node.quantity == "robot_action"]
        if reads:
            first = min(reads, key=lambda node: node.span.start if node.span else 0)
            diagnostics.append(codes.COMPOSITE_ACTION.at(
                first.span, f"`{skill.name}` is level {skill.level}: its action is a child index, not the joint targets read here",
                help="move terms on the robot's action into the level-0 skills",
            ))
    return diagnostics


def _expressions(skill: ir.Skill):
    for term in skill.terms:
        yield term.value
        if term.when is not None:
            yield term.when
    for predicate in ([skill.success] if skill.success else []) + list(skill.failures):
        yield predicate.expr


# ---------------------------------------------------------------- initiation


def _invalid_inits(skills: dict[str, ir.Skill], decls: dict[str, ast.SkillDecl]) -> list[Diagnostic]:
    diagnostics = []
    for skill in skills.values():
        after = skill.init.after
        if after is None:
            continue
        span = _statement(decls[skill.name], ast.Init).after.span
        if after == skill.name:
            diagnostics.append(codes.INIT_INVALID.at(span, f"`{skill.name}` cannot start after itself", help="name the skill that runs just before it"))
        elif skills[after].level != skill.level:
            diagnostics.append(codes.INIT_INVALID.at(
                span, f"`{skill.name}` is level {skill.level} but `{after}` is level {skills[after].level}",
                labels=(Label(span=decls[after].level.span, message=f"`{after}` is declared level {skills[after].level} here"),),
                help="a skill starts from the success states of the previous skill of its own level",
            ))
    return diagnostics


def execution_sequences(program: ir.Program) -> dict[int, list[str]]:
    """The skills of each level in the order they run: depth first from the task roots."""
    skills = {skill.name: skill for skill in program.skills}
    top = max((skill.level for skill in program.skills), default=0)
    sequences: dict[int, list[str]] = {}
    stack = [name for name in reversed(program.roots) if skills[name].level == top]
    while stack:
        skill = skills[stack.pop()]
        sequences.setdefault(skill.level, []).append(skill.name)
        stack.extend(reversed(skill.children))
    return sequences


def _init_order(program: ir.Program, skills: dict[str, ir.Skill], decls: dict[str, ast.SkillDecl]) -> list[Diagnostic]:
    diagnostics = []
    for level, sequence in execution_sequences(program).items():
        for index, name in enumerate(sequence):
            expected = sequence[index - 1] if index else None
            statement = next((stmt for stmt in decls[name].body if isinstance(stmt, ast.Init)), None)
            if statement is None:
                if expected is not None:
                    diagnostics.append(_implicit_keyframe_start(decls[name], expected, level, decls))
                continue
            after = skills[name].init.after
            if after is None or after == expected:
                continue
            if expected is None:
                diagnostics.append(codes.INIT_ORDER.at(
                    statement.after.span, f"`{name}` is the first level-{level} skill to run, yet starts after `{after}`",
                    help="the first skill of a level starts from the robot's keyframe: write `init default;`",
                    fix=_unsafe_replacement("start from the keyframe", statement.span, "init default;"),
                ))
                continue
            diagnostics.append(codes.INIT_ORDER.at(
                statement.after.span, f"`{name}` runs right after `{expected}`, not after `{after}`",
                labels=(Label(span=decls[expected].name.span, message=f"`{expected}` is the level-{level} skill before `{name}`"),),
                help=f"write `init after {expected};`",
                fix=_unsafe_replacement(f"start after `{expected}`", statement.after.span, expected),
            ))
    return diagnostics


def _implicit_keyframe_start(decl: ast.SkillDecl, expected: str, level: int, decls: dict[str, ast.SkillDecl]) -> Diagnostic:
    """A skill without `init` that runs after another: it would train from the keyframe."""
    text = f"init after {expected};"
    first = decl.body[0] if decl.body else None
    fix = None
    if first is not None:
        layout = f"\n{' ' * (first.span.column - 1)}" if first.span.line > decl.name.span.line else " "
        at = first.span.model_copy(update={"end": first.span.start, "end_line": first.span.line, "end_column": first.span.column})
        fix = Fix(message=f"start after `{expected}`", edits=(Edit(span=at, replacement=text + layout),), applicability=Applicability.SAFE)
    return codes.INIT_ORDER.at(
        decl.name.span, f"`{decl.name.name}` runs right after `{expected}` but has no `init`, so it trains from the robot's keyframe",
        labels=(Label(span=decls[expected].name.span, message=f"`{expected}` is the level-{level} skill before it"),),
        help=f"add `{text}` (or `init default;` if the keyframe start is meant)",
        fix=fix,
    )


# ---------------------------------------------------------------- syntax helpers


def _unsafe_replacement(message: str, span: Span, text: str) -> Fix:
    """A fix that changes meaning (a level, a start state): offered, never applied unasked."""
    return Fix(message=message, edits=(Edit(span=span, replacement=text),), applicability=Applicability.UNSAFE)


def _statement(decl: ast.SkillDecl, kind: type):
    return next(stmt for stmt in decl.body if isinstance(stmt, kind))


def _children_idents(decl: ast.SkillDecl) -> tuple[ast.Ident, ...]:
    statement = next((stmt for stmt in decl.body if isinstance(stmt, ast.Children)), None)
    return statement.names if statement else ()


def _child_ident(decl: ast.SkillDecl, child: str) -> ast.Ident:
    return next(ident for ident in _children_idents(decl) if ident.name == child)
