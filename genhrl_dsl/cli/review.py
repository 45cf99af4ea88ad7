"""`genhrlc review`: a readable summary of a checked program, for a person approving a spec.

The paper's optional human-verification step reads generated reward code; here the reviewer
reads this: the scene, the hierarchy as a tree in execution order, and per skill its initiation,
reward terms with their weights, success with its dwell, failures and timeout.
"""

from __future__ import annotations

from genhrl_dsl.check import ir
from genhrl_dsl.check.pretty import expression

_BOLD, _DIM, _CYAN, _RESET = "\033[1m", "\033[2m", "\033[36m", "\033[0m"


def render_review(program: ir.Program, *, color: bool = False) -> str:
    bold = (lambda s: f"{_BOLD}{s}{_RESET}") if color else (lambda s: s)
    dim = (lambda s: f"{_DIM}{s}{_RESET}") if color else (lambda s: s)
    cyan = (lambda s: f"{_CYAN}{s}{_RESET}") if color else (lambda s: s)
    robot = program.robot
    lines = [
        bold(f"robot {robot.name}") + f" : {robot.binding}  ctrl_dt {robot.ctrl_dt:g} s "
        f"({robot.substeps} x {robot.physics_dt:g} s physics), {robot.nu} actuators, keyframe {robot.keyframe}",
        bold(f"scene {program.scene.name}") + f": {len(program.scene.objects)} objects",
    ]
    for obj in program.scene.objects:
        extent = f"r {obj.radius:g} m" if obj.shape == "sphere" else "size " + " x ".join(f"{v:g}" for v in obj.size) + " m"
        mass = f", {obj.mass:g} kg" if obj.mass is not None else ""
        lines.append(f"  {obj.name:<16} {obj.shape:<8} {extent} at [{', '.join(f'{v:g}' for v in obj.pos)}] m, {'marker' if obj.marker else 'free' if obj.movable else 'static'}{mass}")
    lines.append(bold("hierarchy") + dim(" (execution order; level 0 = primitive)"))
    skills = {s.name: s for s in program.skills}

    def tree(name: str, prefix: str, last: bool, top: bool) -> None:
        skill = skills[name]
        branch = "" if top else ("└─ " if last else "├─ ")
        lines.append(f"  {prefix}{branch}{cyan(name)} {dim(f'(level {skill.level})')}")
        child_prefix = prefix + ("" if top else ("   " if last else "│  "))
        for index, child in enumerate(skill.children):
            tree(child, child_prefix, index == len(skill.children) - 1, False)

    for root in program.roots:
        tree(root, "", True, True)
    for name in program.training_order:
        skill = skills[name]
        lines.append("")
        init = f"after {skill.init.after}" if skill.init.kind == "after" else "default pose"
        lines.append(bold(f"skill {name}") + f"  level {skill.level}, init {init}, timeout {skill.timeout:g} s, "
                     f"{skill.train.envs} envs" + (f", observes {', '.join(skill.observe)}" if skill.observe else ""))
        for term in skill.terms:
            sign = "-" if term.sign < 0 else "+"
            extras = []
            if term.scale != 1.0:
                extras.append(f"scale {term.scale:g}")
            if term.clip is not None:
                extras.append(f"clip [{term.clip[0]:g}, {term.clip[1]:g}]")
            if term.when is not None:
                extras.append(f"when {expression(term.when)}")
            label = "auto_shape (from success)" if term.derived_from_success else term.name
            lines.append(f"  {term.kind:<7} {sign}{term.weight:<6g} {label}: {expression(term.value)}" + (dim("  " + "; ".join(extras)) if extras else ""))
        if skill.success is not None:
            lines.append(f"  success  {expression(skill.success.expr)}" + dim(f"  for {skill.success.dwell:g} s ({skill.success.dwell_steps} steps)"))
        for failure in skill.failures:
            dwell = dim(f"  for {failure.dwell:g} s") if failure.dwell_steps else ""
            lines.append(f"  failure  {failure.name}: {expression(failure.expr)}{dwell}")
    return "\n".join(lines) + "\n"
