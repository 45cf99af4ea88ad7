"""Resource limits on input, so a hostile or broken spec cannot exhaust memory or hang the compiler.

Documented in specs/LANGUAGE.md ("Limits"); each breach is a diagnostic (GH006), never a crash.
"""

MAX_SOURCE_BYTES = 4 * 1024 * 1024
"""Largest accepted spec file (4 MiB; a 5,000-line spec is about 200 KiB)."""

MAX_NESTING = 64
"""Deepest nesting of (), [] and {} in one file."""

MAX_TOKENS = 250_000
"""Most tokens (names, numbers, strings, symbols) in one file; counted before parsing."""

MAX_TREE_DEPTH = 128
"""Deepest expression: nodes on the longest path from an expression to a leaf (a sum of 128
terms). Keeps the checker's recursion (a few frames a level) and pydantic's serialisation of the
IR (about 250 nested models) within their bounds, without raising Python's recursion limit."""

MAX_SYNTAX_ERRORS = 25
"""Parsing stops reporting after this many syntax errors in one file."""

MAX_IMPORT_DEPTH = 16
"""Longest chain of imports."""

MAX_OBJECTS = 256
MAX_SKILLS = 512
MAX_TERMS_PER_SKILL = 64
MAX_EXPRESSION_NODES = 20_000
"""Counted over one whole program after imports."""
