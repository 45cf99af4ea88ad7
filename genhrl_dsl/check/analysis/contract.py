"""Contraction of a box by a predicate (HC4-revise), to sample inside a predicate's region.

`contract(box, predicate)` returns a sub-box that still contains every state of `box` where the
predicate holds (or, with `holds=False`, where it fails), or None when there is provably no
such state. Each comparison is propagated forward (interval bounds of both sides) and backward:
each invertible node narrows its operands (`+ - *` by a non-zero interval, `/`, `abs`, `sq`,
`sqrt`, `exp`, `tanh`, `min`/`max`/`clip`, `tilt`, and the norms and distances, which bound each
component by what the squares of the others leave). `and` constrains both sides, `or` takes the
hull of its feasible branches, `not` flips the polarity. A `Propagator` splits the predicate
into its top-level conjuncts and revises, until nothing changes, only those that read a
variable that has just narrowed (AC-3 over HC4-revise), so re-contracting after fixing one
variable is cheap. Strict and non-strict comparisons narrow alike (a revision checks
strictness: `x > c` fails once x is narrowed to the point c), and a target is widened by a
rounding margin where the narrowed node is already a point (the result stays an
over-approximation). An interval whose bounds cross stands for the empty set.
"""

from __future__ import annotations

import math
from collections import defaultdict, deque

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.interval import INF, Box, Interval, Truth
from genhrl_dsl.check.analysis.variables import Var, contact_var, reads, state_vars

REVISIONS_PER_CONJUNCT = 8
"""Bound on revisions in one propagation (a slow, converging chain stops there: still sound)."""
ROUNDING = 1e-9
"""Relative margin added to the narrowing target of a point (outward rounding, done coarsely)."""
TANH_EDGE = 1e-9
SIGNIFICANT = 0.1
"""Narrowings that remove less than this share of an interval are not propagated further."""

_NEGATED = {"lt": "ge", "le": "gt", "gt": "le", "ge": "lt", "eq": "ne", "ne": "eq"}


def contract(box: Box, predicate: ir.Expr, holds: bool = True) -> dict[Var, Interval] | None:
    return Propagator(predicate, holds).narrow(box)


class Propagator:
    """Contraction by one predicate, reusable across boxes (the module docstring's AC-3)."""

    def __init__(self, predicate: ir.Expr, holds: bool = True) -> None:
        self.conjuncts = _conjuncts(predicate, holds)
        self.reads = [reads(node) for node, _ in self.conjuncts]
        self.watchers: dict[Var, list[int]] = defaultdict(list)
        for position, variables in enumerate(self.reads):
            for var in variables:
                self.watchers[var].append(position)

    def narrow(self, box: Box, changed=None) -> dict[Var, Interval] | None:
        """The contracted box; `changed` limits the first revisions to conjuncts reading those."""
        narrowed = dict(box)
        if changed is None:
            pending = deque(range(len(self.conjuncts)))
        else:
            pending = deque(sorted({p for var in changed for p in self.watchers.get(var, ())}))
        queued = set(pending)
        budget = REVISIONS_PER_CONJUNCT * len(self.conjuncts)
        while pending and budget > 0:
            budget -= 1
            position = pending.popleft()
            queued.discard(position)
            before = {var: narrowed.get(var) for var in self.reads[position]}
            node, holds = self.conjuncts[position]
            if not _constrain(node, holds, narrowed):
                return None
            for var, interval in before.items():
                if _shrank(interval, narrowed.get(var)):
                    for other in self.watchers[var]:
                        if other != position and other not in queued:
                            pending.append(other)
                            queued.add(other)
        return narrowed


def _widened(target: Interval) -> Interval:
    """`target` grown by a rounding margin, for a node whose value is a point (a dive fixes
    variables): float rounding of the backward arithmetic must not make that point infeasible."""
    return Interval(target.lo - ROUNDING * (1 + abs(target.lo)), target.hi + ROUNDING * (1 + abs(target.hi)))


def _shrank(before: Interval | None, after: Interval | None) -> bool:
    """Whether a narrowing is worth propagating: new, or losing at least `SIGNIFICANT` of the width."""
    if before is None or after is None:
        return before is not after
    if after == before:
        return False
    width = before.hi - before.lo
    return not width < INF or after.hi - after.lo <= (1 - SIGNIFICANT) * width


def _conjuncts(node: ir.Expr, holds: bool) -> list[tuple[ir.Expr, bool]]:
    """The parts that must all hold, each with its polarity (`not` and De Morgan pushed in)."""
    if isinstance(node, ir.Unary) and node.op == "not":
        return _conjuncts(node.operand, not holds)
    if isinstance(node, ir.Binary) and node.op in ("and", "or") and (node.op == "and") == holds:
        return _conjuncts(node.left, holds) + _conjuncts(node.right, holds)
    return [(node, holds)]


