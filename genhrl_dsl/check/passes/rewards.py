"""The reward analysis: the reward bugs the GenHRL paper's human verifier fixed by hand (GH3xx).

Each skill's terms are judged over the reachable state box (`analysis.statebox`), first with
sound interval bounds, then on a deterministic batch of sampled states when bounds cannot
decide: counting `main` terms, unbounded and constant terms, terms that dominate the main one,
constant `when` gates, heights maximised without a target, one-sided lateral terms and
redundant pairs. The codes and their documentation are in `reward_codes.py`.
"""

from __future__ import annotations

import math

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.evaluate import States
from genhrl_dsl.check.analysis.interval import Truth
from genhrl_dsl.check.analysis.region import states_where
from genhrl_dsl.check.analysis.sampling import sample
from genhrl_dsl.check.analysis.statebox import StateSpace, space_for
from genhrl_dsl.check.analysis.terms import (
    active_box, contribution_bounds, contributions, finite, shaped_bounds, shaped_values, term_reads,
)
from genhrl_dsl.check.analysis.variables import ROBOT_POSITIONS, Var, reads, reads_all
from genhrl_dsl.check.passes import reward_codes as codes
from genhrl_dsl.check.passes.reporting import fmt, label, span_of_var, unbounded_part
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.types import BOOL
from genhrl_dsl.diagnostics import Diagnostic
from genhrl_dsl.syntax import ast

SAMPLES = 64
"""States sampled per skill for constancy and redundancy."""
PROBES = 48
"""States sampled per probed variable for the height and lateral checks."""
SWEEPS = 16
SWEEP_POINTS = 16
"""The lateral check sweeps each y over this many points on each of SWEEPS sampled states."""
GATED_SAMPLES = 16
"""States sought where a gate holds, to tell whether the gated value is constant."""
HEIGHTS = ROBOT_POSITIONS | {"object_pos"}
"""Quantities whose z component is a height the height check probes."""
DOMINANCE_RATIO = 10.0
MONOTONE_SHARE = 0.1
"""Share of probes that must move one way (and none the other) to call a term monotone."""


