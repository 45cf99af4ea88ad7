"""Diagnostic codes of the syntax stage (GH0xx): reading, decoding and parsing a file."""

from genhrl_dsl.diagnostics import Severity, define_code

_SYNTAX = "syntax"

UNEXPECTED_TOKEN = define_code(
    "GH001",
    "unexpected-token",
    Severity.ERROR,
    "The parser met a token that cannot appear here.",
    """
## What it does
Reports a token the grammar does not allow at this point, with the exact set of tokens the
parser would accept there (taken from the LALR parser state, not guessed).

## Why is this bad
The file cannot be read as a spec. After reporting, the parser recovers (it inserts a missing
`;` or `}` when that lets it continue, otherwise it skips the token) so later errors in the
file are reported in the same run.

## Example
```
skill walk level 0 { timeout 10 s }   // `;` missing
```

## Use instead
```
skill walk level 0 { timeout 10 s; }
```
""",
    category=_SYNTAX,
)

UNEXPECTED_CHARACTER = define_code(
    "GH002",
    "unexpected-character",
    Severity.ERROR,
    "A character that starts no token of the language.",
    """
## What it does
Reports a character that no token of the language can start with, such as `@`, `$` or a
typographic quote.

## Example
```
success g1.pelvis.pos.x > 2 m @ 1 s;
```

## Use instead
```
success g1.pelvis.pos.x > 2 m for 1 s;
```
""",
    category=_SYNTAX,
)

UNEXPECTED_EOF = define_code(
    "GH003",
    "unexpected-end-of-file",
    Severity.ERROR,
    "The file ends inside a block or statement.",
    """
## What it does
Reports a file that ends before a block (`{ ... }`) or statement is complete, and points at the
block that was left open.

## Example
```
skill walk level 0 {
  timeout 10 s;
```

## Use instead
Close every block with `}`.
""",
    category=_SYNTAX,
)

MISSING_HEADER = define_code(
    "GH004",
    "missing-version-header",
    Severity.ERROR,
    "The file does not start with `genhrl <version>;`.",
    """
## What it does
Every spec starts with the language version it is written in, so that a later compiler can
read old specs or refuse them clearly.

## Example
```
skill walk level 0 { timeout 10 s; }
```

## Use instead
```
genhrl 0.1;
skill walk level 0 { timeout 10 s; }
```
""",
    category=_SYNTAX,
)

UNSUPPORTED_VERSION = define_code(
    "GH005",
    "unsupported-version",
    Severity.ERROR,
    "The version header names a language version this compiler does not read.",
    """
## What it does
Reports `genhrl X;` where X is not the language version of this compiler (0.1).

## Use instead
```
genhrl 0.1;
```
""",
    category=_SYNTAX,
)

LIMIT_EXCEEDED = define_code(
    "GH006",
    "input-limit-exceeded",
    Severity.ERROR,
    "The input is larger or deeper than the compiler accepts.",
    """
## What it does
Refuses input beyond the documented limits (file size 4 MiB, bracket nesting 64, expression
depth 400, 256 objects, 512 skills, 64 reward terms a skill, 20,000 expression nodes,
import chains of 16), so a broken or hostile spec cannot exhaust memory or hang the compiler.

## Use instead
Split large specs with `import`; name sub-expressions with `let`.
""",
    category=_SYNTAX,
)

INVALID_ENCODING = define_code(
    "GH007",
    "invalid-encoding",
    Severity.ERROR,
    "The file is not UTF-8 text.",
    """
## What it does
Reports binary files (NUL bytes) and bytes that are not valid UTF-8, with the offset of the
first bad byte.

## Use instead
Save the spec as UTF-8.
""",
    category=_SYNTAX,
)

INVALID_NUMBER = define_code(
    "GH008",
    "invalid-number",
    Severity.ERROR,
    "A number literal that is not a finite float (e.g. `1e999`).",
    """
## What it does
Reports number literals that overflow to infinity. (The language has no NaN or infinity
literals: every constant of a spec must be a finite number.)

## Example
```
timeout 1e999 s;
```
""",
    category=_SYNTAX,
)

UNKNOWN_UNIT = define_code(
    "GH009",
    "unknown-unit",
    Severity.ERROR,
    "A word after a number that is not one of the language's units.",
    """
## What it does
Units follow a number or a vector literal: `m cm mm s ms kg deg rad N Nm m/s cm/s m/s^2 rad/s
deg/s`. Anything else there is reported with the list of units.

## Example
```
timeout 10 sec;
```

## Use instead
```
timeout 10 s;
```
""",
    category=_SYNTAX,
)

SOURCE_UNREADABLE = define_code(
    "GH010",
    "source-unreadable",
    Severity.ERROR,
    "A spec or import that cannot be read (missing, a directory, outside the project, a cycle).",
    """
## What it does
Reports a file that cannot be read: it does not exist, is a directory, cannot be opened, or is
an `import` that leaves the project folder (absolute paths, `..` escaping the root, symlinks
out) or forms a cycle.

## Why is this bad
Specs are data: an import may only bring in other specs of the same project, so a spec can
never make the compiler read arbitrary files.
""",
    category=_SYNTAX,
)
