"""The builtin functions of the language: signatures and documentation.

This table is the single source for the checker's typing rules (in `lower.py`), the language
reference (`specs/LANGUAGE.md` is checked against it) and the LLM prompts.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Builtin:
    name: str
    signature: str
    doc: str
    min_args: int
    max_args: int | None


BUILTINS: dict[str, Builtin] = {
    b.name: b
    for b in (
        Builtin("abs", "abs(x) -> same type as x", "Absolute value, elementwise for vectors.", 1, 1),
        Builtin("sqrt", "sqrt(x: scalar) -> scalar", "Square root; the dimension of x must be a square (m^2 -> m).", 1, 1),
        Builtin("sq", "sq(x: scalar) -> scalar", "x * x.", 1, 1),
        Builtin("exp", "exp(x: dimensionless) -> dimensionless", "Exponential. `exp(-sq(d / 0.3 m))` is a bounded Gaussian bump.", 1, 1),
        Builtin("tanh", "tanh(x: dimensionless) -> dimensionless", "Hyperbolic tangent, bounded in (-1, 1).", 1, 1),
        Builtin("min", "min(a, b, ...) -> scalar", "Smallest of two or more scalars of one dimension.", 2, None),
        Builtin("max", "max(a, b, ...) -> scalar", "Largest of two or more scalars of one dimension.", 2, None),
        Builtin("clip", "clip(x, lo, hi) -> scalar", "x limited to [lo, hi]; all three of one dimension.", 3, 3),
        Builtin("norm", "norm(v: vector) -> scalar", "Euclidean length of a vector.", 1, 1),
        Builtin("norm_xy", "norm_xy(v: 3-vector) -> scalar", "Length of the horizontal (x, y) part of a 3-vector.", 1, 1),
        Builtin("dist", "dist(a, b) -> m", "Distance between two points; a robot part or an object stands for its position.", 2, 2),
        Builtin("dist_xy", "dist_xy(a, b) -> m", "Horizontal (x, y) distance between two points or entities.", 2, 2),
        Builtin("sum_sq", "sum_sq(v) -> scalar", "Sum of squares of a vector's entries (e.g. `sum_sq(g1.action)`).", 1, 1),
        Builtin("dot", "dot(a: 3-vector, b: 3-vector) -> scalar", "Dot product.", 2, 2),
        Builtin("tilt", "tilt(part) -> rad", "Angle between a robot part's z axis (or the root body's, for the robot) and the world's z axis.", 1, 1),
        Builtin("upright", "upright(part, max_tilt: angle) -> bool", "`tilt(part) < max_tilt`.", 2, 2),
        Builtin("contact", "contact(part, object) -> bool", "True while a robot part (or, for the robot itself, any of its collision geoms) touches a scene object or `floor`; not a marker, which nothing touches.", 2, 2),
    )
}
