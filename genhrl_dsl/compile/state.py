"""What compiled terms read: a per-step snapshot of one environment's state.

`gather` turns an `mjx.Data` (plus the policy's action) into `TermInputs`, the one pytree every
compiled expression reads, once per control step. Every id and address it uses comes from the
scene's `SceneTables` (`genhrl_dsl.compile.lookup`), so traced code indexes with constants only.

Facts about MJX 3.17 (JAX backend) that this module relies on, checked against plain MuJoCo in
`tests/test_compile_terms.py`:

- `data.cvel[b]` is body b's spatial velocity `[angular; linear]` in world axes, the linear part
  taken at `subtree_com[body_rootid[b]]`; the linear velocity of any point p moving with body b
  is therefore `lin - cross(p - subtree_com[rootid[b]], ang)` (what `mjx.sensor_vel` does). With
  p = `xpos[b]` this equals `mj_objectVelocity(mjOBJ_XBODY)`, with p = `site_xpos[s]`
  `mj_objectVelocity(mjOBJ_SITE)`, and the mass-weighted mean over the robot's bodies with
  p = `xipos[b]` equals `mj_subtreeVel`'s `subtree_linvel[root]`.
- `data._impl.contact` (reading `data.contact` is deprecated and warns) has one slot per contact
  point MJX can emit, in the static layout `genhrl_dsl.compile.contacts.contact_layout`
  describes; `dist` is filled for every slot, whether or not the geoms touch (negative:
  penetration), so a contact reads a fixed set of slots.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from genhrl_dsl.compile.lookup import SceneTables

if TYPE_CHECKING:
    from genhrl_dsl.compile.mjx_quiet import mjx


class TermInputs(NamedTuple):
    """One environment's state as terms see it, in world coordinates and SI units.

    Arrays are indexed by MuJoCo ids (`SceneTables` holds them); a batch of environments is a
    `TermInputs` whose leaves have a leading batch axis (use `jax.vmap`).
    """

    body_pos: jax.Array  # (nbody, 3) body frame origins, `xpos`
    body_rot: jax.Array  # (nbody, 3, 3) body frames, `xmat`: column k is the body's axis k
    body_vel: jax.Array  # (nbody, 3) linear velocity of each body frame origin
    body_angvel: jax.Array  # (nbody, 3) angular velocity of each body
    site_pos: jax.Array  # (nsite, 3)
    site_vel: jax.Array  # (nsite, 3)
    qpos: jax.Array  # (nq,)
    qvel: jax.Array  # (nv,)
    robot_com: jax.Array  # (3,) centre of mass of the robot's bodies
    robot_com_vel: jax.Array  # (3,)
    contact_dist: jax.Array  # (ncon,) `dist` of every contact slot; below 0 while touching
    action: jax.Array  # (nu,) the policy's action


def gather(tables: SceneTables, data: mjx.Data, action: jax.Array) -> TermInputs:
    """The state terms read, from one environment's `mjx.Data`.

    Positions, velocities and contacts are read as `data` holds them. After `mjx.forward` they
    all describe `data.qpos`/`data.qvel`; after a bare `mjx.step` the kinematic fields (xpos,
    cvel, contacts) still describe the state before the last integration, as in MuJoCo. The
    skill env keeps its data settled (`genhrl_dsl.env.physics`), so it needs no
    extra pass here.
    """
    ang, lin = data.cvel[:, :3], data.cvel[:, 3:]
    root_com = data.subtree_com[np.asarray(tables.body_rootid, dtype=np.int32)]

    def point_velocity(points: jax.Array, bodies: np.ndarray) -> jax.Array:
        return lin[bodies] - jnp.cross(points - root_com[bodies], ang[bodies])

    all_bodies = np.arange(len(tables.body_rootid), dtype=np.int32)
    robot = np.asarray(tables.root_subtree, dtype=np.int32)
    mass = np.asarray(tables.root_subtree_mass, dtype=np.float64)
    weights = (mass / max(mass.sum(), np.finfo(np.float64).tiny)).astype(data.xpos.dtype)
    return TermInputs(
        body_pos=data.xpos,
        body_rot=data.xmat,
        body_vel=point_velocity(data.xpos, all_bodies),
        body_angvel=ang,
        site_pos=data.site_xpos,
        site_vel=point_velocity(data.site_xpos, np.asarray(tables.site_bodyid, dtype=np.int32)),
        qpos=data.qpos,
        qvel=data.qvel,
        robot_com=data.subtree_com[tables.bodies[tables.root_body]],
        robot_com_vel=weights @ point_velocity(data.xipos[robot], robot),
        contact_dist=data._impl.contact.dist,
        action=jnp.asarray(action),
    )
