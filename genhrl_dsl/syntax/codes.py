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
parser would accept there (taken from the LALR parser state, not guessed). A missing `;`, `}`,
`]` or `)` is reported where it belongs, with a safe fix that inserts it; a keyword glued to a
word (`timeouts 10 s`) is reported as an unknown word.

## Why is this bad
The file is not a spec: nothing after parsing (name resolution, the analyses, compiling,
training) runs until it parses. The parser recovers (it inserts the missing closer, or skips the
token) so that every other slip in the file is reported in the same run.

## Example
```
timeout 10 s     // the `;` is missing
```

## Use instead
```
timeout 10 s;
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
Reports a character that no token of the language can start with, such as `@`, `$`, `&` (from
`&&`), a typographic quote, or a `"` that opens a string not closed on the same line.

## Why is this bad
The file is not a spec, so nothing is checked, compiled or trained. Such characters usually
come from another language (`&&` for `and`, `@` for a dwell) and the intended operator is not
guessed.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m && g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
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
Reports a file that ends before a block (`{ ... }`) or statement is complete, at the end of the
file, with a label on the innermost `{` that was left open.

## Why is this bad
The file is not a spec: nothing is checked, compiled or trained. A truncated file (an editor
or a language model cut off mid-output) must not pass as a shorter, valid task.

## Example
```
genhrl 0.1;

robot g1 : unitree_g1 {
  ctrl_dt 0.02 s;
```

## Use instead
```
genhrl 0.1;

robot g1 : unitree_g1 {
  ctrl_dt 0.02 s;
}
```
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
Reports a file whose first token is not the version header `genhrl 0.1;`, with a safe fix that
inserts it. The parser then reads the file as if it had the header, so its other errors show.

## Why is this bad
The header says which language the file is written in, so that a later compiler can read old
specs or refuse them clearly instead of giving their words a new meaning. Without it the file
is refused and nothing is checked or trained.

## Example
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }   // the first line of the file
```

## Use instead
```
genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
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
Reports a version header `genhrl X;` where X is not the language version this compiler reads
(0.1).

## Why is this bad
Another version may give the same words other meanings (units, defaults, the semantics of
`for`): reading it as 0.1 could train a different task than the one written. The file is
refused, and nothing is checked or trained.

## Example
```
genhrl 2.0;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
```

## Use instead
```
genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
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
Refuses input beyond the documented limits (file size 4 MiB, 250,000 tokens a file, bracket
nesting 64, expression depth 128, 256 objects, 512 skills, 64 reward terms a skill, 20,000
expression nodes, import chains of 16), so a broken or hostile spec cannot exhaust memory, hang
the compiler or overflow its recursion.

## Why is this bad
A spec may come from a language model or another untrusted source: without limits, one file
could make the checker or the compiler run out of memory or recurse without end. The input is
refused, and nothing is checked or trained.

## Example
```
main progress = g1.pelvis.pos.x / 1 m + g1.pelvis.pos.x / 1 m + ...;   // 200 terms
```

## Use instead
```
let forward = g1.pelvis.pos.x / 1 m;
main progress = 200 * forward;
```
Split large specs with `import`; name repeated sub-expressions with `let`.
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
Reports binary files (a NUL byte) and bytes that are not valid UTF-8, with the offset of the
first bad byte. A leading byte-order mark is accepted and ignored.

## Why is this bad
Decoding with a guessed encoding could silently change names and comments; the file is refused
instead, and nothing is checked or trained. This usually means a spec saved as Latin-1 or
UTF-16 by an editor, or the wrong file.

## Example
```
// Höhe der Mauer      saved as Latin-1: `ö` is the single byte 0xF6
```

## Use instead
```
// Höhe der Mauer      saved as UTF-8: `ö` is the bytes 0xC3 0xB6
```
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
Reports a number literal too large for a 64-bit float, which would overflow to infinity. The
language has no NaN or infinity literals: every constant of a spec is a finite number.

## Why is this bad
An infinite constant turns into infinities and NaNs at run time: a timeout that never ends an
episode, a reward or a gradient that is NaN from the first PPO update. The file is refused.

## Example
```
timeout 1e999 s;
```

## Use instead
```
timeout 10 s;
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
Reports a word right after a number or a vector literal that is not one of the language's units:
`m cm mm s ms kg deg rad N Nm m/s cm/s m/s^2 rad/s deg/s` (the help lists them). A missing
operator between a number and a name (`2 x`) is reported the same way.

## Why is this bad
The unit decides the value: `10 ms` is a thousandth of `10 s`. A word the compiler does not
know could stand for either, so it refuses the file rather than guess a duration or a distance.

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
Reports a spec that cannot be read: it does not exist, is a directory, or cannot be opened; and
an `import` that is absolute, leaves the project folder (the folder of the spec named on the
command line, or `--root`) through `..` or a symlink, or forms a cycle. (Imports nested more
than 16 deep are an input limit, GH006.) The command line exits with status 2.

## Why is this bad
Specs are data: an import may only bring in other specs of the same project, so a spec can never
make the compiler read arbitrary files. A missing import would otherwise drop the skills and
objects it declares from the task.

## Example
```
import "../../other_project/skills.genhrl";
```

## Use instead
```
import "lib/skills.genhrl";
```
""",
    category=_SYNTAX,
)
