"""The predicate analysis: success and failure conditions that cannot work as meant (GH4xx).

Dwell checks need only the IR; the others judge predicates over the reachable state box
(`analysis.statebox`) with interval logic, box contraction and states sampled inside a
predicate's region: unreachable successes, successes or failures already true at the start,
successes overlapping a failure, successes that accept a fallen robot or ignore the lateral
offset to a narrow target, and parents not done when their last child is. The codes and their
documentation are in `predicate_codes.py`.
"""

from __future__ import annotations

from functools import cached_property

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.contract import contract
from genhrl_dsl.check.analysis.coupling import physical
from genhrl_dsl.check.analysis.evaluate import States, evaluate
from genhrl_dsl.check.analysis.interval import Truth
from genhrl_dsl.check.analysis.provenance import object_reads, object_references
from genhrl_dsl.check.analysis.region import extended, physical_states, states_where
from genhrl_dsl.check.analysis.sampling import start_state
from genhrl_dsl.check.analysis.statebox import StateSpace, space_for
from genhrl_dsl.check.analysis.variables import ROBOT_POSITIONS, VELOCITY_QUANTITIES, reads, reads_all
from genhrl_dsl.check.passes import predicate_codes as codes
from genhrl_dsl.check.passes.reporting import describe_state, fmt, label, structure
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.check.types import BOOL
from genhrl_dsl.diagnostics import Diagnostic
from genhrl_dsl.syntax import ast

MIN_PRIMITIVE_DWELL = 0.5
"""Seconds a primitive skill's success on the robot's own state must hold, at least."""
START_SAMPLES = 8
"""States sampled where the previous skill succeeds, to judge a skill started after it."""
NARROW_OBJECT = 2.0
"""Objects narrower than this in y (m) need a lateral condition to be approached."""


