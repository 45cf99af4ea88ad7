"""The decoding grammar: `grammar/genhrl.lark` rewritten for grammar-constrained decoders.

The parser's grammar ignores whitespace and comments (`%ignore`), which a decoder cannot do: it
must be told where the model may put them. So the grammar is compiled with lark (which expands
`?`, `*`, `[...]` and aliases into plain productions) and re-emitted as a Lark grammar in the
subset that llguidance (behind OpenAI's custom-tool grammars and vLLM's `guidance` back end)
accepts: every production spells out its separators, mandatory between two symbols that could
otherwise fuse into one word (`skill walk`, `0.5 m`), optional elsewhere.

Once names are known they become literal alternatives, so a decoder cannot invent them: skill
names in declarations, `children` and `init after`; object names in `observe`; builtins in calls;
the names after a `.` (the robot's bodies, sites, joints and aliases, and every attribute).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.expressions import (
    COMPONENTS,
    JOINT_ATTRIBUTES,
    OBJECT_ATTRIBUTES,
    PART_ATTRIBUTES,
    ROBOT_ATTRIBUTES,
    SITE_ATTRIBUTES,
)

GRAMMAR_PATH = Path(__file__).resolve().parents[1] / "grammar" / "genhrl.lark"
ATTRIBUTES = tuple(dict.fromkeys(
    ROBOT_ATTRIBUTES + PART_ATTRIBUTES + SITE_ATTRIBUTES + JOINT_ATTRIBUTES + OBJECT_ATTRIBUTES + COMPONENTS
))
_IGNORED = ("WS", "COMMENT")
_WORD = re.compile(r"[A-Za-z0-9_]")


@dataclass(frozen=True)
class Vocabulary:
    """Names known when a stage starts; an empty tuple leaves that kind of name free (NAME)."""

    skills: tuple[str, ...] = ()
    objects: tuple[str, ...] = ()
    members: tuple[str, ...] = ()
    """Names allowed after a `.`: robot parts and aliases; the attributes are always added."""


@dataclass(frozen=True)
class Production:
    origin: str
    symbols: tuple[str, ...]
    alias: str | None


@dataclass(frozen=True)
class _Compiled:
    productions: tuple[Production, ...]
    terminals: dict[str, tuple[str, str]]
    """Terminal name -> ("str" | "re", pattern)."""


@lru_cache(maxsize=1)
def _compiled() -> _Compiled:
    from lark import Lark

    parser = Lark(GRAMMAR_PATH.read_text(encoding="utf-8"), parser="lalr", start="start")
    productions = tuple(
        Production(rule.origin.name, tuple(symbol.name for symbol in rule.expansion), rule.alias)
        for rule in parser.rules
    )
    terminals = {t.name: (t.pattern.type, t.pattern.value) for t in parser.terminals}
    return _Compiled(productions, terminals)


def spec_grammar(vocabulary: Vocabulary = Vocabulary()) -> str:
    """A grammar for a whole spec (the plan stage, the final repair)."""
    return _emit(_restricted(vocabulary), "start")


def skill_grammar(name: str, level: int, vocabulary: Vocabulary = Vocabulary()) -> str:
    """A grammar for exactly one `skill NAME level N { ... }` block (the per-skill stage)."""
    productions = [
        Production(p.origin, _replace(p.symbols, {1: f'"{name}"', 3: f'"{level}"'}), p.alias)
        if p.origin == "skill_decl" else p
        for p in _restricted(vocabulary)
    ]
    return _emit(productions, "skill_decl")


def _replace(symbols: tuple[str, ...], at: dict[int, str]) -> tuple[str, ...]:
    return tuple(at.get(index, symbol) for index, symbol in enumerate(symbols))


def _restricted(vocabulary: Vocabulary) -> list[Production]:
    """The productions with known names in place of NAME, position by position."""
    productions = list(_compiled().productions)
    choices = {
        "known_skill": vocabulary.skills,
        "known_object": vocabulary.objects,
        "known_member": vocabulary.members + ATTRIBUTES if vocabulary.members else (),
        "known_builtin": tuple(BUILTINS),
    }
    chosen = {rule: names for rule, names in choices.items() if names}

    def ref(rule: str) -> str:
        return rule if rule in chosen else "NAME"

    rewritten = []
    for p in productions:
        symbols = p.symbols
        if p.origin == "skill_decl":
            symbols = _replace(symbols, {1: ref("known_skill")})
        elif p.alias == "children":
            symbols = tuple("skill_list" if s == "name_list" else s for s in symbols)
        elif p.alias == "observe":
            symbols = tuple("object_list" if s == "name_list" else s for s in symbols)
        elif p.alias == "init_after":
            symbols = _replace(symbols, {1: ref("known_skill")})
        elif p.alias == "member":
            symbols = _replace(symbols, {2: ref("known_member")})
        elif p.alias == "call":
            symbols = _replace(symbols, {0: ref("known_builtin")})
        elif p.origin == "object_decl":
            symbols = _replace(symbols, {1: ref("known_object")})
        rewritten.append(Production(p.origin, symbols, p.alias))
    rewritten += _name_list_clone(productions, "skill_list", ref("known_skill"))
    rewritten += _name_list_clone(productions, "object_list", ref("known_object"))
    for rule, names in chosen.items():
        rewritten += [Production(rule, (json.dumps(name),), None) for name in names]
    return rewritten


def _name_list_clone(productions: list[Production], new_name: str, element: str) -> list[Production]:
    """`name_list` (and its repetition helper) copied with `element` in place of NAME."""
    helpers = {s for p in productions if p.origin == "name_list" for s in p.symbols if s.startswith("__")}
    renamed = {"name_list": new_name} | {h: f"{new_name}{h}" for h in helpers}
    return [
        Production(renamed[p.origin], tuple(renamed.get(s, element if s == "NAME" else s) for s in p.symbols), None)
        for p in productions if p.origin in renamed
    ]


def _emit(productions: list[Production], start: str) -> str:
    terminals = _compiled().terminals
    edges = _word_edges(productions, terminals)
    names = _rule_names({p.origin for p in productions})
    by_origin: dict[str, list[Production]] = {}
    for p in productions:
        by_origin.setdefault(p.origin, []).append(p)
    reachable = _reachable(by_origin, start)
    lines = [
        "// Derived from grammar/genhrl.lark by genhrl_dsl/llm/grammar.py: explicit whitespace and",
        "// comments, known names as literal alternatives. Do not edit; regenerate.",
        f"start: _ws {names[start]} _ws",
    ]
    for origin in (o for o in by_origin if o in reachable):
        alternatives = []
        for p in by_origin[origin]:
            parts = [_symbol(p.symbols[0], names, terminals)]
            for before, after in zip(p.symbols, p.symbols[1:]):
                fused = edges.ends_word(before) and edges.starts_word(after)
                parts += ["_gap" if fused else "_ws", _symbol(after, names, terminals)]
            alternatives.append(" ".join(parts))
        lines.append(f"{names[origin]}: " + "\n    | ".join(alternatives))
    lines += [
        "_ws: (WS | COMMENT)*",
        "_gap: (WS | COMMENT)+",
        f"WS: {_regex(terminals['WS'][1])}",
        f"COMMENT: {_regex(terminals['COMMENT'][1])}",
    ]
    used = {s for o in reachable for p in by_origin[o] for s in p.symbols}
    for name, (kind, pattern) in terminals.items():
        if name in used and kind == "re" and name not in _IGNORED:
            lines.append(f"{name}: {_regex(pattern)}")
    return "\n".join(lines) + "\n"


def _regex(pattern: str) -> str:
    """A Lark `/regex/` literal: slashes and control characters escaped."""
    escaped = re.sub(r"(?<!\\)/", r"\\/", pattern).replace("\n", "\\n").replace("\t", "\\t").replace("\r", "\\r").replace("\x0c", "\\f")
    return f"/{escaped}/"


def _symbol(symbol: str, names: dict[str, str], terminals: dict[str, tuple[str, str]]) -> str:
    if symbol.startswith('"'):
        return symbol
    if symbol in names:
        return names[symbol]
    kind, pattern = terminals[symbol]
    return json.dumps(pattern) if kind == "str" else symbol


def _rule_names(origins: set[str]) -> dict[str, str]:
    """Lark names starting with `_` are inlined and `__x` are lark's own helpers: give plain names."""
    return {origin: "r_" + origin.lstrip("_") for origin in sorted(origins)}


