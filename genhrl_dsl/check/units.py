"""Physical dimensions and the unit table.

A dimension is a vector of exponents over (length, time, mass, angle). Angles get their own base
dimension although SI treats them as dimensionless: it catches `tilt(g1) < 0.3 m` and lets
`20 deg` convert. Values in the IR are always in SI base units (m, s, kg, rad).
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Dim(NamedTuple):
    length: int = 0
    time: int = 0
    mass: int = 0
    angle: int = 0

    def __mul__(self, other: "Dim") -> "Dim":  # type: ignore[override]
        return Dim(*(a + b for a, b in zip(self, other)))

    def __truediv__(self, other: "Dim") -> "Dim":
        return Dim(*(a - b for a, b in zip(self, other)))

    def __pow__(self, exponent: int) -> "Dim":
        return Dim(*(a * exponent for a in self))

    @property
    def is_dimensionless(self) -> bool:
        return not any(self)

    def halve(self) -> "Dim | None":
        if any(a % 2 for a in self):
            return None
        return Dim(*(a // 2 for a in self))

    def __str__(self) -> str:
        return describe(self)


DIMENSIONLESS = Dim()
LENGTH = Dim(length=1)
TIME = Dim(time=1)
MASS = Dim(mass=1)
ANGLE = Dim(angle=1)
VELOCITY = LENGTH / TIME
ACCELERATION = VELOCITY / TIME
ANGULAR_VELOCITY = ANGLE / TIME
FORCE = MASS * ACCELERATION
TORQUE = FORCE * LENGTH

UNITS: dict[str, tuple[Dim, float]] = {
    "m": (LENGTH, 1.0),
    "cm": (LENGTH, 0.01),
    "mm": (LENGTH, 0.001),
    "s": (TIME, 1.0),
    "ms": (TIME, 0.001),
    "kg": (MASS, 1.0),
    "deg": (ANGLE, math.pi / 180.0),
    "rad": (ANGLE, 1.0),
    "N": (FORCE, 1.0),
    "Nm": (TORQUE, 1.0),
    "m/s": (VELOCITY, 1.0),
    "cm/s": (VELOCITY, 0.01),
    "m/s^2": (ACCELERATION, 1.0),
    "rad/s": (ANGULAR_VELOCITY, 1.0),
    "deg/s": (ANGULAR_VELOCITY, math.pi / 180.0),
}

_NAMED = {
    DIMENSIONLESS: "dimensionless",
    LENGTH: "m",
    TIME: "s",
    MASS: "kg",
    ANGLE: "rad",
    VELOCITY: "m/s",
    ACCELERATION: "m/s^2",
    ANGULAR_VELOCITY: "rad/s",
    FORCE: "N",
    TORQUE: "Nm",
}

_SYMBOLS = ("m", "s", "kg", "rad")


def describe(dim: Dim) -> str:
    """A readable unit for a dimension: its SI name if it has one, else `m^2/s^2` style."""
    named = _NAMED.get(dim)
    if named is not None:
        return named
    up = [f"{s}^{e}" if e != 1 else s for s, e in zip(_SYMBOLS, dim) if e > 0]
    down = [f"{s}^{-e}" if e != -1 else s for s, e in zip(_SYMBOLS, dim) if e < 0]
    text = "*".join(up) or "1"
    return text + ("/" + "*".join(down) if down else "")
