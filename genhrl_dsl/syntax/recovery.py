"""Error recovery for the LALR parser: one diagnostic a slip, and as much of the tree as can be saved.

At an unexpected token we report exactly what the parser state accepts, then try to insert one
closing token (`;`, `}`, `]`, `)`) that lets the token continue, else drop the token. Errors
after the first one in the same statement are suppressed, so one slip gives one diagnostic. A
file without its header is read as if it had one, so its other errors still show.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lark import Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, Label, SourceFile, Span
from genhrl_dsl.syntax import codes, limits
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.build import Piece, begin, end
from genhrl_dsl.syntax.grammar import LANGUAGE_VERSION
from genhrl_dsl.syntax.tokens import UNITS, describe_expected

CLOSERS = ("SEMICOLON", "RBRACE", "RSQB", "RPAR")
CLOSER_TEXT = {"SEMICOLON": ";", "RBRACE": "}", "RSQB": "]", "RPAR": ")"}


@dataclass
class Recovery:
    """The `on_error` handler of one parse; `diagnostics` holds what it reported."""

    source: SourceFile
    diagnostics: list[Diagnostic] = field(default_factory=list)
    suppress_until: int = -1
    errors: int = 0

    def on_error(self, error: UnexpectedInput) -> bool:
        inserted = None
        lacks_header = isinstance(error, UnexpectedToken) and _lacks_header(error)
        if isinstance(error, UnexpectedToken) and error.token.type != "$END" and not lacks_header:
            inserted = self._insertable_closer(error)
        self.record(error, inserted, resynchronised=lacks_header or inserted is not None)
        if self.errors >= limits.MAX_SYNTAX_ERRORS:
            return False
        if isinstance(error, UnexpectedToken):
            state = error.interactive_parser
            if lacks_header:
                return self._insert_header(error)
            if error.token.type == "$END":
                return self._close_everything(state)
            if inserted is not None:
                state.feed_token(self._synthetic(inserted, error.token.start_pos))
                state.feed_token(error.token)
        return True

    def record(self, error: UnexpectedInput, inserted: str | None = None, *, resynchronised: bool = False) -> None:
        position = _error_position(error, self.source)
        self.errors += 1
        if position <= self.suppress_until:
            return
        self.diagnostics.append(self._diagnose(error, position, inserted))
        # After an insertion the parser is back in step, so the next statement's errors are real.
        self.suppress_until = position if resynchronised else _next_sync(self.source.text, position)

    def _insert_header(self, error: UnexpectedToken) -> bool:
        """Read a file without a header as if it had one, so its other errors show."""
        state = error.interactive_parser
        for terminal, text in (("GENHRL", "genhrl"), ("NUMBER", LANGUAGE_VERSION), ("SEMICOLON", ";")):
            state.feed_token(self._synthetic(terminal, 0, text))
        if error.token.type == "$END":
            return self._close_everything(state)
        if error.token.type in state.accepts():
            state.feed_token(error.token)
        return True

    def _insertable_closer(self, error: UnexpectedToken) -> str | None:
        """The one closing token whose insertion lets the unexpected token be read, if any."""
        state = error.interactive_parser
        accepted = state.accepts()
        for closer in CLOSERS:
            if closer not in accepted:
                continue
            trial = state.copy()
            trial.feed_token(self._synthetic(closer, error.token.start_pos))
            if error.token.type in trial.accepts():
                return closer
        return None

    def _close_everything(self, state) -> bool:
        """At end of file, close what is open so the tree built so far survives."""
        for _ in range(limits.MAX_NESTING + 8):
            accepted = state.accepts()
            if "$END" in accepted:
                return True
            closer = next((c for c in CLOSERS if c in accepted), None)
            if closer is None:
                return False
            state.feed_token(self._synthetic(closer, len(self.source.text)))
        return False

    def _synthetic(self, terminal: str, offset: int, text: str | None = None) -> Token:
        """A token the recovery inserts, placed (empty) at `offset` so spans stay valid."""
        line, column = self.source.position(offset)
        return Token(
            terminal,
            text if text is not None else CLOSER_TEXT[terminal],
            start_pos=offset,
            line=line,
            column=column,
            end_line=line,
            end_column=column,
            end_pos=offset,
        )

    def _diagnose(self, error: UnexpectedInput, position: int, inserted: str | None) -> Diagnostic:
        if isinstance(error, UnexpectedCharacters):
            char = self.source.text[position : position + 1]
            state = error.interactive_parser
            message = "unterminated string (a string ends with `\"` on the same line)" if char == '"' else f"unexpected character {char!r}"
            return codes.UNEXPECTED_CHARACTER.at(
                self.source.span(position, position + 1),
                message,
                help=_expected_help(state.accepts() if state is not None else error.allowed),
            )
        assert isinstance(error, UnexpectedToken)
        token = error.token
        accepted = error.interactive_parser.accepts() if error.interactive_parser else error.expected
        if _lacks_header(error):
            start = _first_token_offset(self.source.text)
            end = start if token.type == "$END" else token.end_pos
            return codes.MISSING_HEADER.at(
                self.source.span(start, end),
                "a spec must start with its language version",
                help=f"begin the file with `genhrl {LANGUAGE_VERSION};`",
                fix=Fix(
                    message=f"insert `genhrl {LANGUAGE_VERSION};`",
                    edits=(Edit(span=self.source.span(0, 0), replacement=f"genhrl {LANGUAGE_VERSION};\n"),),
                    applicability=Applicability.SAFE,
                ),
            )
        if token.type == "$END":
            return self._unexpected_end(error, accepted)
        span = self.source.span(token.start_pos, token.end_pos)
        unit_problem = self._unknown_unit(error, token, span)
        if unit_problem is not None:
            return unit_problem
        glued = self._glued_keyword(error)
        if glued is not None:
            start, keyword_end, end = glued
            word, keyword = self.source.text[start:end], self.source.text[start:keyword_end]
            return codes.UNEXPECTED_TOKEN.at(
                self.source.span(start, end),
                f"unknown word {word!r}",
                help=f"did you mean {keyword!r}?",
            )
        if inserted is not None:
            text = CLOSER_TEXT[inserted]
            before = self._previous_end(error)
            at = self.source.span(before, before)
            return codes.UNEXPECTED_TOKEN.at(
                at,
                f"missing {text!r} before {_describe_token(token)}",
                labels=(Label(span=span, message=f"{text!r} expected before this"),),
                help=_expected_help(accepted),
                fix=Fix(
                    message=f"insert {text!r}",
                    edits=(Edit(span=at, replacement=text),),
                    applicability=Applicability.SAFE,
                ),
            )
        return codes.UNEXPECTED_TOKEN.at(
            span,
            f"unexpected {_describe_token(token)}",
            help=_expected_help(accepted),
        )

    def _unexpected_end(self, error: UnexpectedToken, accepted) -> Diagnostic:
        end = len(self.source.text)
        labels: tuple[Label, ...] = ()
        opener = _innermost_open_brace(error.interactive_parser)
        if opener is not None:
            labels = (Label(span=self.source.span(opener.start_pos, opener.end_pos), message="this block is not closed"),)
        return codes.UNEXPECTED_EOF.at(
            self.source.span(end, end),
            "unexpected end of file",
            labels=labels,
            help=_expected_help(accepted),
        )

    def _previous_end(self, error: UnexpectedToken) -> int:
        """Where the last token the parser accepted ends (the place a missing ';' belongs)."""
        stack = error.interactive_parser.parser_state.value_stack
        return _extent(stack[-1])[1] if stack else error.token.start_pos

    def _glued_keyword(self, error: UnexpectedToken) -> tuple[int, int, int] | None:
        """`timeouts 1 s` lexes as `timeout` + `s` where no name may follow a keyword, and the
        parser stumbles only later. Find such a keyword in the current statement and return
        (start of the word, end of the keyword, end of the word)."""
        if error.interactive_parser is None:
            return None
        text = self.source.text
        boundary = max(text.rfind(c, 0, error.token.start_pos) for c in ";{}")
        for value in reversed(error.interactive_parser.parser_state.value_stack):
            start, end = _extent(value)
            if end <= boundary:
                break
            if isinstance(value, Token) and value.type == "NAME":
                continue
            if text[start : start + 1].isalpha() and _is_word_char(text[end - 1 : end]) and _is_word_char(text[end : end + 1]):
                word_end = end
                while _is_word_char(text[word_end : word_end + 1]):
                    word_end += 1
                return start, end, word_end
        return None

    def _unknown_unit(self, error: UnexpectedToken, token: Token, span: Span) -> Diagnostic | None:
        """`0.5 sec` lexes as `0.5 s` + `ec`: report the whole word as an unknown unit."""
        if token.type != "NAME" or error.interactive_parser is None:
            return None
        stack = error.interactive_parser.parser_state.value_stack
        if not stack:
            return None
        previous = stack[-1]
        kind = _rule_of(previous)
        if isinstance(previous, Token) and previous.type != "NAME" and str(previous) in UNITS:
            kind = "unit"
        start_of_previous, end = _extent(previous)
        if kind not in ("NUMBER", "unit", "RSQB", "number", "vector"):
            return None
        start = token.start_pos
        if kind == "unit" and end == token.start_pos:
            start = start_of_previous
        word = self.source.text[start : token.end_pos]
        return codes.UNKNOWN_UNIT.at(
            self.source.span(start, token.end_pos),
            f"unknown unit {word!r} (or a missing operator)",
            help="units: " + ", ".join(UNITS),
        )


def _is_word_char(char: str) -> bool:
    return char.isalnum() or char == "_"


def _lacks_header(error: UnexpectedToken) -> bool:
    """The parser is still at the start of the file, where only the header may come."""
    state = error.interactive_parser
    return state is not None and error.token.type != "GENHRL" and "GENHRL" in state.accepts()


def _first_token_offset(text: str) -> int:
    """Offset of the first character that is not whitespace or inside a comment."""
    index = 0
    while index < len(text):
        if text[index].isspace():
            index += 1
        elif text.startswith("//", index):
            newline = text.find("\n", index)
            index = len(text) if newline < 0 else newline
        else:
            break
    return index


def _error_position(error: UnexpectedInput, source: SourceFile) -> int:
    if isinstance(error, UnexpectedToken) and error.token.type == "$END":
        return len(source.text)
    position = getattr(error, "pos_in_stream", None)
    if position is None and isinstance(error, UnexpectedToken):
        position = error.token.start_pos
    return position if position is not None else len(source.text)


def _next_sync(text: str, position: int) -> int:
    candidates = [i for i in (text.find(";", position), text.find("}", position)) if i >= 0]
    return min(candidates) if candidates else len(text)


def _innermost_open_brace(state) -> Token | None:
    if state is None:
        return None
    depth = 0
    for value in reversed(state.parser_state.value_stack):
        if isinstance(value, Token):
            if value.type == "RBRACE":
                depth += 1
            elif value.type == "LBRACE":
                if depth == 0:
                    return value
                depth -= 1
    return None


def _describe_token(token: Token) -> str:
    if token.type == "NAME":
        return f"name {str(token)!r}"
    if token.type == "NUMBER":
        return f"number {str(token)!r}"
    if token.type == "STRING":
        return f"string {str(token)}"
    return repr(str(token))


def _expected_help(accepted) -> str | None:
    described = describe_expected(accepted or ())
    if not described:
        return None
    if len(described) == 1:
        return f"expected {described[0]}"
    return "expected one of: " + ", ".join(described)


def _as_parsed(value):
    """A value of the parser's stack as a parse tree would hold it: a parenthesised expression is
    its content (lark's tree keeps no node for the parentheses)."""
    return value.value if isinstance(value, Piece) and value.rule == "parenthesised" else value


def _rule_of(value) -> str:
    """The terminal or rule a value of the parser's stack was reduced from (for the error recovery)."""
    value = _as_parsed(value)
    if isinstance(value, Token):
        return value.type
    if isinstance(value, Piece):
        return value.rule
    if isinstance(value, Tree):
        return value.data
    return {ast.NumberLit: "number", ast.VectorLit: "vector"}.get(type(value), type(value).__name__)


def _extent(value) -> tuple[int, int]:
    """(start, end) offsets of a value of the parser's stack, as a parse tree would give them."""
    value = _as_parsed(value)
    return begin(value)[0], end(value)[0]