def _constrain(node: ir.Expr, holds: bool, box: dict[Var, Interval]) -> bool:
    if isinstance(node, ir.Const):
        return bool(node.value) == holds
    if isinstance(node, ir.Unary):
        return _constrain(node.operand, not holds, box)
    if isinstance(node, ir.Contact):
        var = contact_var(node)
        current = box.get(var, Interval(0.0, 1.0))
        wanted = Interval(1.0, 1.0) if holds else Interval(0.0, 0.0)
        narrowed = current.intersect(wanted)
        if narrowed is None:
            return False
        box[var] = narrowed
        return True
    if isinstance(node, ir.Binary):
        conjunctive = (node.op == "and") == holds
        if conjunctive:
            return _constrain(node.left, holds, box) and _constrain(node.right, holds, box)
        return _either(node.left, node.right, holds, box)
    if isinstance(node, ir.Compare):
        return _compare(node.op if holds else _NEGATED[node.op], node.left, node.right, box)
    return iv.truth(node, box) is not Truth.of(not holds)


def _either(left: ir.Expr, right: ir.Expr, holds: bool, box: dict[Var, Interval]) -> bool:
    """One of two sides must have polarity `holds`: narrow to the hull of the feasible ones."""
    truths = [iv.truth(side, box) for side in (left, right)]
    if Truth.of(holds) in truths:
        return True
    viable = [side for side, value in zip((left, right), truths) if value is not Truth.of(not holds)]
    if len(viable) < 2:
        return bool(viable) and _constrain(viable[0], holds, box)
    branches = []
    for side in viable:
        branch = dict(box)
        if _constrain(side, holds, branch):
            branches.append(branch)
    if not branches:
        return False
    for var in box:
        box[var] = branches[0][var]
        for branch in branches[1:]:
            box[var] = box[var].hull(branch[var])
    return True


def _compare(op: str, left: ir.Expr, right: ir.Expr, box: dict[Var, Interval]) -> bool:
    a, b = iv.bounds(left, box), iv.bounds(right, box)
    if iv.compare(op, a, b) is Truth.FALSE:
        return False
    if op in ("gt", "ge"):
        left, right, a, b = right, left, b, a
    if op in ("lt", "le", "gt", "ge"):
        return _narrow(left, Interval(-INF, b.hi), box, value=a) and _narrow(right, Interval(a.lo, INF), box)
    if op == "eq":
        common = a.intersect(b)
        return common is not None and _narrow(left, common, box, value=a) and _narrow(right, common, box)
    return True


def _value(node: ir.Expr, box: Box, index: int | None) -> Interval:
    value = iv.bounds(node, box)
    return value[index] if isinstance(value, tuple) else value


def _child_index(child: ir.Expr, index: int | None) -> int | None:
    return index if child.type.kind == "vector" else None


def _narrow(
    node: ir.Expr, target: Interval, box: dict[Var, Interval], index: int | None = None, value: Interval | None = None,
) -> bool:
    """Narrow the box so that `node` (its component `index`, for a vector) may lie in `target`.

    `value` is the node's current bound when the caller has just computed it over this same
    box (forward bounds are the costly half of a revision; recomputing it would give the same)."""
    if value is None:
        value = _value(node, box, index)
    new = value.intersect(_widened(target) if value.lo == value.hi else target)
    if new is None:
        return False
    if isinstance(node, ir.State):
        box[state_vars(node)[index or 0]] = new
        return True
    if isinstance(node, ir.Component):
        return _narrow(node.operand, new, box, node.index, value)
    if isinstance(node, ir.MakeVector):
        return index is None or _narrow(node.elements[index], new, box)
    if isinstance(node, ir.Unary):
        return _narrow(node.operand, iv.neg(new), box, index)
    if isinstance(node, ir.Binary):
        return _narrow_binary(node, new, box, index)
    if isinstance(node, ir.Call):
        return _narrow_call(node, new, box, index)
    return True


def _narrow_binary(node: ir.Binary, new: Interval, box: dict[Var, Interval], index: int | None) -> bool:
    li, ri = _child_index(node.left, index), _child_index(node.right, index)
    left, right = _value(node.left, box, li), _value(node.right, box, ri)
    if node.op == "add":
        return _narrow(node.left, iv.sub(new, right), box, li, left) and _narrow(node.right, iv.sub(new, left), box, ri)
    if node.op == "sub":
        return _narrow(node.left, iv.add(new, right), box, li, left) and _narrow(node.right, iv.sub(left, new), box, ri)
    if node.op == "mul":
        ok = right.contains(0.0) or _narrow(node.left, iv.div(new, right), box, li, left)
        return ok and (left.contains(0.0) or _narrow(node.right, iv.div(new, left), box, ri))
    if node.op == "div" and not right.contains(0.0):
        return _narrow(node.left, iv.mul(new, right), box, li, left)
    return True