def run(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    space = space_for(program, context.binding, context.tables)
    diagnostics: list[Diagnostic] = []
    for skill in program.skills:
        decl = context.skill_decls.get(skill.name)
        diagnostics += _dwells(skill, decl)
        if space is not None:
            diagnostics += _SkillPredicates(program, skill, space, decl).check()
    return diagnostics


# ---------------------------------------------------------------- dwells (IR only)


def _statement(decl: ast.SkillDecl | None, kind: type):
    return next((s for s in decl.body if isinstance(s, kind)), None) if decl else None


def _dwells(skill: ir.Skill, decl: ast.SkillDecl | None) -> list[Diagnostic]:
    diagnostics = []
    success = skill.success
    written = _statement(decl, ast.Success)
    dwell_span = written.dwell.span if written is not None and written.dwell is not None else None
    if success is not None and success.dwell_steps and success.dwell_steps >= skill.timeout_steps:
        timeout = _statement(decl, ast.Timeout)
        diagnostics.append(codes.DWELL_EXCEEDS_TIMEOUT.at(
            dwell_span or success.span,
            f"the success of `{skill.name}` must hold for {fmt(success.dwell)} s, "
            f"but the skill times out after {fmt(skill.timeout)} s",
            labels=label(timeout.span, "the timeout") if timeout else (),
            help="shorten the dwell well below the timeout (or lengthen the timeout)",
        ))
    for predicate in ([success] if success else []) + list(skill.failures):
        if predicate.dwell_steps == 0:
            diagnostics += _transient(skill, predicate)
    if success is not None and skill.is_primitive and success.dwell < MIN_PRIMITIVE_DWELL - 1e-9:
        if any(var.is_robot for var in reads(success.expr)):
            held = f"holds for only {fmt(success.dwell)} s" if success.dwell else "has no `for` dwell"
            diagnostics.append(codes.SHORT_SUCCESS_DWELL.at(
                dwell_span or success.span,
                f"the success of primitive skill `{skill.name}` reads the robot's own state but {held}",
                help=f"require it for at least {MIN_PRIMITIVE_DWELL:g} s (e.g. `for 1 s`), "
                "so a stumble through the pose is not a success",
            ))
    return diagnostics


def _transient(skill: ir.Skill, predicate: ir.Predicate) -> list[Diagnostic]:
    what = "success" if predicate is skill.success else f"failure `{predicate.name}`"
    for node in walk(predicate.expr):
        if isinstance(node, ir.Compare) and any(v.quantity in VELOCITY_QUANTITIES for v in reads(node)):
            return [codes.TRANSIENT_VELOCITY.at(
                node.span or predicate.span,
                f"the {what} of `{skill.name}` thresholds a velocity without a dwell",
                labels=label(predicate.span, "this predicate has no `for` dwell"),
                help="velocities flicker from step to step: add a dwell, e.g. `for 0.2 s`",
            )]
    return []


# ---------------------------------------------------------------- over the state box


def _conjuncts(expr: ir.Expr) -> list[ir.Expr]:
    if isinstance(expr, ir.Binary) and expr.op == "and":
        return _conjuncts(expr.left) + _conjuncts(expr.right)
    return [expr]


def _both(a: ir.Expr, b: ir.Expr) -> ir.Expr:
    return ir.Binary.trusted(op="and", left=a, right=b, type=BOOL, span=a.span)


def _not(a: ir.Expr) -> ir.Expr:
    return ir.Unary.trusted(op="not", operand=a, type=BOOL, span=a.span)


class _SkillPredicates:
    def __init__(self, program: ir.Program, skill: ir.Skill, space: StateSpace, decl: ast.SkillDecl | None) -> None:
        self.program, self.skill, self.space, self.decl = program, skill, space, decl
        self.robot = program.robot.name

    def check(self) -> list[Diagnostic]:
        diagnostics = [d for f in self.skill.failures if (d := self.failure_at_start(f)) is not None]
        main = next((t for t in self.skill.terms if t.kind == "main"), None)
        if main is not None:
            diagnostics += self.lateral_main(main)
        success = self.skill.success
        if success is None:
            return diagnostics
        unreachable = self.unreachable(success)
        if unreachable is not None:
            return diagnostics + [unreachable]
        for check in (self.success_at_start, self.while_fallen, self.lateral_success, self.parent_not_done):
            found = check(success)
            if found is not None:
                diagnostics.append(found)
        return diagnostics + [d for f in self.skill.failures if (d := self.overlap(success, f)) is not None]

    # ------------------------------------------------------------ reachability and start

    def unreachable(self, success: ir.Predicate) -> Diagnostic | None:
        expr = success.expr
        if isinstance(expr, ir.Const) or not reads(expr):
            always = bool(expr.value) if isinstance(expr, ir.Const) else iv.truth(expr, {}) is Truth.TRUE
            return codes.UNREACHABLE_SUCCESS.at(
                success.span,
                f"the success of `{self.skill.name}` does not depend on the state: it is always {'true' if always else 'false'} "
                "(it reads only numbers and static scene geometry, which are constants)",
                help="compare a robot or free-object quantity, e.g. `g1.pelvis.pos.x > low_wall.back.x + 0.5 m`",
            )
        law = physical(self.space, expr)
        box = self.space.box(reads(law))
        if iv.truth(expr, box) is not Truth.FALSE and contract(box, law) is not None:
            return None
        labels = tuple(lab for c in _conjuncts(expr) if (lab := self._impossible(c, box)) is not None)
        return codes.UNREACHABLE_SUCCESS.at(
            success.span,
            f"no reachable state satisfies the success of `{self.skill.name}`: the skill can never succeed",
            labels=labels,
            help="compare with what the robot can reach (its keyframe height + a jump, the scene's objects)",
        )

    def _impossible(self, conjunct: ir.Expr, box):
        if iv.truth(conjunct, box) is not Truth.FALSE and contract(box, physical(self.space, conjunct)) is not None:
            return None
        message = "this can never hold"
        if isinstance(conjunct, ir.Const):
            message = "this is always false: it reads only numbers and static scene geometry"
        elif isinstance(conjunct, ir.Compare):
            left, right = iv.bounds(conjunct.left, box), iv.bounds(conjunct.right, box)
            message += (
                f": the left side ranges over [{fmt(left.lo)}, {fmt(left.hi)}], "
                f"the right over [{fmt(right.lo)}, {fmt(right.hi)}]"
            )
        found = label(conjunct.span, message)
        return found[0] if found else None

    @cached_property
    def references(self):
        return object_references(self.decl, self.space.objects) if self.decl else []

    @cached_property
    def previous(self) -> tuple[ir.Skill, States] | None:
        """The skill this one starts after and states sampled where it succeeds, if any are found."""
        after = self.skill.init.after if self.skill.init.kind == "after" else None
        previous = next((s for s in self.program.skills if s.name == after), None)
        if previous is None or previous.success is None:
            return None
        condition = previous.success.expr
        states = states_where(self.space.box(reads(condition)), condition, START_SAMPLES)
        return (previous, states) if states.count else None

    def _holds_at_start(self, expr: ir.Expr) -> str | None:
        """Where `expr` holds at every start state, in words; None when it does not.

        A default skill starts at the keyframe. A skill started after X starts where X succeeded:
        it is reported when neither the states sampled there nor a search for a state where X's
        success holds and `expr` does not find one that escapes `expr`.
        """
        variables = reads(expr)
        if self.skill.init.kind == "after":
            if self.previous is None:
                return None
            previous, states = self.previous
            if not all(evaluate(expr, extended(states, self.space, variables))):
                return None
            escape = _both(previous.success.expr, _not(expr))
            if states_where(self.space.box(reads(escape)), escape, 1).count:
                return None
            return f"wherever `{previous.name}` (which it starts after) succeeds"
        state = start_state(self.space, variables)
        if not evaluate(expr, state)[0]:
            return None
        return f"at the start state (the keyframe, where {describe_state(state.row(0), variables, self.robot)})"

    def success_at_start(self, success: ir.Predicate) -> Diagnostic | None:
        where = self._holds_at_start(success.expr)
        if where is None:
            return None
        return codes.SUCCESS_AT_START.at(
            success.span, f"the success of `{self.skill.name}` already holds {where}",
            help="require a change the skill must bring about (e.g. a position past its start)",
        )

    def failure_at_start(self, failure: ir.Predicate) -> Diagnostic | None:
        if not reads(failure.expr):
            return None
        where = self._holds_at_start(failure.expr)
        if where is None:
            return None
        return codes.FAILURE_AT_START.at(
            failure.span,
            f"failure `{failure.name}` of `{self.skill.name}` already holds {where}, so every episode ends at once",
            help="check the threshold against the start pose (the G1's pelvis starts at about 0.75 m)",
        )

    # ------------------------------------------------------------ overlaps

    def overlap(self, success: ir.Predicate, failure: ir.Predicate) -> Diagnostic | None:
        both = _both(success.expr, failure.expr)
        variables = reads(both)
        states = physical_states(self.space, both, 1)
        if states.count == 0:
            return None
        return codes.SUCCESS_AND_FAILURE.at(
            success.span,
            f"the success of `{self.skill.name}` and failure `{failure.name}` can hold at once, e.g. at "
            f"{describe_state(states.row(0), variables, self.robot)}; the failure wins, so these success states are lost",
            labels=label(failure.span, "this failure can hold at the same time"),
            help="exclude the failure's states from the success (e.g. `and g1.pelvis.pos.z > 0.6 m` against a fall)",
        )

    def while_fallen(self, success: ir.Predicate) -> Diagnostic | None:
        if not self.space.binding.can_fall or not self.skill.is_primitive:
            return None
        variables = reads_all([success.expr] + [f.expr for f in self.skill.failures])
        law = physical(self.space, success.expr)
        fallen = self.space.fallen_box(variables | reads(law))
        if iv.truth(success.expr, fallen) is Truth.FALSE or contract(fallen, law) is None:
            return None
        if any(iv.truth(f.expr, fallen) is Truth.TRUE for f in self.skill.failures):
            return None
        root = self.space.root_height().describe(self.robot)
        return codes.SUCCESS_WHILE_FALLEN.at(
            success.span,
            f"the success of `{self.skill.name}` can hold while the robot has fallen ({root} below "
            f"{fmt(self.space.binding.fall_height)} m): it has no lower bound on the pelvis height",
            help=f"add `and {root} > {fmt(self.space.binding.fall_height + 0.25)} m` "
            "(upright(...) alone allows sitting on the floor)",
        )

    def parent_not_done(self, success: ir.Predicate) -> Diagnostic | None:
        if not self.skill.children:
            return None
        last = next((s for s in self.program.skills if s.name == self.skill.children[-1]), None)
        if last is None or last.success is None:
            return None
        known = {structure(c) for c in _conjuncts(last.success.expr)}
        if all(structure(c) in known for c in _conjuncts(success.expr)):
            return None
        states = physical_states(self.space, _both(last.success.expr, _not(success.expr)), 1)
        if states.count == 0:
            return None
        variables = reads(success.expr) | reads(last.success.expr)
        return codes.PARENT_SUCCESS_NOT_REACHED.at(
            success.span,
            f"the success of `{self.skill.name}` can be false when its last child `{last.name}` succeeds, e.g. at "
            f"{describe_state(states.row(0), variables, self.robot)}",
            labels=label(last.success.span, "the last child's success"),
            help=f"make `{last.name}`'s success imply this one (or weaken this one to what `{last.name}` achieves)",
        )

    # ------------------------------------------------------------ lateral offset

    def _ignores_y(self, parts: list[ir.Expr]) -> bool:
        """Whether `parts` read no y at all: no robot y, no object y (a state or a folded constant)."""
        if any(v.index == 1 and v.quantity in ROBOT_POSITIONS for v in reads_all(parts)):
            return False
        return not any(axis == 1 for part in parts for _, axis in object_reads(part, self.references))

    def _narrow_target(self, expr: ir.Expr) -> str | None:
        """A narrow object (in y) whose x `expr` relates to a robot x coordinate."""
        if not any(v.index == 0 and v.quantity in ROBOT_POSITIONS for v in reads(expr)):
            return None
        for name, axis in sorted(object_reads(expr, self.references)):
            if axis == 0 and 2 * self.space.objects[name].half_extents[1] < NARROW_OBJECT:
                return name
        return None

    def _lateral_message(self, name: str) -> str:
        width = 2 * self.space.objects[name].half_extents[1]
        return f"`{name}`, which is only {fmt(width)} m wide in y"

    def lateral_success(self, success: ir.Predicate) -> Diagnostic | None:
        if not self._ignores_y([success.expr]):
            return None
        for node in walk(success.expr):
            if isinstance(node, ir.Compare) and (name := self._narrow_target(node)) is not None:
                return codes.MISSING_LATERAL.at(
                    success.span,
                    f"the success of `{self.skill.name}` places the robot along x relative to {self._lateral_message(name)}, "
                    "but never reads a y coordinate: it holds anywhere across the arena",
                    labels=label(node.span, "x only"),
                    help=f"add a lateral condition, e.g. `and abs({self.robot}.pelvis.pos.y - {name}.pos.y) < 0.3 m`",
                )
        return None

    def lateral_main(self, main: ir.Term) -> list[Diagnostic]:
        parts = [e for t in self.skill.terms for e in (t.value, t.when) if e is not None]
        name = self._narrow_target(main.value) if self._ignores_y(parts) else None
        if name is None:
            return []
        return [codes.MISSING_LATERAL.at(
            main.span,
            f"main term `{main.name}` places the robot along x relative to {self._lateral_message(name)}, "
            "but no term of the reward reads a y coordinate: it pays the same anywhere across the arena",
            help=f"add the lateral offset, e.g. a distance `dist_xy({self.robot}.pelvis, {name})` or a y term",
        )]
