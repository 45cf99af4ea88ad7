"""What a reward term contributes, as an interval over a box and as values on sampled states.

A term adds `sign * weight * clip(value / scale, clip)` per second while its `when` gate holds
and nothing otherwise (the control step multiplies every term alike, so it is left out: the
checks compare terms with each other). `shaped` is the same without sign and weight.
"""

from __future__ import annotations

import math

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.contract import contract
from genhrl_dsl.check.analysis.evaluate import States, evaluate
from genhrl_dsl.check.analysis.interval import Box, Interval, Truth
from genhrl_dsl.check.analysis.variables import Var, reads_all


def term_reads(term: ir.Term) -> frozenset[Var]:
    return reads_all((term.value, term.when))


def active_box(term: ir.Term, box: Box) -> dict[Var, Interval] | None:
    """The box narrowed to where the term's gate can hold; None when it never can."""
    if term.when is None:
        return dict(box)
    return contract(box, term.when)


def shaped_bounds(term: ir.Term, box: Box) -> Interval:
    """Bounds of `clip(value / scale, clip)` over `box`, ignoring the gate."""
    value = iv.div(iv.bounds(term.value, box), iv.point(term.scale))
    if term.clip is not None:
        value = iv.clip(value, iv.point(term.clip[0]), iv.point(term.clip[1]))
    return value


def contribution_bounds(term: ir.Term, box: Box) -> Interval:
    """Bounds of what the term adds per second over `box`, the gate included."""
    gate = iv.truth(term.when, box) if term.when is not None else Truth.TRUE
    if gate is Truth.FALSE:
        return iv.point(0.0)
    region = active_box(term, box) if gate is Truth.UNKNOWN else box
    if region is None:
        return iv.point(0.0)
    value = iv.mul(shaped_bounds(term, region), iv.point(term.sign * term.weight))
    return value.hull(iv.point(0.0)) if gate is Truth.UNKNOWN else value


def shaped_values(term: ir.Term, states: States) -> list[float]:
    """`clip(value / scale, clip)` in each state where the gate holds, 0.0 where it does not."""
    values = [v / term.scale for v in evaluate(term.value, states)]
    if term.clip is not None:
        lo, hi = term.clip
        values = [v if v != v else min(max(v, lo), hi) for v in values]
    if term.when is None:
        return values
    return [v if active else 0.0 for v, active in zip(values, evaluate(term.when, states))]


def contributions(term: ir.Term, states: States) -> list[float]:
    factor = term.sign * term.weight
    return [factor * v for v in shaped_values(term, states)]


def finite(values: list[float]) -> bool:
    return all(math.isfinite(v) for v in values)