def _narrow_call(node: ir.Call, new: Interval, box: dict[Var, Interval], index: int | None) -> bool:
    op, args = node.op, node.args
    if op == "abs":
        operand = _value(args[0], box, index)
        return _narrow(args[0], _abs_preimage(new, operand), box, index, operand)
    if op in ("sq", "sqrt", "exp", "tanh"):
        return _narrow(args[0], _preimage(op, new), box)
    if op == "min":
        return all(_narrow(arg, Interval(new.lo, INF), box) for arg in args)
    if op == "max":
        return all(_narrow(arg, Interval(-INF, new.hi), box) for arg in args)
    if op == "clip":
        low, high = _widened(_value(args[1], box, None)), _widened(_value(args[2], box, None))
        lower = new.lo if new.lo > low.hi else -INF
        upper = new.hi if new.hi < high.lo else INF
        return _narrow(args[0], Interval(lower, upper), box)
    if op == "tilt":
        return _narrow(args[0], Interval(math.cos(min(new.hi, math.pi)), math.cos(max(new.lo, 0.0))), box, 2)
    if op in ("norm", "norm_xy", "sum_sq", "dist", "dist_xy"):
        return _narrow_length(node, new, box)
    return True


def _narrow_length(node: ir.Call, new: Interval, box: dict[Var, Interval]) -> bool:
    """Backward rule of the norms and distances: each component's square is at most the squared
    bound less the smallest squares the other components can have."""
    op, args = node.op, node.args
    budget = new.hi if op == "sum_sq" else new.hi * new.hi
    if op == "sum_sq" and args[0].type.kind != "vector":
        reach = math.sqrt(max(budget, 0.0))
        return _narrow(args[0], Interval(-reach, reach), box)
    size = 2 if op in ("norm_xy", "dist_xy") else 3 if op == "dist" else args[0].type.size
    distance = op in ("dist", "dist_xy")
    for i in range(size):
        first = iv.bounds(args[0], box)
        second = iv.bounds(args[1], box) if distance else None
        differences = [_difference(first, second, j) for j in range(size)]
        others = sum(iv.square(d).lo for j, d in enumerate(differences) if j != i)
        reach = math.sqrt(max(budget - others, 0.0))
        if distance:
            a, b = _component_of(first, i), _component_of(second, i)
            window = Interval(-reach, reach)
            if not (_narrow(args[0], iv.add(b, window), box, i, a) and _narrow(args[1], iv.sub(a, window), box, i)):
                return False
        elif not _narrow(args[0], Interval(-reach, reach), box, i, _component_of(first, i)):
            return False
    return True


def _component_of(value, index: int) -> Interval:
    """Component `index` of a vector's bounds (a scalar's bounds are its own components)."""
    return value[index] if isinstance(value, tuple) else value


def _difference(first, second, index: int) -> Interval:
    """Component `index` of the vector whose length the call measures, from the bounds of its
    arguments over the current box (`second` is None for a norm)."""
    if second is None:
        return _component_of(first, index)
    return iv.sub(_component_of(first, index), _component_of(second, index))


def _abs_preimage(new: Interval, operand: Interval) -> Interval:
    if operand.lo >= 0:
        return new
    if operand.hi <= 0:
        return iv.neg(new)
    return Interval(-new.hi, new.hi)


def _preimage(op: str, new: Interval) -> Interval:
    if op == "sq":
        reach = math.sqrt(max(new.hi, 0.0))
        return Interval(-reach, reach)
    if op == "sqrt":
        return Interval(new.lo * new.lo if new.lo > 0 else -INF, new.hi * new.hi)
    if op == "exp":
        lo = math.log(new.lo) if new.lo > 0 else -INF
        return Interval(lo, math.log(new.hi) if new.hi > 0 else -INF)
    # In floats tanh saturates (it is +-1 to the last digit beyond |x| = 19): bounds within
    # TANH_EDGE of +-1 give an unbounded side, or the preimage of the edge itself.
    lo = -INF if new.lo <= -1 + TANH_EDGE else math.atanh(min(new.lo, 1 - TANH_EDGE))
    hi = INF if new.hi >= 1 - TANH_EDGE else math.atanh(max(new.hi, -1 + TANH_EDGE))
    return Interval(lo, hi)
