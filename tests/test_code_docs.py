"""Every diagnostic code's documentation (`genhrlc explain CODE`): its fixed sections, and an
example that really produces the code next to a fix that really does not.

A doc has the sections `## What it does`, `## Why is this bad`, `## Example` and `## Use instead`
in that order (an optional `## Fix safety` may follow), each with a ```-fenced fragment under
the last two. The fragments of every check-stage code are checked by placing them, unchanged,
into a small clean spec:

- a fragment that starts with the `genhrl` header is a whole spec and is checked as it stands,
  and so is GH004's Example, the start of a file that lacks the header;
- otherwise each of its declarations and statements goes where it belongs and replaces the
  spec's own of the same kind and name: the header and the robot, `object`s into the scene,
  `skill`s, and loose skill statements and reward terms into the primitive skill `walk`; a
  fragment that declares skills gets the task `course` around `walk` and `jump` as well;
- inside a `skill` or `reward` block, `...` stands for the rest of the spec's block of that
  name, so `skill course level 2 { ... }` changes only the level of `course`;
- a scene object of `LIBRARY` that the result names but does not declare is added to the scene.

The Example must produce its code. The Use instead must not, and must check clean apart from
the layout lint (GH704), since the spec around a fragment is assembled, not formatted, and an
unused-object lint (GH701) on an object the fragment declares: a fragment that shows a
declaration does not show its uses.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import pytest

from genhrl_dsl.check import check_text
from genhrl_dsl.check.catalogue import load_all
from genhrl_dsl.compile import codes as compile_codes
from genhrl_dsl.diagnostics import CodeInfo
from test_golden import NOT_FROM_A_FILE

SECTIONS = ("## What it does", "## Why is this bad", "## Example", "## Use instead")
OPTIONAL_SECTIONS = ("## Fix safety",)
FORMAT_CODE = "GH704"
UNUSED_OBJECT = "GH701"
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```\s*$", re.S | re.M)

BASE_SPEC = """genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }

scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
}

skill walk level 0 {
  reward {
    main approach = -abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) scale 1 m clip [-4, 0];
    shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
    penalty effort = sum_sq(g1.action) weight 0.01;
  }
  success abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) < 0.15 m
      and abs(g1.pelvis.pos.y - low_wall.pos.y) < 0.3 m
      and g1.pelvis.pos.z > 0.6 m
      for 1 s;
  timeout 10 s;
}
"""

HIERARCHY_SKILLS = """
skill course level 1 {
  children [walk, jump];
}

skill jump level 0 {
  init after walk;
  reward {
    main cross = g1.pelvis.pos.x - (low_wall.back.x + 0.5 m) scale 1 m clip [-2, 0];
  }
  success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m and upright(g1, 20 deg)
      for 1 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  timeout 6 s;
}
"""
"""Added to the base spec when a fragment declares skills: a task `course` running `walk`, `jump`."""

LIBRARY = {
    "ball": "object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }",
    "block": "object block : box { size [0.5, 0.5, 0.5] m; pos [9, 0, 0.25] m; static; }",
}
"""Objects that fragments may name without declaring them."""

STARTS_A_FILE = {"GH004"}
"""Codes whose Example is a whole file although it has no header."""

SUBJECT = "walk"
ELLIPSIS = "..."
FILE_KEYS = ("header", "robot", "scene", "skill", "train")
TERM_KEYS = ("main", "term", "auto_shape")
BLOCKS = ("scene", "skill", "reward")


# ---------------------------------------------------------------- reading fragments


@dataclass(frozen=True)
class Part:
    """One declaration or statement of a fragment, with the comments around it."""

    text: str

    @property
    def code(self) -> str:
        """The text without its comments."""
        return re.sub(r"//[^\n]*", "", self.text).strip()

    @property
    def key(self) -> tuple[str, ...]:
        words = re.findall(r"[A-Za-z_][A-Za-z0-9_]*|\.\.\.", self.code)
        first = words[0] if words else ""
        if first == ELLIPSIS:
            return (ELLIPSIS,)
        if first == "genhrl":
            return ("header",)
        if first == "main":
            return ("main",)
        if first in ("shape", "penalty"):
            return ("term", words[1])
        if first in ("object", "skill", "failure", "let"):
            return (first, words[1])
        if first in ("robot", "scene", "train", "reward", "auto_shape", "success", "timeout", "init", "observe", "children"):
            return (first,)
        raise AssertionError(f"cannot place this fragment part in a spec: {self.text!r}")

    def block(self) -> tuple[str, list["Part"], str]:
        """A block's head (up to `{`), the parts inside it, and what follows its `}`."""
        opening = _outside_comments(self.text).index("{")
        closing = _outside_comments(self.text).rindex("}")
        return self.text[: opening + 1], parts(self.text[opening + 1 : closing]), self.text[closing + 1 :]


def _outside_comments(text: str) -> str:
    """`text` with its comments blanked (offsets unchanged)."""
    return re.sub(r"//[^\n]*", lambda match: " " * len(match.group()), text)


