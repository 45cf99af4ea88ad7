"""The skill environments: a checked, compiled spec as brax-compatible MJX envs, one per skill.

`make_env(program, skill)` compiles what it needs; `build_task(program)` compiles a spec's scene
and manifest once for `SkillEnv(build, skill)` of several skills. `StateBank` holds the
initiation states a skill resets to. This stage imports JAX, MJX and brax; `genhrl_dsl.check`
never imports it.
"""

from genhrl_dsl.env.banks import StateBank
from genhrl_dsl.env.failures import CommonFailures, Ending
from genhrl_dsl.env.skill_env import SceneNotRealisable, SkillEnv, TaskBuild, build_task, make_env

__all__ = [
    "CommonFailures",
    "Ending",
    "SceneNotRealisable",
    "SkillEnv",
    "StateBank",
    "TaskBuild",
    "build_task",
    "make_env",
]