def run(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    space = space_for(program, context.binding, context.tables)
    diagnostics: list[Diagnostic] = []
    for skill in program.skills:
        diagnostics += _main_terms(skill, context.skill_decls.get(skill.name))
        if space is not None and skill.terms:
            diagnostics += _SkillRewards(skill, space, program.robot.name).check()
    return diagnostics


def with_reward_ranges(program: ir.Program, context: ProgramContext) -> ir.Program:
    """`program` with each skill's `reward_range`: the sum of its terms' interval bounds."""
    space = space_for(program, context.binding, context.tables)
    if space is None:
        return program
    skills = []
    for skill in program.skills:
        bounds = [contribution_bounds(term, space.box(term_reads(term))) for term in skill.terms]
        low, high = sum(b.lo for b in bounds), sum(b.hi for b in bounds)
        reward_range = (low, high) if math.isfinite(low) and math.isfinite(high) else None
        skills.append(skill.model_copy(update={"reward_range": reward_range}))
    return program.model_copy(update={"skills": tuple(skills)})


def _main_terms(skill: ir.Skill, decl: ast.SkillDecl | None) -> list[Diagnostic]:
    mains = [t for t in skill.terms if t.kind == "main"]
    if len(mains) > 1:
        return [
            codes.SEVERAL_MAIN_TERMS.at(
                extra.span, f"skill `{skill.name}` has more than one `main` term",
                labels=label(mains[0].span, "the first `main` term"),
                help=f"keep one objective; make `{extra.name}` a `shape` term with a weight",
            )
            for extra in mains[1:]
        ]
    if mains:
        return []
    reward = next((s for s in decl.body if isinstance(s, ast.Reward)), None) if decl else None
    if skill.terms:
        return [codes.MISSING_MAIN_TERM.at(
            reward.span if reward else skill.span, f"skill `{skill.name}` has reward terms but no `main` term",
            help="mark the term that states the skill's objective as `main`",
        )]
    if skill.is_primitive and reward is None:
        return [codes.MISSING_MAIN_TERM.at(
            decl.name.span if decl else skill.span, f"primitive skill `{skill.name}` has no reward",
            help="add `reward { main ... ; }`: a primitive skill learns from its reward alone",
        )]
    return []


class _SkillRewards:
    """The term checks of one skill, sharing its box and one batch of sampled states."""

    def __init__(self, skill: ir.Skill, space: StateSpace, robot: str) -> None:
        self.skill, self.space, self.robot = skill, space, robot
        self.box = space.box(reads_all(e for t in skill.terms for e in (t.value, t.when)))
        self.samples = sample(self.box, SAMPLES)
        self.shaped: dict[str, list[float]] = {}

    def sampled_values(self, term: ir.Term) -> list[float]:
        """The term's shaped values on the skill's sampled states (computed once)."""
        if term.name not in self.shaped:
            self.shaped[term.name] = shaped_values(term, self.samples)
        return self.shaped[term.name]

    def check(self) -> list[Diagnostic]:
        diagnostics: list[Diagnostic] = []
        for term in self.skill.terms:
            diagnostics += self.term(term)
        return diagnostics + self.dominance() + self.redundancy()

    def term(self, term: ir.Term) -> list[Diagnostic]:
        box = self.space.box(term_reads(term))
        gate, acts = self.gate(term, box)
        if not acts:
            return [gate]
        found = [gate] if gate is not None else []
        bound = contribution_bounds(term, box)
        if not bound.bounded:
            return found + [self.unbounded(term, box, bound)]
        constant = self.constant(term, box)
        if constant is not None:
            return found + [constant]
        if term.kind != "penalty":
            region = active_box(term, box) or box
            found += self.height(term, region) + self.lateral(term, region)
        return found

    # ------------------------------------------------------------ gates, bounds, constancy

    def gate(self, term: ir.Term, box) -> tuple[Diagnostic | None, bool]:
        """A GH306 diagnostic for a constant gate (or None), and whether the term can act."""
        if term.when is None:
            return None, True
        value = iv.truth(term.when, box)
        how = "by interval bounds over every reachable state"
        if value is Truth.UNKNOWN:
            holds = states_where(box, term.when, 1).count > 0
            fails = states_where(box, ir.Unary.trusted(op="not", operand=term.when, type=BOOL), 1).count > 0
            if holds and fails:
                return None, True
            value = Truth.of(holds)
            how = "no reachable state where it " + ("fails" if holds else "holds") + " was found (narrowed box, sampled)"
        if value is Truth.TRUE:
            return codes.CONSTANT_GATE.at(
                term.when.span, f"the `when` gate of term `{term.name}` always holds ({how})",
                labels=label(term.span, "in this term"),
                help="remove the `when` clause: it is an unnecessary activation condition",
            ), True
        return codes.CONSTANT_GATE.at(
            term.when.span, f"the `when` gate of term `{term.name}` never holds ({how}), so the term never acts",
            labels=label(term.span, "in this term"),
            help="fix the gate's threshold, or remove the term",
        ), False

    def unbounded(self, term: ir.Term, box, bound: iv.Interval) -> Diagnostic:
        region = active_box(term, box) or box
        culprit = unbounded_part(term.value, region)
        labels = label(culprit[0].span, culprit[1]) if culprit is not None else ()
        return codes.UNBOUNDED_TERM.at(
            term.span,
            f"term `{term.name}` is unbounded over the reachable states: it ranges over [{fmt(bound.lo)}, {fmt(bound.hi)}]",
            labels=labels,
            help="add `clip [lo, hi]`, or bound it with `exp(-...)` or `tanh(...)`",
        )

    def constant(self, term: ir.Term, box) -> Diagnostic | None:
        gated = term.when is not None and iv.truth(term.when, box) is not Truth.TRUE
        region = active_box(term, box) if gated else box
        if region is None:
            return None
        bound = shaped_bounds(term, region)
        if bound.lo == bound.hi:
            value, how = bound.lo, "by interval bounds over every reachable state"
        else:
            states = states_where(region, term.when, GATED_SAMPLES) if gated else self.samples
            values = shaped_values(term, states) if gated else self.sampled_values(term)
            if states.count < 2 or not finite(values) or max(values) != min(values) or self.varies(term, values[0]):
                return None
            value, how = values[0], f"on all {states.count} sampled states, and no state found where it differs"
        if gated and value != 0.0:
            return None
        where = " wherever its gate holds" if gated else ""
        return codes.CONSTANT_TERM.at(
            term.span, f"term `{term.name}` is always {fmt(value)}{where} ({how}): it cannot depend on the state",
            help="check what it reads and its `clip`; a constant adds no learning signal",
        )

    def varies(self, term: ir.Term, seen: float) -> bool:
        """Whether some reachable state (where the gate holds) gives a shaped value other than `seen`."""
        raw = seen * term.scale
        margin = 1e-6 * max(1.0, abs(raw))
        for op, threshold in (("lt", raw - margin), ("gt", raw + margin)):
            differs: ir.Expr = ir.Compare.trusted(
                op=op, left=term.value, right=ir.Const.trusted(value=threshold, type=term.value.type), type=BOOL,
            )
            if term.when is not None:
                differs = ir.Binary.trusted(op="and", left=term.when, right=differs, type=BOOL)
            if not _clipped_to(term, seen, op) and states_where(self.space.box(reads(differs)), differs, 1).count:
                return True
        return False

    # ------------------------------------------------------------ probes on sampled states

    def probes(self, region) -> States:
        return sample(region, PROBES, seed=1)

    def height(self, term: ir.Term, region) -> list[Diagnostic]:
        heights = [v for v in sorted(term_reads(term), key=Var.order) if v.index == 2 and v.quantity in HEIGHTS]
        for var in heights:
            reach = self.space.bound(var)
            top, below = reach.hi, reach.hi - max(0.1 * reach.width, 0.05)
            states = self.probes(region)
            rises, falls = _moves(term, states, var, [below] * states.count, [top] * states.count)
            if rises >= max(2, MONOTONE_SHARE * states.count) and falls == 0:
                name = var.describe(self.robot)
                return [codes.HEIGHT_WITHOUT_TARGET.at(
                    term.span,
                    f"term `{term.name}` keeps growing with {name} up to the top of its reachable range "
                    f"({fmt(top)} m): it is maximised by getting as high as possible",
                    labels=label(span_of_var(term.value, var), f"{name} has no target height here"),
                    help=f"reward a target height, e.g. `-abs({name} - <target>)`, or `clip` the term",
                )]
        return []

    def lateral(self, term: ir.Term, region) -> list[Diagnostic]:
        sideways = [v for v in sorted(term_reads(term), key=Var.order) if v.index == 1 and v.quantity in ROBOT_POSITIONS]
        for var in sideways:
            rises, falls = _sweep(term, sample(region, SWEEPS, seed=2), var, self.space.bound(var))
            if (rises >= 2 and falls == 0) or (falls >= 2 and rises == 0):
                name = var.describe(self.robot)
                side = "+y" if rises else "-y"
                return [codes.ONE_SIDED_LATERAL.at(
                    term.span,
                    f"term `{term.name}` only ever {'rises' if rises else 'falls'} with {name} across the arena "
                    f"(on {max(rises, falls)} of {SWEEPS} sampled states, never the other way): "
                    f"it pushes the robot toward {side} without an optimum",
                    labels=label(span_of_var(term.value, var), "a signed lateral offset"),
                    help=f"give it a lateral target: `-abs({name} - <target y>)` (`abs`, not a signed offset or `min`)",
                )]
        return []

    # ------------------------------------------------------------ term against term

    def dominance(self) -> list[Diagnostic]:
        mains = [t for t in self.skill.terms if t.kind == "main"]
        if len(mains) != 1:
            return []
        main = mains[0]
        reach = contribution_bounds(main, self.space.box(term_reads(main))).magnitude
        if not 0 < reach < math.inf:
            return []
        diagnostics = []
        for term in self.skill.terms:
            if term is main:
                continue
            size = contribution_bounds(term, self.space.box(term_reads(term))).magnitude
            if size < math.inf and size > DOMINANCE_RATIO * reach:
                weight = term.weight * reach / size
                diagnostics.append(codes.DOMINATING_TERM.at(
                    term.span,
                    f"{term.kind} term `{term.name}` can contribute {fmt(size)} per second, "
                    f"{fmt(size / reach)}x the main term's largest {fmt(reach)}",
                    labels=label(main.span, "the main term"),
                    help=f"lower its weight to about {fmt(weight)} or tighten its `clip`, so it cannot outweigh the objective",
                ))
        return diagnostics

    def redundancy(self) -> list[Diagnostic]:
        signals = []
        for term in self.skill.terms:
            values = self.sampled_values(term)
            if finite(values) and max(values) != min(values):
                signals.append((term, _standardised(values)))
        diagnostics = []
        for position, (term, values) in enumerate(signals):
            for earlier, reference in signals[:position]:
                correlation = sum(a * b for a, b in zip(values, reference))
                if abs(correlation) > 1 - 1e-9:
                    relation = "the same signal as" if correlation > 0 else "the opposite of"
                    diagnostics.append(codes.REDUNDANT_TERMS.at(
                        term.span,
                        f"term `{term.name}` is {relation} `{earlier.name}` (an affine function of it on all "
                        f"{self.samples.count} sampled states): together they double-count one objective",
                        labels=label(earlier.span, "the term it repeats"),
                        help=f"remove `{term.name}` and fold its weight into `{earlier.name}`",
                    ))
                    break
        return diagnostics


def _clipped_to(term: ir.Term, seen: float, op: str) -> bool:
    """Whether moving the raw value past `seen` (down for "lt", up for "gt") leaves it clipped."""
    if term.clip is None:
        return False
    return seen <= term.clip[0] if op == "lt" else seen >= term.clip[1]


def _moves(term: ir.Term, states: States, var: Var, low: list[float], high: list[float]) -> tuple[int, int]:
    """How many states see the term rise, and how many fall, when `var` goes from low to high."""
    before = contributions(term, states.replace(var, low))
    after = contributions(term, states.replace(var, high))
    rises = falls = 0
    for a, b in zip(before, after):
        tolerance = 1e-9 * max(1.0, abs(a), abs(b))
        rises += b > a + tolerance
        falls += b < a - tolerance
    return rises, falls


def _sweep(term: ir.Term, states: States, var: Var, reach: iv.Interval) -> tuple[int, int]:
    """On how many states the term rises (and falls) somewhere as `var` sweeps its whole range."""
    steps = [reach.lo + reach.width * k / (SWEEP_POINTS - 1) for k in range(SWEEP_POINTS)]
    rows = States(
        states.count * SWEEP_POINTS,
        {v: [x for x in column for _ in steps] for v, column in states.columns.items() if v != var},
    ).replace(var, steps * states.count)
    values = contributions(term, rows)
    rises = falls = 0
    for start in range(0, len(values), SWEEP_POINTS):
        row = values[start:start + SWEEP_POINTS]
        moves = [(b - a, 1e-9 * max(1.0, abs(a), abs(b))) for a, b in zip(row, row[1:])]
        rises += any(d > tolerance for d, tolerance in moves)
        falls += any(d < -tolerance for d, tolerance in moves)
    return rises, falls


def _standardised(values: list[float]) -> list[float]:
    mean = sum(values) / len(values)
    centred = [v - mean for v in values]
    norm = math.sqrt(sum(c * c for c in centred)) or 1.0
    return [c / norm for c in centred]