def parts(text: str) -> list[Part]:
    """The top-level parts of a fragment: each ends at `;` or at the `}` closing its block, with
    a trailing comment on the same line; `...` is a part of its own."""
    found: list[Part] = []
    plain = _outside_comments(text)
    start = depth = index = 0

    def cut(end: int) -> None:
        nonlocal start
        if text[start:end].strip():
            found.append(Part(text[start:end].strip()))
        start = end

    while index < len(plain):
        char = plain[index]
        if depth == 0 and plain.startswith(ELLIPSIS, index):
            cut(index)
            index += len(ELLIPSIS)
            cut(index)
            continue
        depth += {"{": 1, "}": -1}.get(char, 0)
        index += 1
        if depth == 0 and char in ";}":
            line_end = text.find("\n", index)
            line_end = len(text) if line_end < 0 else line_end
            if not plain[index:line_end].strip():
                index = line_end
            cut(index)
    cut(len(text))
    return found


def fenced(section: str) -> str | None:
    match = FENCE.search(section)
    return match.group(1) if match else None


# ---------------------------------------------------------------- placing fragments


def merged(base: list[Part], given: list[Part], *, inherit: bool) -> list[Part]:
    """`given` over `base`: with `inherit`, the base's parts of a kind and name that `given`
    also has are replaced by those of `given` and the others kept; without it, only `given`."""
    counterparts = {}
    for part in base:
        counterparts.setdefault(part.key, part)
    resolved = [_resolved(part, counterparts.get(part.key)) for part in given]
    if not inherit:
        return resolved
    replacing = {}
    for part in resolved:
        replacing.setdefault(part.key, []).append(part)
    result, placed = [], set()
    for part in base:
        if part.key not in replacing:
            result.append(part)
        elif part.key not in placed:
            result += replacing[part.key]
            placed.add(part.key)
    return result + [part for key, group in replacing.items() if key not in placed for part in group]


def _resolved(part: Part, counterpart: Part | None) -> Part:
    """A `skill`, `reward` or `scene` block with its `...` filled in from the base's block."""
    if part.key[0] not in BLOCKS:
        return part
    head, inner, tail = part.block()
    inherit = any(item.key == (ELLIPSIS,) for item in inner)
    assert counterpart is not None or not inherit, f"`...` in {head!r}, which the base spec does not have"
    base_inner = counterpart.block()[1] if counterpart is not None else []
    given = [item for item in inner if item.key != (ELLIPSIS,)]
    return _block(head, merged(base_inner, given, inherit=inherit), tail)


def _block(head: str, inner: list[Part], tail: str = "") -> Part:
    body = "\n".join(part.text for part in inner)
    return Part(f"{head}\n{body}\n}}{tail}")


def spec_around(fragment: str, *, hierarchy: bool, whole: bool = False) -> str:
    """The spec that the module docstring describes, with `fragment` placed in it (`whole`:
    the fragment is a spec of its own)."""
    given = parts(fragment)
    if whole or (given and given[0].key == ("header",)):
        return fragment
    base = parts(BASE_SPEC + (HIERARCHY_SKILLS if hierarchy else ""))
    scene = next(part for part in base if part.key == ("scene",))
    walk = next(part for part in base if part.key == ("skill", SUBJECT))
    reward = next(part for part in walk.block()[1] if part.key == ("reward",))
    objects = [part for part in given if part.key[0] == "object"]
    terms = [part for part in given if part.key[0] in TERM_KEYS]
    statements = [part for part in given if part.key[0] not in FILE_KEYS + ("object",) + TERM_KEYS]
    top = [part for part in given if part.key[0] in FILE_KEYS]
    if objects:
        top.append(_block(scene.block()[0], objects + [Part(ELLIPSIS)]))
    if statements or terms:
        assert ("skill", SUBJECT) not in {part.key for part in top}, "loose statements beside `skill walk`"
        reward_part = [_block(reward.block()[0], terms + [Part(ELLIPSIS)])] if terms else []
        top.append(_block(walk.block()[0], statements + reward_part + [Part(ELLIPSIS)]))
    spec = "\n\n".join(part.text for part in merged(base, top, inherit=True)) + "\n"
    return _with_library_objects(spec)


def _with_library_objects(spec: str) -> str:
    code = re.sub(r"//[^\n]*", "", spec)
    declared = set(re.findall(r"\bobject\s+(\w+)", code))
    wanted = [text for name, text in LIBRARY.items() if name not in declared and re.search(rf"\b{name}\b", code)]
    if not wanted:
        return spec
    head = re.search(r"^scene \w+ \{\n", spec, re.M)
    return spec[: head.end()] + "".join(f"  {text}\n" for text in wanted) + spec[head.end() :]


# ---------------------------------------------------------------- the codes


def documented_codes() -> list[CodeInfo]:
    """Every registered code: the checker's (`load_all`) and the scene compiler's."""
    compiler = [value for value in vars(compile_codes).values() if isinstance(value, CodeInfo)]
    by_code = {info.code: info for info in [*load_all(), *compiler]}
    return [by_code[code] for code in sorted(by_code)]


