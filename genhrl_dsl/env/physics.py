"""One control step of MJX physics that ends in a forward-consistent state.

`mjx.step` is `forward` (positions, velocities, actuation, constraint solve) followed by an
integration, so after it `qpos`/`qvel` are one physics step ahead of every derived field
(`xpos`, `cvel`, contacts): terms read that way would see the robot 0.004 s late and contacts
one substep stale. Running `mjx.forward` again after the last substep would fix it at the price
of a whole extra forward pass per control step.

Instead the stages are rotated: a state is kept *settled* (`fwd_position` and `fwd_velocity` of
its own `qpos`/`qvel`, i.e. kinematics, inertia, collisions, constraints, transmissions,
velocities, passive and bias forces), and each substep runs the rest of `mjx.forward`
(actuation, acceleration, constraint solve), integrates, and settles the new state. Every
substep does exactly the work of one `mjx.step` and produces the same `qpos`/`qvel`
(`tests/test_env.py` compares them), and after the last one every field describes the current
state. Sensors are not evaluated (no term or observation reads `sensordata`), which saves the
`sensor_*` passes of `mjx.forward`.
"""

from __future__ import annotations

from typing import Callable

import jax
from genhrl_dsl.compile.mjx_quiet import mjx

_INTEGRATORS: dict[int, Callable[[mjx.Model, mjx.Data], mjx.Data]] = {
    int(mjx.IntegratorType.EULER): mjx.euler,
    int(mjx.IntegratorType.RK4): mjx.rungekutta4,
    int(mjx.IntegratorType.IMPLICITFAST): mjx.implicit,
}


def integrator_of(model: mjx.Model) -> Callable[[mjx.Model, mjx.Data], mjx.Data]:
    """MJX's integration function for the model's integrator (what `mjx.step` dispatches to)."""
    integrator = int(model.opt.integrator)
    if integrator not in _INTEGRATORS:
        raise ValueError(f"MJX cannot integrate with integrator {mjx.IntegratorType(integrator).name}")
    return _INTEGRATORS[integrator]


def settle(model: mjx.Model, data: mjx.Data) -> mjx.Data:
    """Every position- and velocity-dependent field of `data`, computed from its qpos and qvel."""
    return mjx.fwd_velocity(model, mjx.fwd_position(model, data))


def _dynamics(model: mjx.Model, data: mjx.Data) -> mjx.Data:
    """The part of `mjx.forward` that depends on the controls: forces and accelerations."""
    data = mjx.fwd_acceleration(model, mjx.fwd_actuation(model, data))
    if data._impl.efc_J.size == 0:
        return data.replace(qacc=data.qacc_smooth)
    return mjx.solve(model, data)


def control_step(model: mjx.Model, data: mjx.Data, ctrl: jax.Array, substeps: int) -> mjx.Data:
    """`substeps` physics steps of a settled `data` under `ctrl`; the result is settled too."""
    integrate = integrator_of(model)

    def substep(state: mjx.Data, _) -> tuple[mjx.Data, None]:
        return settle(model, integrate(model, _dynamics(model, state))), None

    data, _ = jax.lax.scan(substep, data.replace(ctrl=ctrl), None, length=substeps)
    return data
