"""Declarations -> `ir.Program`: the robot binding, the scene, skills, rewards and budgets.

This is the resolution half of the checker: it gives every declaration its meaning (SI values,
defaults made explicit, names resolved) and reports what cannot be given one. The analysis
passes in `passes/` then reason about the resulting program.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from genhrl_dsl.check import codes, ir
from genhrl_dsl.check.expressions import Entity, ExpressionLowerer, RobotScope, Scope, is_zero_literal
from genhrl_dsl.check.geometry import ObjectGeometry, euler_to_quat
from genhrl_dsl.check.robustness import robustness
from genhrl_dsl.check.traversal import TreeMeasures, training_order, walk
from genhrl_dsl.check.units import ANGLE, DIMENSIONLESS, LENGTH, MASS, TIME
from genhrl_dsl.diagnostics import Diagnostic, Severity, Span
from genhrl_dsl.robots.binding import RobotBinding, binding_for_mjcf, get_binding, BINDINGS
from genhrl_dsl.robots.resolve import RobotResolutionError
from genhrl_dsl.robots.tables import RobotTables, find_name, load_tables, suggest
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax import limits
from genhrl_dsl.syntax.codes import LIMIT_EXCEEDED

DEFAULT_CTRL_DT = 0.02
DEFAULT_TIMEOUT = 20.0
DEFAULT_ENVS = 4096
DEFAULT_MAX_STEPS = 50_000_000
DEFAULT_KEYFRAME_NOISE = 0.05
DEFAULT_FRICTION = 1.0
TIME_EPSILON = 1e-9


@dataclass
class ProgramContext:
    """Everything later passes need besides the IR: the AST, the robot tables, the binding."""

    modules: list[ast.Module]
    binding: RobotBinding | None = None
    tables: RobotTables | None = None
    skill_decls: dict[str, ast.SkillDecl] = field(default_factory=dict)
    object_decls: dict[str, ast.ObjectDecl] = field(default_factory=dict)


def _fields(lowerer: ExpressionLowerer, fields, allowed: tuple[str, ...], where: str) -> dict[str, ast.Field_]:
    seen: dict[str, ast.Field_] = {}
    for item in fields:
        key = item.key.name
        if key in seen:
            lowerer.diagnostics.append(
                codes.DUPLICATE_FIELD.at(
                    item.key.span, f"`{key}` is given twice in {where}",
                    labels=(_label(seen[key].key.span, "first given here"),),
                    help="remove one of them",
                )
            )
            continue
        if key not in allowed:
            lowerer.diagnostics.append(codes.MISPLACED_FIELD.at(item.key.span, f"`{key}` does not apply to {where}"))
            continue
        seen[key] = item
    return seen


def _label(span: Span, message: str):
    from genhrl_dsl.diagnostics import Label

    return Label(span=span, message=message)


def _positive(lowerer, value: ir.Const | None, what: str, span: Span, allow_zero: bool = False) -> float | None:
    if value is None:
        return None
    numbers = value.value if isinstance(value.value, tuple) else (value.value,)
    if any(v < 0 or (v == 0 and not allow_zero) for v in numbers):
        lowerer.diagnostics.append(codes.INVALID_VALUE.at(span, f"{what} must be {'non-negative' if allow_zero else 'positive'}"))
        return None
    return value.value


def _integer(diagnostics: list[Diagnostic], literal: ast.NumberLit, what: str, minimum: int = 0) -> int | None:
    if not float(literal.value).is_integer() or literal.value < minimum or literal.unit is not None:
        diagnostics.append(codes.INVALID_VALUE.at(literal.span, f"{what} must be a whole number >= {minimum}, found `{literal.text}`"))
        return None
    return int(literal.value)


class ProgramBuilder:
    def __init__(self, modules: list[ast.Module], spec_dir: Path | None, root: Path | None) -> None:
        self.modules = modules
        self.spec_dir = spec_dir
        self.root = root
        self.diagnostics: list[Diagnostic] = []
        self.context = ProgramContext(modules)
        self.scope = Scope(robot=None, objects={}, broken_objects=set(), lets={})
        self.lowerer = ExpressionLowerer(self.scope, self.diagnostics)
        self.ctrl_dt = DEFAULT_CTRL_DT
        self.measures = TreeMeasures()

    def items(self, kind: type):
        return [item for module in self.modules for item in module.items if isinstance(item, kind)]

    # ------------------------------------------------------------ robot

    def robot(self) -> ir.Robot | None:
        robots = self.items(ast.RobotDecl)
        if not robots:
            first = self.modules[0]
            self.diagnostics.append(
                codes.MISSING_FIELD.at(
                    first.header.span if first.header else first.span,
                    "the spec declares no robot",
                    help="add e.g. `robot g1 : unitree_g1 { ctrl_dt 0.02 s; }`",
                )
            )
            return None
        decl = robots[0]
        for extra in robots[1:]:
            self.diagnostics.append(
                codes.DUPLICATE_DEFINITION.at(extra.name.span, "a spec has one robot", labels=(_label(decl.name.span, "the robot is declared here"),))
            )
        binding = self._binding(decl)
        if binding is None:
            return None
        try:
            tables = load_tables(binding, self.spec_dir, self.root)
        except RobotResolutionError as error:
            self.diagnostics.append(codes.UNKNOWN_ROBOT.at(decl.source.span, str(error)))
            return None
        self.context.binding, self.context.tables = binding, tables
        aliases = dict(tables.aliases)
        seen_alias: dict[str, ast.Alias] = {}
        for alias in decl.aliases:
            if alias.name.name in seen_alias:
                self.diagnostics.append(codes.DUPLICATE_DEFINITION.at(alias.name.span, f"alias `{alias.name.name}` is defined twice"))
                continue
            seen_alias[alias.name.name] = alias
            table = {"body": tables.bodies, "site": tables.sites, "joint": tables.joints}[alias.target_kind]
            if alias.target.name not in table:
                self.lowerer._unknown(
                    codes.UNKNOWN_ROBOT_PART, alias.target.span,
                    f"the robot has no {alias.target_kind} `{alias.target.name}`",
                    alias.target.name, list(table),
                )
                continue
            aliases[alias.name.name] = (alias.target_kind, alias.target.name)

        def resolve(name: str):
            if name in aliases:
                return aliases[name]
            return find_name(tables, name)

        collision = frozenset(name for name, body in tables.bodies.items() if body.collision_geoms)
        actuated = [j for j in tables.actuator_joints if j is not None]
        self.scope.robot = RobotScope(
            name=decl.name.name,
            root_body=tables.root_body,
            nu=tables.nu,
            n_joints=len(actuated),
            resolve=resolve,
            suggestions=lambda name: suggest(tables, name, extra=aliases),
            collision_bodies=collision,
            slide_joints=frozenset(name for name, joint in tables.joints.items() if joint.kind == "slide"),
            actuated_joints=frozenset(actuated),
        )
        fields = _fields(self.lowerer, decl.fields, ("ctrl_dt", "action_scale", "keyframe", "keyframe_noise"), f"robot `{decl.name.name}`")
        ctrl_dt = DEFAULT_CTRL_DT
        if "ctrl_dt" in fields:
            value = self.lowerer.constant(fields["ctrl_dt"].value, "`ctrl_dt`", TIME)
            ctrl_dt = _positive(self.lowerer, value, "`ctrl_dt`", fields["ctrl_dt"].span) or DEFAULT_CTRL_DT
        substeps = round(ctrl_dt / tables.timestep)
        if substeps < 1 or abs(substeps * tables.timestep - ctrl_dt) > TIME_EPSILON:
            span = fields["ctrl_dt"].value.span if "ctrl_dt" in fields else decl.name.span
            self.diagnostics.append(
                codes.CTRL_DT_NOT_MULTIPLE.at(
                    span,
                    f"`ctrl_dt` {ctrl_dt:g} s is not a multiple of the physics timestep {tables.timestep:g} s",
                    help=f"use a multiple of {tables.timestep:g} s, e.g. {max(1, substeps) * tables.timestep:g} s",
                )
            )
            substeps = max(1, substeps)
        self.ctrl_dt = ctrl_dt
        action_scale = binding.action_scale
        if "action_scale" in fields:
            value = self.lowerer.constant(fields["action_scale"].value, "`action_scale`", None)
            if value is not None and value.type.dimension not in (DIMENSIONLESS, ANGLE):
                self.diagnostics.append(codes.DIMENSION_MISMATCH.at(fields["action_scale"].value.span, "`action_scale` is in rad (or dimensionless)"))
            action_scale = _positive(self.lowerer, value, "`action_scale`", fields["action_scale"].span) or action_scale
        keyframe = tables.default_keyframe
        if "keyframe" in fields:
            node = fields["keyframe"].value
            if not isinstance(node, ast.NameRef):
                self.diagnostics.append(codes.INVALID_VALUE.at(node.span, "`keyframe` takes the name of a keyframe of the MJCF"))
            elif node.name not in tables.keyframes:
                self.lowerer._unknown(
                    codes.UNKNOWN_KEYFRAME, node.span,
                    f"the MJCF has no keyframe `{node.name}`" + (f" (it has: {', '.join(tables.keyframes)})" if tables.keyframes else " (it has none)"),
                    node.name, list(tables.keyframes),
                )
            else:
                keyframe = node.name
        noise = DEFAULT_KEYFRAME_NOISE
        if "keyframe_noise" in fields:
            value = self.lowerer.constant(fields["keyframe_noise"].value, "`keyframe_noise`", ANGLE)
            noise = _positive(self.lowerer, value, "`keyframe_noise`", fields["keyframe_noise"].span, allow_zero=True)
            noise = DEFAULT_KEYFRAME_NOISE if noise is None else noise
        return ir.Robot.trusted(
            name=decl.name.name,
            binding=binding.id,
            mjcf_path=tables.mjcf_path,
            source_sha256=tables.source_sha256,
            ctrl_dt=ctrl_dt,
            physics_dt=tables.timestep,
            substeps=substeps,
            keyframe=keyframe,
            keyframe_noise=noise,
            action_scale=action_scale,
            nu=tables.nu,
            root_body=tables.root_body,
            fall_height=binding.fall_height,
            aliases=aliases,
        )

    def _binding(self, decl: ast.RobotDecl) -> RobotBinding | None:
        source = decl.source
        if source.kind == "mjcf":
            try:
                return binding_for_mjcf(source.value, self.spec_dir, self.root)
            except RobotResolutionError as error:
                self.diagnostics.append(codes.UNKNOWN_ROBOT.at(source.span, str(error)))
                return None
        binding = get_binding(source.value)
        if binding is None:
            self.lowerer._unknown(
                codes.UNKNOWN_ROBOT, source.span,
                f"unknown robot model `{source.value}` (known: {', '.join(sorted(BINDINGS))})",
                source.value, sorted(BINDINGS),
            )
        return binding

    # ------------------------------------------------------------ scene

    def scene(self) -> ir.Scene:
        scenes = self.items(ast.SceneDecl)
        name = scenes[0].name.name if scenes else "scene"
        objects: list[ir.SceneObject] = []
        for scene in scenes:
            for decl in scene.objects:
                if decl.name.name in self.context.object_decls or decl.name.name == "floor" or (self.scope.robot and decl.name.name == self.scope.robot.name):
                    first = self.context.object_decls.get(decl.name.name)
                    self.diagnostics.append(
                        codes.DUPLICATE_DEFINITION.at(
                            decl.name.span, f"`{decl.name.name}` is already defined",
                            labels=(_label(first.name.span, "first defined here"),) if first else (),
                        )
                    )
                    continue
                if len(objects) >= limits.MAX_OBJECTS:
                    self.diagnostics.append(LIMIT_EXCEEDED.at(decl.span, f"more than {limits.MAX_OBJECTS} objects"))
                    break
                lowered = self._object(decl)
                self.context.object_decls[decl.name.name] = decl
                if lowered is None:
                    self.scope.broken_objects.add(decl.name.name)
                    continue
                objects.append(lowered)
                self.scope.objects[decl.name.name] = ObjectGeometry(lowered)
        return ir.Scene.trusted(name=name, objects=tuple(objects))

    def _object(self, decl: ast.ObjectDecl) -> ir.SceneObject | None:
        shape = decl.shape
        where = f"a {shape} (`{decl.name.name}`)"
        allowed = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length"), "capsule": ("radius", "length")}[shape]
        fields = _fields(self.lowerer, decl.fields, allowed + ("pos", "euler", "mass", "friction", "static", "free", "marker"), where)
        marker = "marker" in fields
        if marker:
            self.diagnostics += [
                codes.MISPLACED_FIELD.at(
                    fields[other].key.span, f"`{decl.name.name}` is declared both a marker and {other}",
                    help="a marker is fixed in place and never collides; keep `marker;` for a goal to show, "
                    "or remove it for an object the robot can touch",
                    severity=Severity.ERROR,
                )
                for other in ("static", "free") if other in fields
            ]
        elif "static" in fields and "free" in fields:
            self.diagnostics.append(codes.MISPLACED_FIELD.at(fields["free"].key.span, f"`{decl.name.name}` is declared both static and free", severity=None))
        movable = "free" in fields and not marker
        ok = True

        def required(key: str, dim, kind: str = "scalar"):
            nonlocal ok
            if key not in fields:
                self.diagnostics.append(codes.MISSING_FIELD.at(decl.name.span, f"{where} needs `{key}`", help=_FIELD_HELP[key]))
                ok = False
                return None
            value = self.lowerer.constant(fields[key].value, f"`{key}`", dim, kind)
            if value is None:
                ok = False
            return value

        size = radius = length = None
        if shape == "box":
            value = required("size", LENGTH, "vector")
            if value is not None and len(value.value) != 3:
                self.diagnostics.append(codes.SHAPE_MISMATCH.at(fields["size"].value.span, "`size` needs three extents [x, y, z]"))
                ok = False
            elif value is not None:
                size = _positive(self.lowerer, value, "`size`", fields["size"].value.span)
                ok = ok and size is not None
        else:
            value = required("radius", LENGTH)
            radius = _positive(self.lowerer, value, "`radius`", fields["radius"].value.span) if value else None
            if shape != "sphere":
                value = required("length", LENGTH)
                length = _positive(self.lowerer, value, "`length`", fields["length"].value.span) if value else None
            ok = ok and radius is not None and (shape == "sphere" or length is not None)
        pos = required("pos", LENGTH, "vector")
        if pos is not None and len(pos.value) != 3:
            self.diagnostics.append(codes.SHAPE_MISMATCH.at(fields["pos"].value.span, "`pos` needs three coordinates [x, y, z]"))
            ok = False
        euler = (0.0, 0.0, 0.0)
        if "euler" in fields:
            value = self.lowerer.constant(fields["euler"].value, "`euler`", ANGLE, "vector")
            if value is not None and len(value.value) == 3:
                euler = value.value
            elif value is not None:
                self.diagnostics.append(codes.SHAPE_MISMATCH.at(fields["euler"].value.span, "`euler` needs three angles [rx, ry, rz]"))
        mass = None
        if "mass" in fields:
            if marker:
                self.diagnostics.append(
                    codes.MISPLACED_FIELD.at(
                        fields["mass"].key.span, f"marker `{decl.name.name}` has no mass: it never collides, so nothing can push it",
                        help="remove `mass`; declare the object `free;` instead of `marker;` if the robot should push it",
                        severity=Severity.ERROR,
                    )
                )
            elif not movable:
                self.diagnostics.append(
                    codes.MISPLACED_FIELD.at(
                        fields["mass"].key.span, f"`mass` on static object `{decl.name.name}` has no effect",
                        help="static objects are welded to the world; declare it `free;` if it should move",
                    )
                )
            else:
                value = self.lowerer.constant(fields["mass"].value, "`mass`", MASS)
                mass = _positive(self.lowerer, value, "`mass`", fields["mass"].value.span)
        elif movable:
            self.diagnostics.append(codes.MISSING_FIELD.at(decl.name.span, f"free object `{decl.name.name}` needs a `mass`", help=_FIELD_HELP["mass"]))
        friction = DEFAULT_FRICTION
        if "friction" in fields:
            value = self.lowerer.constant(fields["friction"].value, "`friction`", DIMENSIONLESS)
            positive = _positive(self.lowerer, value, "`friction`", fields["friction"].value.span, allow_zero=True)
            friction = DEFAULT_FRICTION if positive is None else positive
        if not ok or pos is None:
            return None
        if size is None:
            size = (2 * radius, 2 * radius, (length or 0.0) + (2 * radius if shape == "capsule" else 0.0)) if shape != "sphere" else (2 * radius,) * 3
            if shape == "cylinder":
                size = (2 * radius, 2 * radius, length)
        return ir.SceneObject.trusted(
            name=decl.name.name,
            shape=shape,
            size=tuple(size),
            radius=radius,
            length=length,
            pos=tuple(pos.value),
            quat=euler_to_quat(tuple(euler)),
            mass=mass,
            friction=friction,
            movable=movable,
            marker=marker,
            span=decl.span,
        )

    # ------------------------------------------------------------ training budgets

    def train(self, decl: ast.TrainDecl | None, base: ir.TrainConfig | None) -> ir.TrainConfig:
        envs = base.envs if base else DEFAULT_ENVS
        seed = base.seed if base else 0
        max_steps = base.max_steps if base else None
        successes = base.target_successes if base else None
        if decl is not None:
            fields = _fields(self.lowerer, decl.fields, ("envs", "seed"), "a train block")
            if "envs" in fields:
                envs = _integer(self.diagnostics, fields["envs"].value, "`envs`", 1) or envs
            if "seed" in fields:
                value = _integer(self.diagnostics, fields["seed"].value, "`seed`", 0)
                seed = seed if value is None else value
            for index, budget in enumerate(decl.budgets):
                if index:
                    self.diagnostics.append(codes.DUPLICATE_FIELD.at(budget.span, "`budget` is given twice in a train block"))
                    break
                if budget.steps is not None:
                    max_steps = _integer(self.diagnostics, budget.steps, "a step budget", 1) or max_steps
                if budget.successes is not None:
                    successes = _integer(self.diagnostics, budget.successes, "a success budget", 1) or successes
        if base is None and max_steps is None:
            max_steps = DEFAULT_MAX_STEPS
        return ir.TrainConfig.trusted(envs=envs, max_steps=max_steps, target_successes=successes, seed=seed)

    # ------------------------------------------------------------ skills

    def duration(self, node: ast.Expr, what: str) -> tuple[float, int] | None:
        value = self.lowerer.constant(node, what, TIME)
        seconds = _positive(self.lowerer, value, what, node.span, allow_zero=True) if value is not None else None
        if seconds is None:
            return None
        steps = round(seconds / self.ctrl_dt)
        if abs(steps * self.ctrl_dt - seconds) > TIME_EPSILON:
            lower, upper = math.floor(seconds / self.ctrl_dt) * self.ctrl_dt, math.ceil(seconds / self.ctrl_dt) * self.ctrl_dt
            self.diagnostics.append(
                codes.DURATION_NOT_MULTIPLE.at(
                    node.span,
                    f"{what} {seconds:g} s is not a whole number of {self.ctrl_dt:g} s control steps",
                    help=f"use {lower:g} s or {upper:g} s",
                )
            )
        return seconds, steps

    def skills(self, global_train: ir.TrainConfig) -> list[ir.Skill]:
        decls = self.items(ast.SkillDecl)
        for decl in decls:
            first = self.context.skill_decls.get(decl.name.name)
            if first is not None or decl.name.name in self.scope.objects:
                self.diagnostics.append(
                    codes.DUPLICATE_DEFINITION.at(
                        decl.name.span, f"`{decl.name.name}` is already defined",
                        labels=(_label(first.name.span, "first defined here"),) if first else (),
                    )
                )
                continue
            self.context.skill_decls[decl.name.name] = decl
        if len(self.context.skill_decls) > limits.MAX_SKILLS:
            self.diagnostics.append(LIMIT_EXCEEDED.at(decls[limits.MAX_SKILLS].span, f"more than {limits.MAX_SKILLS} skills"))
            return []
        parents: dict[str, str] = {}
        for decl in self.context.skill_decls.values():
            for child in _statements(decl, ast.Children)[:1]:
                for name in child.names:
                    parents.setdefault(name.name, decl.name.name)
        return [s for s in (self.skill(d, parents, global_train) for d in self.context.skill_decls.values()) if s is not None]

    def skill(self, decl: ast.SkillDecl, parents: dict[str, str], global_train: ir.TrainConfig) -> ir.Skill | None:
        name = decl.name.name
        level = _integer(self.diagnostics, decl.level, "a skill level", 0)
        for kind in (ast.Children, ast.Init, ast.Observe, ast.Reward, ast.Success, ast.Timeout, ast.SkillTrain):
            statements = _statements(decl, kind)
            for extra in statements[1:]:
                self.diagnostics.append(
                    codes.DUPLICATE_FIELD.at(extra.span, f"skill `{name}` has more than one `{_KEYWORD[kind]}`",
                                            labels=(_label(statements[0].span, "first given here"),))
                )
        children = []
        for stmt in _statements(decl, ast.Children)[:1]:
            for child in stmt.names:
                if child.name not in self.context.skill_decls:
                    self.lowerer._unknown(codes.UNKNOWN_NAME, child.span, f"unknown skill `{child.name}`", child.name, list(self.context.skill_decls))
                else:
                    children.append(child.name)
        init = ir.Initiation.trusted(kind="default")
        for stmt in _statements(decl, ast.Init)[:1]:
            if stmt.after is not None:
                if stmt.after.name not in self.context.skill_decls:
                    self.lowerer._unknown(codes.UNKNOWN_NAME, stmt.after.span, f"unknown skill `{stmt.after.name}`", stmt.after.name, list(self.context.skill_decls))
                else:
                    init = ir.Initiation.trusted(kind="after", after=stmt.after.name)
        self.scope.lets = {}
        for stmt in _statements(decl, ast.Let):
            clash = stmt.name.name in self.scope.lets or stmt.name.name in self.scope.objects or (self.scope.robot and stmt.name.name == self.scope.robot.name)
            if clash:
                self.diagnostics.append(codes.DUPLICATE_DEFINITION.at(stmt.name.span, f"`let {stmt.name.name}` shadows an existing name"))
                continue
            # A `let` that fails to lower stays bound (to None), so its uses do not report it again.
            value = self.lowerer.any(stmt.value)
            self.scope.lets[stmt.name.name] = value if isinstance(value, Entity) else self.bounded(value, stmt.value.span)
        success = None
        for stmt in _statements(decl, ast.Success)[:1]:
            success = self.predicate("success", stmt.predicate, stmt.dwell, stmt.span)
        failures: list[ir.Predicate] = []
        seen_failures: dict[str, ast.Failure] = {}
        for stmt in _statements(decl, ast.Failure):
            if stmt.name.name in seen_failures:
                self.diagnostics.append(codes.DUPLICATE_DEFINITION.at(stmt.name.span, f"failure `{stmt.name.name}` is defined twice"))
                continue
            seen_failures[stmt.name.name] = stmt
            failure = self.predicate(stmt.name.name, stmt.predicate, stmt.dwell, stmt.span)
            if failure is not None:
                failures.append(failure)
        terms = self.terms(decl, success)
        timeout, timeout_steps = DEFAULT_TIMEOUT, round(DEFAULT_TIMEOUT / self.ctrl_dt)
        for stmt in _statements(decl, ast.Timeout)[:1]:
            duration = self.duration(stmt.value, "`timeout`")
            if duration is not None and duration[0] > 0:
                timeout, timeout_steps = duration
            elif duration is not None:
                self.diagnostics.append(codes.INVALID_VALUE.at(stmt.value.span, "`timeout` must be positive"))
        observe: list[str] = []
        for stmt in _statements(decl, ast.Observe)[:1]:
            for item in stmt.names:
                if item.name in self.scope.broken_objects:
                    continue
                if item.name not in self.scope.objects:
                    self.lowerer._unknown(codes.UNKNOWN_NAME, item.span, f"unknown object `{item.name}`", item.name, list(self.scope.objects))
                else:
                    observe.append(item.name)
        if not _statements(decl, ast.Observe):
            observe = _objects_used(terms, success, failures, list(self.scope.objects))
        train_decl = next((s.train for s in _statements(decl, ast.SkillTrain)), None)
        self.scope.lets = {}
        if level is None:
            return None
        return ir.Skill.trusted(
            name=name,
            level=level,
            parent=parents.get(name),
            children=tuple(children),
            init=init,
            observe=tuple(observe),
            terms=tuple(terms),
            success=success,
            failures=tuple(failures),
            timeout=timeout,
            timeout_steps=timeout_steps,
            train=self.train(train_decl, global_train),
            span=decl.span,
        )

    def bounded(self, expr: ir.Expr | None, span: Span) -> ir.Expr | None:
        """`expr`, or None (and GH006) when it is too deep or too large once `let`s are substituted
        and comparison chains expanded: the passes after this recurse over it."""
        if expr is None:
            return None
        nodes, depth = self.measures.of(expr)
        if depth > limits.MAX_TREE_DEPTH:
            problem = f"nested more than {limits.MAX_TREE_DEPTH} levels deep"
        elif nodes > limits.MAX_EXPRESSION_NODES:
            problem = f"made of more than {limits.MAX_EXPRESSION_NODES:,} nodes"
        else:
            return expr
        self.diagnostics.append(
            LIMIT_EXCEEDED.at(
                span, f"this expression is {problem} once `let`s are substituted and comparison chains expanded",
                help="each use of a `let` copies its expression, and `a < b < c` is `a < b and b < c`: "
                "build it from fewer, shallower parts",
            )
        )
        return None

    def predicate(self, name: str, node: ast.Expr, dwell_node: ast.Expr | None, span: Span) -> ir.Predicate | None:
        expr = self.bounded(self.lowerer.predicate(node), node.span)
        dwell, dwell_steps = 0.0, 0
        if dwell_node is not None:
            duration = self.duration(dwell_node, "a `for` dwell")
            if duration is not None:
                dwell, dwell_steps = duration
        if expr is None:
            return None
        return ir.Predicate.trusted(name=name, expr=expr, dwell=dwell, dwell_steps=dwell_steps, span=span)

    def terms(self, decl: ast.SkillDecl, success: ir.Predicate | None) -> list[ir.Term]:
        items = [item for reward in _statements(decl, ast.Reward)[:1] for item in reward.items]
        if len(items) > limits.MAX_TERMS_PER_SKILL:
            self.diagnostics.append(LIMIT_EXCEEDED.at(items[limits.MAX_TERMS_PER_SKILL].span, f"more than {limits.MAX_TERMS_PER_SKILL} reward terms in one skill"))
            items = items[: limits.MAX_TERMS_PER_SKILL]
        terms: list[ir.Term] = []
        names: dict[str, Span] = {}
        for item in items:
            if isinstance(item, ast.AutoShape):
                term = self.auto_shape(item, success)
            else:
                if item.name.name in names:
                    self.diagnostics.append(
                        codes.DUPLICATE_DEFINITION.at(item.name.span, f"term `{item.name.name}` is defined twice",
                                                      labels=(_label(names[item.name.name], "first defined here"),))
                    )
                    continue
                names[item.name.name] = item.name.span
                term = self.term(item)
            if term is not None:
                terms.append(term)
        return terms

    def modifiers(self, item, value_dim) -> dict | None:
        mods = _fields(self.lowerer, item.modifiers, ("weight", "scale", "clip", "when"), "a reward term")
        out = {"weight": 1.0, "scale": 1.0, "clip": None, "when": None}
        ok = True
        if "weight" in mods:
            value = self.lowerer.constant(mods["weight"].value, "`weight`", DIMENSIONLESS)
            weight = _positive(self.lowerer, value, "a term's `weight`", mods["weight"].value.span)
            if weight is None:
                ok = False
            else:
                out["weight"] = weight
        if "scale" in mods:
            value = self.lowerer.constant(mods["scale"].value, "`scale`", None)
            scale = _positive(self.lowerer, value, "`scale`", mods["scale"].value.span)
            if scale is None:
                ok = False
            else:
                out["scale"] = scale
                out["scale_dim"] = value.type.dimension
        if "clip" in mods:
            value = self.lowerer.constant(mods["clip"].value, "`clip`", DIMENSIONLESS, "vector")
            if value is None:
                ok = False
            elif len(value.value) != 2 or value.value[0] >= value.value[1]:
                self.diagnostics.append(codes.INVALID_VALUE.at(mods["clip"].value.span, "`clip` takes `[lo, hi]` with lo < hi (after `scale`, so dimensionless)"))
                ok = False
            else:
                out["clip"] = tuple(value.value)
        if "when" in mods:
            gate = self.bounded(self.lowerer.predicate(mods["when"].value), mods["when"].value.span)
            if gate is None:
                ok = False
            out["when"] = gate
        out["mods"] = mods
        return out if ok else None

    def term(self, item: ast.Term) -> ir.Term | None:
        value = self.lowerer.number(item.value, f"the value of term `{item.name.name}`")
        if value is not None and value.type.kind != "scalar":
            self.diagnostics.append(
                codes.SHAPE_MISMATCH.at(item.value.span, f"a reward term must be a scalar, found {value.type.describe()}",
                                        help="take a component (`.x`), `norm(...)` or `sum_sq(...)`")
            )
            value = None
        value = self.bounded(value, item.value.span)
        mods = self.modifiers(item, value.type.dimension if value else None)
        if value is None or mods is None:
            return None
        scale_dim = mods.get("scale_dim", DIMENSIONLESS)
        if value.type.dimension != scale_dim and not is_zero_literal(value):
            from genhrl_dsl.check.units import describe

            where = mods["mods"]["scale"].value.span if "scale" in mods["mods"] else item.value.span
            self.diagnostics.append(
                codes.TERM_NOT_DIMENSIONLESS.at(
                    where,
                    f"term `{item.name.name}` is in {describe(value.type.dimension)}"
                    + (f" but its scale is in {describe(scale_dim)}" if "scale" in mods["mods"] else " and has no `scale`"),
                    help=f"add `scale 1 {describe(value.type.dimension)}` (the value that counts as 1)" if "scale" not in mods["mods"] else "give the scale the unit of the value",
                )
            )
            return None
        return ir.Term.trusted(
            name=item.name.name,
            kind=item.term_kind,
            sign=-1 if item.term_kind == "penalty" else 1,
            weight=mods["weight"],
            scale=mods["scale"],
            clip=mods["clip"],
            when=mods["when"],
            value=value,
            span=item.span,
        )

    def auto_shape(self, item: ast.AutoShape, success: ir.Predicate | None) -> ir.Term | None:
        mods = self.modifiers(item, DIMENSIONLESS)
        if success is None:
            self.diagnostics.append(codes.MISSING_FIELD.at(item.span, "`auto_shape` derives a term from the skill's `success`, which is missing"))
            return None
        if mods is None:
            return None
        if "scale" in mods["mods"]:
            self.diagnostics.append(codes.MISPLACED_FIELD.at(mods["mods"]["scale"].key.span, "`auto_shape` normalises each comparison itself; `scale` has no effect"))
        return ir.Term.trusted(
            name="auto_shape",
            kind="shape",
            sign=1,
            weight=mods["weight"],
            scale=1.0,
            clip=mods["clip"],
            when=mods["when"],
            value=robustness(success.expr),
            derived_from_success=True,
            span=item.span,
        )

    # ------------------------------------------------------------ program

    def build(self) -> ir.Program | None:
        header = self.modules[0].header
        robot = self.robot()
        scene = self.scene()
        trains = self.items(ast.TrainDecl)
        for extra in trains[1:]:
            self.diagnostics.append(codes.DUPLICATE_FIELD.at(extra.span, "a spec has one top-level `train` block"))
        global_train = self.train(trains[0] if trains else None, None)
        if robot is None:
            return None
        skills = self.skills(global_train)
        if sum(self.measures.of(expr)[0] for skill in skills for expr in _skill_expressions(skill)) > limits.MAX_EXPRESSION_NODES:
            self.diagnostics.append(LIMIT_EXCEEDED.at(self.modules[0].span, f"the program has more than {limits.MAX_EXPRESSION_NODES:,} expression nodes"))
            return None
        roots = tuple(s.name for s in skills if s.parent is None)
        return ir.Program.trusted(
            language_version=header.version if header else "",
            sources=tuple(m.span.file for m in self.modules),
            robot=robot,
            scene=scene,
            skills=tuple(skills),
            roots=roots,
            training_order=training_order(skills, roots),
            train=global_train,
        )


_FIELD_HELP = {
    "size": "e.g. `size [0.3, 5.0, 0.5] m;` (full extents along x, y, z)",
    "radius": "e.g. `radius 0.2 m;`",
    "length": "e.g. `length 1.0 m;`",
    "pos": "e.g. `pos [3.0, 0, 0.25] m;` (the centre, in world coordinates)",
    "mass": "e.g. `mass 5 kg;`",
}

_KEYWORD = {
    ast.Children: "children", ast.Init: "init", ast.Observe: "observe", ast.Reward: "reward",
    ast.Success: "success", ast.Timeout: "timeout", ast.SkillTrain: "train",
}


def _statements(decl: ast.SkillDecl, kind: type) -> list:
    return [stmt for stmt in decl.body if isinstance(stmt, kind)]


def _skill_expressions(skill: ir.Skill):
    for term in skill.terms:
        yield term.value
        if term.when is not None:
            yield term.when
    if skill.success is not None:
        yield skill.success.expr
    for failure in skill.failures:
        yield failure.expr


def _objects_used(terms, success, failures, objects: list[str]) -> list[str]:
    """Default `observe`: the free objects the skill's terms and predicates read, in scene order."""
    used: set[str] = set()
    exprs = [t.value for t in terms] + [t.when for t in terms if t.when is not None]
    exprs += ([success.expr] if success else []) + [f.expr for f in failures]
    for expr in exprs:
        for node in walk(expr):
            if isinstance(node, ir.State) and node.quantity.startswith("object_"):
                used.add(node.target)
            elif isinstance(node, ir.Contact) and node.other != "floor":
                used.add(node.other)
    return [name for name in objects if name in used]