CODES = documented_codes()
CHECKED = [info for info in CODES if info.category not in ("compile", "test") and info.code not in NOT_FROM_A_FILE]


def sections(doc: str) -> dict[str, str]:
    found = {}
    for match in re.finditer(r"^(## [^\n]+)\n(.*?)(?=^## |\Z)", doc, re.S | re.M):
        found[match.group(1)] = match.group(2)
    return found


def examples(info) -> tuple[str, str]:
    found = sections(info.doc)
    return fenced(found["## Example"]), fenced(found["## Use instead"])


def _declares_skills(fragment: str) -> bool:
    return any(part.key[0] == "skill" for part in parts(fragment))


def placed(info) -> tuple[str, str]:
    """The specs around the Example and the Use instead, each holding every statement of its
    fragment word for word."""
    example, fix = examples(info)
    hierarchy = _declares_skills(example) or _declares_skills(fix)
    specs = spec_around(example, hierarchy=hierarchy, whole=info.code in STARTS_A_FILE), spec_around(fix, hierarchy=hierarchy)
    for fragment, spec in zip((example, fix), specs):
        missing = [leaf for leaf in _leaves(parts(fragment)) if leaf not in spec]
        assert not missing, f"{info.code}: the placed spec lost {missing}"
    return specs


def _leaves(found: list[Part]) -> list[str]:
    """The statements and declarations of a fragment, inside its `skill`, `reward` and `scene` blocks."""
    leaves = []
    for part in found:
        if part.key[0] in BLOCKS:
            leaves += _leaves(part.block()[1])
        elif part.key != (ELLIPSIS,):
            leaves.append(part.text)
    return leaves


def _report(spec: str, diagnostics) -> str:
    lines = [f"{d.code} {d.span.line if d.span else '-'}: {d.message}" for d in diagnostics]
    return "\n".join(lines) + "\n--- in ---\n" + spec


# ---------------------------------------------------------------- tests


def test_the_registry_is_complete() -> None:
    names = {info.code for info in CODES}
    assert {"GH001", "GH101", "GH201", "GH301", "GH401", "GH501", "GH601", "GH701", "GH801"} <= names
    assert len(CHECKED) > 60


@pytest.mark.parametrize("info", CODES, ids=lambda info: info.code)
def test_doc_has_the_sections_in_order(info) -> None:
    headings = re.findall(r"^## [^\n]+", info.doc, re.M)
    assert tuple(headings[: len(SECTIONS)]) == SECTIONS, headings
    assert all(heading in OPTIONAL_SECTIONS for heading in headings[len(SECTIONS) :]), headings
    found = sections(info.doc)
    assert all(found[heading].strip() for heading in headings), "an empty section"
    assert fenced(found["## Example"]) and fenced(found["## Use instead"]), "Example and Use instead need a ``` fragment"
    assert len(info.doc.splitlines()) <= 36, "keep a doc short"


@pytest.mark.parametrize("info", CODES, ids=lambda info: info.code)
def test_summary_is_one_sentence(info) -> None:
    summary = info.summary
    assert "\n" not in summary, summary
    assert summary.endswith("."), summary
    assert re.match(r"[A-Z`]", summary), summary
    assert not re.search(r"(?<!e\.g)(?<!i\.e)[.!?;]\s+\S", summary), summary


def test_the_fragment_wrapper_keeps_fragments_verbatim() -> None:
    fragment = "object crate : box { size [0.5, 0.5, 0.5] m; pos [6, 2, 0.25] m; static; }   // a crate\nsuccess g1.pelvis.pos.x > 3 m for 1 s;"
    spec = spec_around(fragment, hierarchy=False)
    assert all(part.text in spec for part in parts(fragment))
    assert spec.count("success") == 1 and "low_wall.front.x - 0.4 m)) scale" in spec
    changed = spec_around("skill course level 2 { ... }", hierarchy=True)
    assert "skill course level 2 {\nchildren [walk, jump];\n}" in changed


@pytest.mark.parametrize("info", CHECKED, ids=lambda info: info.code)
def test_example_produces_its_code(info) -> None:
    spec, _ = placed(info)
    result = check_text(spec, "example.genhrl", lint=True)
    assert info.code in {d.code for d in result.diagnostics}, _report(spec, result.diagnostics)


@pytest.mark.parametrize("info", CHECKED, ids=lambda info: info.code)
def test_use_instead_fixes_it(info) -> None:
    _, spec = placed(info)
    result = check_text(spec, "fixed.genhrl", lint=True)
    shown = {part.key[1] for part in parts(examples(info)[1]) if part.key[0] == "object"}
    left = [d for d in result.diagnostics if not _expected_aside(d, info.code, shown)]
    assert not left, _report(spec, left)


def _expected_aside(diagnostic, code: str, shown_objects: set[str]) -> bool:
    """The layout lint, and an unused-object lint on an object the fragment only declares."""
    if diagnostic.code == code:
        return False
    if diagnostic.code == FORMAT_CODE:
        return True
    return diagnostic.code == UNUSED_OBJECT and any(f"`{name}`" in diagnostic.message for name in shown_objects)
