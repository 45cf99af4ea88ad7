"""The value types of expressions: scalar, 3-vector, n-vector and boolean, each with a dimension."""

from __future__ import annotations

import functools
from typing import Literal

from genhrl_dsl.check.units import DIMENSIONLESS, Dim, describe
from genhrl_dsl.diagnostics.model import ValueModel


class ValueType(ValueModel):
    """`kind` is what the value is; `size` the vector length (1 for scalars and booleans)."""

    # The helpers below build it with `trusted`: their arguments are typed already.

    kind: Literal["scalar", "vector", "bool"]
    size: int = 1
    dim: tuple[int, int, int, int] = tuple(DIMENSIONLESS)

    @property
    def dimension(self) -> Dim:
        return Dim(*self.dim)

    @property
    def is_vec3(self) -> bool:
        return self.kind == "vector" and self.size == 3

    def with_dim(self, dim: Dim) -> "ValueType":
        return ValueType.trusted(kind=self.kind, size=self.size, dim=tuple(dim))

    def describe(self) -> str:
        if self.kind == "bool":
            return "a boolean"
        unit = describe(self.dimension)
        if self.kind == "scalar":
            return f"a scalar ({unit})"
        return f"a {self.size}-vector ({unit})"


BOOL = ValueType.trusted(kind="bool")


@functools.cache
def scalar(dim: Dim = DIMENSIONLESS) -> ValueType:
    return ValueType.trusted(kind="scalar", dim=tuple(dim))


@functools.cache
def vector(size: int, dim: Dim = DIMENSIONLESS) -> ValueType:
    return ValueType.trusted(kind="vector", size=size, dim=tuple(dim))


def vec3(dim: Dim = DIMENSIONLESS) -> ValueType:
    return vector(3, dim)
