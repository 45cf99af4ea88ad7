"""The paper's generation pipeline, with the compiler in the loop instead of a critic prompt.

Stage 1 (plan) asks for the scene and the skill hierarchy; stage 2 asks, skill by skill in
training order (children before parents), for each skill's whole block; a last stage repairs
the assembled spec as a whole if cross-skill checks still object. Every answer is parsed and
checked at once, the checker's safe fixes are applied, and what remains goes back to the model
as JSON diagnostics, for a bounded number of rounds. The best attempt of each stage (fewest
errors, then fewest warnings) is kept, so a failed run still leaves something to inspect.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from genhrl_dsl.check import CheckResult, check_text
from genhrl_dsl.diagnostics.fixes import apply_edits, safe_edits
from genhrl_dsl.diagnostics import Diagnostic, Severity
from genhrl_dsl.diagnostics.render import render_json
from genhrl_dsl.llm import prompts
from genhrl_dsl.llm.grammar import Vocabulary, skill_grammar, spec_grammar
from genhrl_dsl.llm.providers import ChatModel, Message
from genhrl_dsl.robots import RobotTables
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.parser import parse_text

PENDING_AFTER_PLAN = frozenset({"GH301", "GH506"})
"""Missing reward / success: expected of a plan, whose skills get their bodies in stage 2."""
MAX_FIX_PASSES = 3


@dataclass
class Round:
    prompt: str
    response: str
    fragment: str
    diagnostics: list[dict]
    auto_fixed: list[str]
    input_tokens: int | None
    output_tokens: int | None
    attempts: int
    retry_waits_s: list[float]
    seconds: float


@dataclass
class StageRecord:
    stage: str
    rounds: list[Round] = field(default_factory=list)
    clean: bool = False


@dataclass
class Generation:
    spec: str
    check: CheckResult
    stages: list[StageRecord]

    @property
    def clean(self) -> bool:
        return not self.check.errors and self.check.program is not None


@dataclass(frozen=True)
class Settings:
    task: str
    spec_name: str
    """The file name diagnostics refer to (the output's name)."""
    spec_dir: Path
    robot_name: str = "g1"
    robot_binding: str = "unitree_g1"
    repair_rounds: int = 3
    constrain: bool = False


def generate(model: ChatModel, tables: RobotTables, settings: Settings) -> Generation:
    system = prompts.system_prompt(tables, settings.robot_binding, settings.task)
    members = tuple(tables.bodies) + tuple(tables.sites) + tuple(tables.joints) + tuple(tables.aliases)
    stages: list[StageRecord] = []

    plan_grammar = spec_grammar(Vocabulary(members=members)) if settings.constrain else None
    plan, record = _run_stage(
        model, system, prompts.plan_prompt(settings.task, settings.robot_name, settings.robot_binding),
        Assembly.whole(), _plan_owns, plan_grammar, "the plan", settings,
    )
    stages.append(record)
    module = parse_text(plan, settings.spec_name).module
    if module is None or not record.clean:
        return Generation(plan, _check(plan, settings), stages)

    skills = [item for item in module.items if isinstance(item, ast.SkillDecl)]
    objects = tuple(o.name.name for item in module.items if isinstance(item, ast.SceneDecl) for o in item.objects)
    aliases = tuple(a.name.name for item in module.items if isinstance(item, ast.RobotDecl) for a in item.aliases)
    vocabulary = Vocabulary(tuple(s.name.name for s in skills), objects, members + aliases)
    assembly = Assembly.from_plan(plan, skills)
    for place in skill_places(skills):
        grammar = skill_grammar(place.name, place.level, vocabulary) if settings.constrain else None
        part = assembly.part(place.name)
        block, record = _run_stage(
            model, system, prompts.skill_prompt(place, assembly.text()), part, _owns_block, grammar,
            f"the block of skill `{place.name}`", settings,
        )
        assembly = assembly.with_block(place.name, block)
        stages.append(record)

    spec = assembly.text()
    result = _check(spec, settings)
    if result.errors:
        final_grammar = spec_grammar(vocabulary) if settings.constrain else None
        first = prompts.final_prompt(spec) + "\n\n" + prompts.repair_prompt(_feedback(result.diagnostics, result), "the whole spec")
        spec, record = _run_stage(model, system, first, Assembly.whole(), _owns_all, final_grammar, "the whole spec", settings)
        stages.append(record)
        result = _check(spec, settings)
    return Generation(spec, result, stages)


def skill_places(skills: list[ast.SkillDecl]) -> list[prompts.SkillPlace]:
    """Every planned skill with its place, in training order: depth first, children before parents."""
    by_name = {s.name.name: s for s in skills}
    children = {name: tuple(c.name for stmt in s.body if isinstance(stmt, ast.Children) for c in stmt.names) for name, s in by_name.items()}
    parent = {child: name for name, kids in children.items() for child in kids}
    order: list[str] = []

    def visit(name: str) -> None:
        if name in order or name not in by_name:
            return
        order.append(name)
        for child in children[name]:
            visit(child)
        order.remove(name)
        order.append(name)

    for name in by_name:
        if name not in parent:
            visit(name)
    order += [name for name in by_name if name not in order]
    places = []
    for name in order:
        siblings = children.get(parent.get(name, ""), ())
        index = siblings.index(name) if name in siblings else -1
        places.append(prompts.SkillPlace(
            name, _level(by_name[name]),
            parent.get(name), children[name],
            siblings[index - 1] if index > 0 else None,
            siblings[index + 1] if 0 <= index < len(siblings) - 1 else None,
        ))
    return places


def _level(skill: ast.SkillDecl) -> int:
    return int(skill.level.value)


@dataclass(frozen=True)
class Assembly:
    """The spec as fixed text around replaceable skill blocks; a part knows where its block lands."""

    segments: tuple[str, ...]
    """Text before the first block, between blocks, after the last: one more than `blocks`."""
    blocks: tuple[tuple[str, str], ...]
    """(skill name, block text) in file order."""
    focus: str | None = None

    @staticmethod
    def whole() -> "Assembly":
        return Assembly(("",), ())

    @staticmethod
    def from_plan(plan: str, skills: list[ast.SkillDecl]) -> "Assembly":
        segments, blocks, position = [], [], 0
        for skill in sorted(skills, key=lambda s: s.span.start):
            segments.append(plan[position:skill.span.start])
            blocks.append((skill.name.name, plan[skill.span.start:skill.span.end]))
            position = skill.span.end
        segments.append(plan[position:])
        return Assembly(tuple(segments), tuple(blocks))

    def part(self, name: str) -> "Assembly":
        return Assembly(self.segments, self.blocks, name)

    def with_block(self, name: str, text: str) -> "Assembly":
        return Assembly(self.segments, tuple((n, text.strip() if n == name else b) for n, b in self.blocks), self.focus)

    def text(self) -> str:
        return self.assemble(None)[0]

    def assemble(self, fragment: str | None) -> tuple[str, int]:
        """The whole spec with `fragment` as the focused block (or the whole text), and its offset."""
        if not self.blocks:
            return (fragment if fragment is not None else self.segments[0]), 0
        pieces, offset = [], 0
        for segment, (name, block) in zip(self.segments, self.blocks):
            pieces.append(segment)
            if name == self.focus and fragment is not None:
                offset = sum(map(len, pieces))
                block = fragment.strip()
            pieces.append(block)
        pieces.append(self.segments[-1])
        return "".join(pieces), offset


Owner = Callable[[Diagnostic, int, int], bool]
"""Whether a stage must answer for a diagnostic, given where its text starts and how long it is."""


def _owns_block(diagnostic: Diagnostic, offset: int, length: int) -> bool:
    return diagnostic.span is None or offset <= diagnostic.span.start < offset + max(length, 1)


def _plan_owns(diagnostic: Diagnostic, offset: int, length: int) -> bool:
    return diagnostic.code not in PENDING_AFTER_PLAN


def _owns_all(diagnostic: Diagnostic, offset: int, length: int) -> bool:
    return True


def _run_stage(
    model: ChatModel, system: str, first_prompt: str, assembly: Assembly,
    owns: Owner, grammar: str | None, what: str, settings: Settings,
) -> tuple[str, StageRecord]:
    record = StageRecord(what)
    messages: list[Message] = [{"role": "user", "content": first_prompt}]
    best: tuple[tuple[int, int], str] | None = None
    for _ in range(settings.repair_rounds + 1):
        started = time.monotonic()
        completion = model(system, messages, grammar)
        fragment = prompts.extract_spec(completion.text)
        fragment, result, fixed, offset = _checked_with_fixes(fragment, assembly, settings)
        length = len(fragment.strip()) if assembly.focus else len(fragment)
        mine = [d for d in result.diagnostics if d.severity is not Severity.NOTE and owns(d, offset, length)]
        record.rounds.append(Round(
            messages[-1]["content"], completion.text, fragment, _diagnostic_dicts(mine, result), fixed,
            completion.input_tokens, completion.output_tokens, completion.attempts, list(completion.waits_s),
            round(time.monotonic() - started, 3),
        ))
        errors = sum(d.severity is Severity.ERROR for d in mine)
        score = (errors, len(mine) - errors)
        if best is None or score < best[0]:
            best = (score, fragment)
        if not mine:
            break
        messages += [
            {"role": "assistant", "content": completion.text},
            {"role": "user", "content": prompts.repair_prompt(_feedback(mine, result), what)},
        ]
    record.clean = best[0][0] == 0
    return best[1], record


def _checked_with_fixes(fragment: str, assembly: Assembly, settings: Settings):
    """Check the fragment in place; apply the checker's SAFE fixes that fall inside it, re-check."""
    fixed: list[str] = []
    for _ in range(MAX_FIX_PASSES):
        spec, offset = assembly.assemble(fragment)
        result = _check(spec, settings)
        base = offset if assembly.focus else 0
        length = len(fragment.strip()) if assembly.focus else len(fragment)
        edits = [
            e for e in safe_edits(result.diagnostics).get(settings.spec_name, [])
            if base <= e.span.start and e.span.end <= base + length
        ]
        if not edits:
            return fragment, result, fixed, offset
        codes = [d.code for d in result.diagnostics if d.fix and any(e in edits for e in d.fix.edits)]
        fixed += codes
        shifted = [e.model_copy(update={"span": e.span.model_copy(update={"start": e.span.start - base, "end": e.span.end - base})}) for e in edits]
        fragment = apply_edits(fragment.strip() if assembly.focus else fragment, shifted)
    spec, offset = assembly.assemble(fragment)
    return fragment, _check(spec, settings), fixed, offset


def _check(spec: str, settings: Settings) -> CheckResult:
    return check_text(spec, settings.spec_name, spec_dir=settings.spec_dir)


def _feedback(diagnostics: list[Diagnostic], result: CheckResult) -> str:
    return render_json(diagnostics, result.sources).strip()


def _diagnostic_dicts(diagnostics: list[Diagnostic], result: CheckResult) -> list[dict]:
    import json

    return json.loads(render_json(diagnostics, result.sources))["diagnostics"]
