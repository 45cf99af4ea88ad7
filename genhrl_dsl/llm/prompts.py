"""The prompts, assembled from the project's own sources so they cannot drift from the compiler.

The system prompt carries the grammar file, the language reference, the builtin table, the
robot's bodies, sites and joints (read from its MJCF), the diagnostic catalogue and one worked
example that is not the requested task. The stage prompts follow the paper: first the scene
and the skill hierarchy, then, per skill, its rewards, success, failures and initiation given
its place in the hierarchy; a repair prompt hands back the checker's JSON diagnostics.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.robots import RobotTables

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
"""`genhrl_dsl/grammar`, `specs` and `examples` link to the top-level folders (package data)."""
GRAMMAR_PATH = PACKAGE_ROOT / "grammar" / "genhrl.lark"
REFERENCE_PATH = PACKAGE_ROOT / "specs" / "LANGUAGE.md"
EXAMPLES: dict[str, tuple[Path, ...]] = {
    "unitree_g1": (
        PACKAGE_ROOT / "specs" / "obstacle_course.genhrl",
        PACKAGE_ROOT / "specs" / "alternate_course.genhrl",
        PACKAGE_ROOT / "examples" / "02_walk_to_wall.genhrl",
    ),
    "point_mass": (
        PACKAGE_ROOT / "examples" / "03_two_level_reach.genhrl",
        PACKAGE_ROOT / "examples" / "04_push_crate_point_mass.genhrl",
        PACKAGE_ROOT / "examples" / "01_reach_point_mass.genhrl",
    ),
}
"""Worked examples per robot binding, in order of preference; the first one that is not the
requested task wins."""
SAME_TASK_OVERLAP = 0.5
_WORDS = re.compile(r"[a-z]+")
_STOPWORDS = frozenset("the a an to of and then it so that into onto over past should robot can".split())
FENCE = re.compile(r"```(?:genhrl)?[ \t]*\n(.*?)```", re.DOTALL)


@dataclass(frozen=True)
class SkillPlace:
    """Where a skill sits in the planned hierarchy: what the per-skill prompt tells the model."""

    name: str
    level: int
    parent: str | None
    children: tuple[str, ...]
    previous_sibling: str | None
    next_sibling: str | None


def system_prompt(tables: RobotTables, robot_binding: str, task: str) -> str:
    example_path = choose_example(task, robot_binding)
    return "\n\n".join((
        "You write task specifications in the `.genhrl` language for hierarchical reinforcement "
        "learning on a simulated robot. You never write Python. Your output is checked by the `genhrlc` "
        "compiler; when it reports diagnostics, fix exactly what they say and keep everything else.",
        "Level numbering: 0 is a primitive skill (it outputs joint targets); a skill at level n > 0 "
        "lists children at level n - 1 in execution order; the task is the single top skill.",
        "# The grammar (Lark, LALR)\n\n```lark\n" + GRAMMAR_PATH.read_text(encoding="utf-8") + "```",
        "# The language reference\n\n" + REFERENCE_PATH.read_text(encoding="utf-8"),
        "# Builtin functions\n\n" + builtin_table(),
        f"# The robot `{robot_binding}`\n\n" + robot_table(tables),
        "# Diagnostics the checker reports\n\n" + catalogue_table(),
        f"# A worked example (a different task: {example_path.name})\n\n```genhrl\n"
        + example_path.read_text(encoding="utf-8") + "```",
        "Answer with exactly one ```genhrl fenced code block and nothing else.",
    ))


def builtin_table() -> str:
    return "\n".join(f"- `{b.signature}`: {b.doc}" for b in BUILTINS.values())


def robot_table(tables: RobotTables) -> str:
    bodies = ", ".join(f"`{name}`" for name in tables.bodies)
    sites = ", ".join(f"`{name}` (on {site.body})" for name, site in tables.sites.items())
    joints = ", ".join(
        f"`{name}`" + (f" [{joint.range[0]:.2f}, {joint.range[1]:.2f}]" if joint.range else "")
        for name, joint in tables.joints.items() if joint.kind != "free"
    )
    aliases = ", ".join(f"`{alias}` = {kind} `{target}`" for alias, (kind, target) in tables.aliases.items())
    return (
        f"Root body `{tables.root_body}` stands {tables.standing_height:.3f} m high at the default pose; "
        f"total mass {tables.total_mass:.1f} kg; {tables.nu} actuators; physics step {tables.timestep:g} s.\n\n"
        f"Bodies: {bodies}.\n\nSites: {sites}.\n\nJoints (range in rad): {joints}.\n\nBuilt-in aliases: {aliases}."
    )


def catalogue_table() -> str:
    from genhrl_dsl.check.catalogue import load_all

    return "\n".join(f"- {c.code} {c.name} ({c.severity.value}): {c.summary}" for c in load_all() if not c.lint_only)


def choose_example(task: str, robot_binding: str) -> Path:
    """The first preferred example of the robot whose described task shares under half its
    words with `task`."""
    wanted = _content_words(task)
    examples = EXAMPLES[robot_binding]
    for path in examples:
        described = _content_words(_leading_comment(path.read_text(encoding="utf-8")))
        overlap = len(wanted & described) / max(1, min(len(wanted), len(described)))
        if overlap < SAME_TASK_OVERLAP:
            return path
    return examples[-1]


def _leading_comment(text: str) -> str:
    lines = []
    for line in text.splitlines():
        if not line.startswith("//"):
            break
        lines.append(line[2:])
    return " ".join(lines)


def _content_words(text: str) -> set[str]:
    return {w for w in _WORDS.findall(text.lower()) if w not in _STOPWORDS and len(w) > 2}


def plan_prompt(task: str, robot_name: str, robot_binding: str) -> str:
    return (
        f"Task: {task}\n\n"
        "Stage 1 of 2: write the scene and the skill hierarchy only. Write the header `genhrl 0.1;`, "
        f"the robot `robot {robot_name} : {robot_binding} {{ ctrl_dt 0.02 s; }}`, one `scene` with every "
        "object the task needs (sizes, positions, masses, `static` or `free`), and every skill as "
        "`skill NAME level N { ... }` containing ONLY its `children [...]`, `init ...;` and `observe [...]` "
        "statements; rewards, success, failures and timeouts come in stage 2. End with a top-level "
        "`train { ... }` block. Use snake_case names that say what each skill does."
    )


def skill_prompt(place: SkillPlace, spec_so_far: str) -> str:
    where = [f"level {place.level}"]
    if place.parent:
        where.append(f"a child of `{place.parent}`")
    if place.previous_sibling:
        where.append(f"runs after `{place.previous_sibling}` (its start states are that skill's success states)")
    if place.next_sibling:
        where.append(f"followed by `{place.next_sibling}`, which starts where this one succeeds")
    if place.children:
        where.append("its children, in order: " + ", ".join(f"`{c}`" for c in place.children))
    return (
        "Stage 2 of 2. The spec so far:\n\n```genhrl\n" + spec_so_far + "```\n\n"
        f"Now write the complete block `skill {place.name} level {place.level} {{ ... }}` and nothing "
        f"else. Its place: {'; '.join(where)}. Keep its `children`, `init` and `observe` statements and "
        "add its `reward` (exactly one `main` term; `shape` and `penalty` terms as needed), its `success` "
        "predicate with a `for` dwell, its `failure` conditions and its `timeout`. Use only bodies and "
        "sites of the robot listed above and objects of the scene; give every physical number its unit."
    )


def repair_prompt(diagnostics_json: str, what: str) -> str:
    return (
        f"`genhrlc check` rejected {what}. Its diagnostics, as JSON:\n\n```json\n{diagnostics_json}\n```\n\n"
        f"Fix every diagnostic and answer with the corrected {what} in full, in one ```genhrl block."
    )


def final_prompt(spec: str) -> str:
    return (
        "The assembled spec:\n\n```genhrl\n" + spec + "```\n\n"
        "It must check clean as a whole."
    )


def extract_spec(response: str) -> str:
    """The text of the first fenced block, else the whole response (a grammar-constrained answer)."""
    match = FENCE.search(response)
    text = match.group(1) if match else response
    return text.strip() + "\n"
