"""Reading a spec and its imports, confined to the project root.

`import "lib/skills.genhrl";` brings another spec's scene objects and skills into the program.
Imports resolve relative to the importing file and must stay inside the project root (by default
the folder of the spec named on the command line): no absolute paths, no `..` out of it, no
symlinks out of it, no cycles, at most `limits.MAX_IMPORT_DEPTH` deep. Reading never raises for a
user's mistake: problems are diagnostics.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from genhrl_dsl.diagnostics import Diagnostic, SourceFile, Span
from genhrl_dsl.syntax import ast, limits
from genhrl_dsl.syntax.codes import LIMIT_EXCEEDED, SOURCE_UNREADABLE
from genhrl_dsl.syntax.parser import ParseResult, parse_bytes


@dataclass
class LoadedSources:
    modules: list[ast.Module] = field(default_factory=list)
    parses: list[ParseResult] = field(default_factory=list)
    sources: dict[str, SourceFile] = field(default_factory=dict)
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def has_syntax_errors(self) -> bool:
        return any(d.severity.value == "error" for d in self.diagnostics)


def display_name(path: Path) -> str:
    """How diagnostics name a file: relative to the working directory when inside it."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def read_spec(path: Path) -> tuple[bytes | None, str | None]:
    """The bytes of a spec file, or a one-line reason it cannot be read.

    Reads at most one byte past the size limit, so a huge file or `/dev/zero` costs nothing and
    the parser still sees that the limit is exceeded.
    """
    try:
        if path.is_dir():
            return None, f"{path} is a directory, not a spec file"
        with path.open("rb") as handle:
            return handle.read(limits.MAX_SOURCE_BYTES + 1), None
    except FileNotFoundError:
        return None, f"{path}: no such file"
    except PermissionError:
        return None, f"{path}: permission denied"
    except OSError as error:
        return None, f"{path}: {error.strerror or error}"


def load(path: Path, root: Path | None = None) -> LoadedSources:
    loaded = LoadedSources()
    root = (root or path.parent).resolve()
    _load(path, root, loaded, chain=(), at=None)
    return loaded


def load_text(text: str, name: str) -> LoadedSources:
    """An in-memory spec (the language server, tests); imports are not followed."""
    loaded = LoadedSources()
    result = parse_bytes(name, text.encode("utf-8", errors="surrogatepass"))
    _record(loaded, result)
    return loaded


def _record(loaded: LoadedSources, result: ParseResult) -> None:
    loaded.parses.append(result)
    loaded.sources[result.source.name] = result.source
    loaded.diagnostics.extend(result.diagnostics)
    if result.module is not None:
        loaded.modules.append(result.module)


def _load(path: Path, root: Path, loaded: LoadedSources, chain: tuple[Path, ...], at: Span | None) -> None:
    data, problem = read_spec(path)
    if data is None:
        loaded.diagnostics.append(SOURCE_UNREADABLE.at(at, problem))
        return
    result = parse_bytes(display_name(path), data)
    _record(loaded, result)
    if result.module is None:
        return
    resolved = path.resolve()
    for item in result.module.items:
        if isinstance(item, ast.Import):
            _follow(item, resolved, root, loaded, chain + (resolved,))


def _follow(item: ast.Import, importer: Path, root: Path, loaded: LoadedSources, chain: tuple[Path, ...]) -> None:
    def refuse(message: str, help: str | None = None) -> None:
        loaded.diagnostics.append(SOURCE_UNREADABLE.at(item.span, message, help=help))

    raw = item.path
    if not raw or os.path.isabs(raw) or raw.startswith("~"):
        refuse(f"import {raw!r}: imports are paths relative to the importing file", help="write e.g. `import \"lib/skills.genhrl\";`")
        return
    target = (importer.parent / raw).resolve()
    try:
        target.relative_to(root)
    except ValueError:
        refuse(f"import {raw!r} leaves the project folder {root}", help="pass `--root` to widen the project folder")
        return
    if target in chain:
        refuse(f"import {raw!r} forms a cycle")
        return
    if any(target == Path(m.span.file).resolve() for m in loaded.modules):
        return
    if len(chain) >= limits.MAX_IMPORT_DEPTH:
        loaded.diagnostics.append(
            LIMIT_EXCEEDED.at(item.span, f"imports are nested more than {limits.MAX_IMPORT_DEPTH} deep")
        )
        return
    _load(target, root, loaded, chain, item.span)