def _reachable(by_origin: dict[str, list[Production]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        origin = todo.pop()
        if origin in seen:
            continue
        seen.add(origin)
        todo += [s for p in by_origin[origin] for s in p.symbols if s in by_origin]
    return seen


@dataclass(frozen=True)
class _WordEdges:
    first: dict[str, bool]
    last: dict[str, bool]

    def starts_word(self, symbol: str) -> bool:
        return self.first[symbol]

    def ends_word(self, symbol: str) -> bool:
        return self.last[symbol]


def _word_edges(productions: list[Production], terminals: dict[str, tuple[str, str]]) -> _WordEdges:
    """Whether each symbol can begin / end with a word character (a fixpoint over productions)."""
    first: dict[str, bool] = {}
    last: dict[str, bool] = {}
    for name, (kind, pattern) in terminals.items():
        if kind == "str":
            first[name], last[name] = bool(_WORD.match(pattern[0])), bool(_WORD.match(pattern[-1]))
        else:
            first[name] = last[name] = name in ("NAME", "NUMBER")
    for p in productions:
        for symbol in p.symbols:
            if symbol.startswith('"'):
                literal = json.loads(symbol)
                first[symbol], last[symbol] = bool(_WORD.match(literal[0])), bool(_WORD.match(literal[-1]))
    origins = {p.origin for p in productions}
    for origin in origins:
        first.setdefault(origin, False)
        last.setdefault(origin, False)
    changed = True
    while changed:
        changed = False
        for p in productions:
            starts, ends = first[p.symbols[0]], last[p.symbols[-1]]
            if starts and not first[p.origin]:
                first[p.origin] = changed = True
            if ends and not last[p.origin]:
                last[p.origin] = changed = True
    return _WordEdges(first, last)


def llguidance_verdict(grammar: str, text: str) -> str | None:
    """None when llguidance accepts `text` as a complete sentence of `grammar`, else why not.

    Runs offline over a byte-level vocabulary (one token a byte), so it checks the grammar itself,
    independent of any model's tokenizer: what OpenAI's and vLLM's llguidance back ends enforce.
    """
    import llguidance

    matcher = llguidance.LLMatcher(_byte_tokenizer(), grammar, log_level=0)
    if matcher.is_error():
        return matcher.get_error()
    data = text.encode("utf-8")
    if not matcher.consume_tokens(list(data)) or matcher.is_error():
        return _first_line(matcher.get_error())
    if not matcher.is_accepting():
        return "incomplete: the grammar expects more input at the end"
    return None


class _ByteVocabulary:
    eos_token_id = 256
    bos_token_id = None
    tokens = [bytes([b]) for b in range(256)] + [b"<eos>"]
    special_token_ids = [256]

    def __call__(self, data: bytes) -> list[int]:
        return list(data)


@lru_cache(maxsize=1)
def _byte_tokenizer():
    import llguidance

    return llguidance.LLTokenizer(llguidance.TokenizerWrapper(_ByteVocabulary()))


def _first_line(error: str) -> str:
    return error.strip().splitlines()[0] if error.strip() else "rejected"
