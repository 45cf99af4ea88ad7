"""Sample states inside a predicate's region: contraction, uniform draws, then guided dives.

Uniform draws from the contracted box find most regions (more draws follow when the first ones
find some, but too few), though not thin relational ones such as `dist(g1.pelvis, ball) < 0.3 m`
over a 12 m arena, where both positions range over the arena and contraction alone cannot
narrow either. When no draw lands in the region, a few dives run: a dive fixes the variables
one at a time to a random value of their current interval and propagates the choice to the
rest, and after each step draws a few states from what is left of the box, stopping once some
land in the region (they then share the variables fixed so far). Every state returned satisfies
the predicate concretely; an empty result is no proof that the region is empty (`contract`
returning None is).
"""

from __future__ import annotations

import random

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.contract import Propagator
from genhrl_dsl.check.analysis.coupling import physical
from genhrl_dsl.check.analysis.evaluate import States, evaluate
from genhrl_dsl.check.analysis.interval import Box, Interval
from genhrl_dsl.check.analysis.sampling import SEED, sample
from genhrl_dsl.check.analysis.statebox import StateSpace
from genhrl_dsl.check.analysis.variables import Var, reads
from genhrl_dsl.check.traversal import operands

FIRST_DRAWS = 8
"""Uniform draws tried first (enough when the region fills most of its contracted box)."""
DRAWS = 56
"""Uniform draws that follow when the first ones found fewer states than asked for."""
MORE_DRAWS = 192
"""Further uniform draws when the ones before found some states, but fewer than asked for."""
DIVES = 4
"""Guided dives tried at most when no uniform draw landed in the region."""
DIVE_DRAWS = 8
"""Uniform draws from what is left of the box after each step of a dive."""


MEMO_SIZE = 1024
"""Answers `states_where` keeps; beyond this the memo starts afresh."""
_answers: dict[tuple, States] = {}


def states_where(box: Box, predicate: ir.Expr, count: int, seed: int = SEED) -> States:
    """Up to `count` states of `box` where `predicate` holds (fewer if they are hard to find).

    `box` must bound every variable the predicate reads (and may bound more). Memoised on the
    predicate's structure (spans aside) and the box: the passes ask the same question about equal
    predicates, such as a success several skills start after or a fall every skill guards
    against, and the answer depends on nothing else. Callers must not modify what it returns.
    """
    key = (shape(predicate), tuple(box.items()), count, seed)
    found = _answers.get(key)
    if found is None:
        if len(_answers) >= MEMO_SIZE:
            _answers.clear()
        found = _answers[key] = _search(box, predicate, count, seed)
    return found


def shape(node: ir.Expr) -> tuple:
    """A key equal for expressions that evaluate alike everywhere: spans and dimensions aside."""
    kind = type(node)
    if kind is ir.Const:
        own: tuple = (repr(node.value),)
    elif kind is ir.State:
        own = (node.quantity, node.target)
    elif kind is ir.Contact:
        own = (node.robot_body, node.other)
    elif kind is ir.Component:
        own = (node.index,)
    elif kind is ir.MakeVector:
        own = ()
    else:
        own = (node.op,)
    return (kind.__name__, node.type.kind, node.type.size, own, tuple(shape(child) for child in operands(node)))


def _search(box: Box, predicate: ir.Expr, count: int, seed: int) -> States:
    propagator = Propagator(predicate)
    region = propagator.narrow(box)
    if region is None:
        return States(0, {var: [] for var in box})
    found = _draw(region, predicate, FIRST_DRAWS, seed)
    if found.count < count:
        found = _merge(found, _draw(region, predicate, DRAWS, seed + 1))
    if 0 < found.count < count:
        found = _merge(found, _draw(region, predicate, MORE_DRAWS, seed + 2))
    if found.count == 0:
        return _dives(region, predicate, propagator, count, seed)
    return found


def _draw(region: dict[Var, Interval], predicate: ir.Expr, count: int, seed: int) -> States:
    drawn = sample(region, count, seed)
    return drawn.select(evaluate(predicate, drawn))


def physical_states(space: StateSpace, predicate: ir.Expr, count: int, seed: int = SEED) -> States:
    """Up to `count` reachable states where `predicate` holds and so do the physical couplings
    of what it reads (`coupling.physical`)."""
    law = physical(space, predicate)
    return states_where(space.box(reads(law)), law, count, seed)


def extended(states: States, space: StateSpace, variables, seed: int = SEED) -> States:
    """`states` with the variables they lack drawn uniformly from the reachable box: right for
    variables that the predicate the states were sampled for does not read (they are free)."""
    missing = [var for var in variables if var not in states.columns]
    if not missing:
        return states
    extra = sample(space.box(missing), states.count, seed)
    return States(states.count, {**states.columns, **extra.columns})


def _dives(region: dict[Var, Interval], predicate: ir.Expr, propagator: Propagator, wanted: int, seed: int) -> States:
    rng = random.Random(seed + 3)
    found = States(0, {var: [] for var in region})
    for attempt in range(DIVES):
        if found.count >= wanted:
            break
        found = _merge(found, _dive(region, predicate, propagator, rng, seed + 4 + attempt))
    return found


def _dive(region: dict[Var, Interval], predicate: ir.Expr, propagator: Propagator, rng: random.Random, seed: int) -> States:
    """Fix variables one at a time, propagating each choice, until draws from what is left of
    the box land in the region (or every variable is fixed)."""
    current: dict[Var, Interval] | None = dict(region)
    order = sorted(region, key=Var.order)
    rng.shuffle(order)
    for step, var in enumerate(order):
        interval = current[var]
        if var.quantity == "contact":
            value = float(rng.random() < 0.5) if interval.lo < 0.5 <= interval.hi else float(interval.lo >= 0.5)
        else:
            value = interval.lo + (interval.hi - interval.lo) * rng.random()
        current[var] = Interval(value, value)
        current = propagator.narrow(current, changed=(var,))
        if current is None:
            break
        found = _draw(current, predicate, DIVE_DRAWS, seed + step)
        if found.count:
            return found
    return States(0, {var: [] for var in region})


def _merge(first: States, second: States) -> States:
    if second.count == 0:
        return first
    columns = {var: first.columns[var] + second.columns.get(var, []) for var in first.columns}
    return States(first.count + second.count, columns)
