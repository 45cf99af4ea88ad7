"""The syntax stage: the grammar, the parser with error recovery, the AST and the formatter."""

from genhrl_dsl.syntax.parser import ParseResult, parse, parse_bytes, parse_text

__all__ = ["ParseResult", "parse", "parse_bytes", "parse_text"]
