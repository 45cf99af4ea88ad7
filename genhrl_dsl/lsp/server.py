"""`genhrlc lsp`: the language server, on pygls, over stdio.

This is the impure shell: it keeps the open documents and their latest analyses, and wires LSP
requests to the pure feature modules (`hover`, `completion`, `navigation`, `convert`). Every
handler runs on the event loop and only reads immutable snapshots, while checks run on the
scheduler's worker thread. A handler that raises is logged to the client (`window/logMessage`,
with the traceback) and answered with a JSON-RPC internal error; the server keeps serving.
"""

from __future__ import annotations

import asyncio
import functools
import logging
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

from lsprotocol import types
from pygls.lsp.server import LanguageServer
from pygls.protocol import LanguageServerProtocol
from pygls.protocol.language_server import lsp_method
from pygls.uris import to_fs_path

from genhrl_dsl import __version__
from genhrl_dsl.lsp.analysis import Analysis, document_bytes
from genhrl_dsl.lsp.completion import complete
from genhrl_dsl.lsp.convert import FIX_ALL_KIND, code_actions, document_symbols, internal_error_diagnostic, lsp_diagnostic
from genhrl_dsl.lsp.documents import UTF16, Document, DocumentStore, LineIndex
from genhrl_dsl.lsp.hover import hover_markdown
from genhrl_dsl.lsp.members import World
from genhrl_dsl.lsp.navigation import definition_locations, reference_locations
from genhrl_dsl.lsp.scheduler import CheckScheduler
from genhrl_dsl.lsp.symbols import SymbolIndex
from genhrl_dsl.robots import RobotTables
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.format import format_source
from genhrl_dsl.syntax.parser import parse_bytes, parse_text

logger = logging.getLogger(__name__)

CHECKED = "$/genhrl/checked"
SYNC_PARSE_LIMIT = 256 * 1024
"""A request about a text the worker has not analysed yet parses it on the spot, up to this many
characters (about 6,000 lines); a larger one makes do with the previous analysis, rather than
hold every request up for seconds."""


class GenhrlProtocol(LanguageServerProtocol):
    """pygls's protocol, minus its own copy of the open documents (see `documents.py`)."""

    @lsp_method(types.TEXT_DOCUMENT_DID_OPEN)
    def lsp_text_document__did_open(self, params):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_OPEN)) is not None:
            yield handler, (params,), None

    @lsp_method(types.TEXT_DOCUMENT_DID_CHANGE)
    def lsp_text_document__did_change(self, params):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_CHANGE)) is not None:
            yield handler, (params,), None

    @lsp_method(types.TEXT_DOCUMENT_DID_CLOSE)
    def lsp_text_document__did_close(self, params):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_CLOSE)) is not None:
            yield handler, (params,), None


@dataclass(frozen=True)
class View:
    """One document as the features see it: its text, syntax tree, names and diagnostics."""

    document: Document
    lines: LineIndex
    module: ast.Module | None
    index: SymbolIndex
    world: World
    analysis: Analysis | None
    """The latest analysis when it is of this very text, else None (a check is on its way)."""


class GenhrlServer(LanguageServer):
    def __init__(self) -> None:
        super().__init__("genhrlc", __version__, protocol_cls=GenhrlProtocol, text_document_sync_kind=types.TextDocumentSyncKind.Incremental)
        self.documents = DocumentStore()
        self.analyses: dict[str, Analysis] = {}
        self.published: dict[str, Analysis] = {}
        self.tables: dict[str, RobotTables] = {}
        self.workspace_root: Path | None = None
        self.scheduler: CheckScheduler | None = None
        self._views: dict[str, tuple[Document, Analysis | None, View]] = {}

    @property
    def encoding(self) -> str:
        try:
            encoding = self.workspace.position_encoding
        except RuntimeError:
            return UTF16
        return str(getattr(encoding, "value", encoding) or UTF16)

    def start_checking(self) -> None:
        if self.scheduler is None:
            loop = asyncio.get_running_loop()
            self.scheduler = CheckScheduler(loop, self.documents, self.workspace_root, self.publish, self.check_failed)

    def schedule(self, uri: str, *, immediately: bool = False, force: bool = False) -> None:
        self.start_checking()
        self.scheduler.schedule(uri, immediately=immediately, force=force)

    # ------------------------------------------------------------ results of checks

    def publish(self, analysis: Analysis) -> None:
        """Show an analysis if it is still of the current text. A first-stage result is held
        back while the shown one has findings of the analysis passes, so they do not vanish for
        a moment on every keystroke only to come back."""
        document = self.documents.get(analysis.uri)
        if document is None or document.version != analysis.version or document.text is not analysis.text:
            return
        self.analyses[analysis.uri] = analysis
        if analysis.tables is not None:
            self.tables[analysis.uri] = analysis.tables
        shown = self.published.get(analysis.uri)
        if not analysis.complete and shown is not None and shown.from_passes:
            return
        unchanged = shown is not None and shown.version == analysis.version and shown.diagnostics == analysis.diagnostics
        self.published[analysis.uri] = analysis
        if not unchanged:
            lines = LineIndex(analysis.text, self.encoding)
            diagnostics = [lsp_diagnostic(d, lines, document.uri, document.name) for d in analysis.diagnostics]
            self.text_document_publish_diagnostics(
                types.PublishDiagnosticsParams(uri=document.uri, diagnostics=diagnostics, version=document.version)
            )
        if analysis.complete:
            self.announce_checked(document, len(analysis.diagnostics))

    def announce_checked(self, document: Document, problems: int) -> None:
        """`$/genhrl/checked`: this version's diagnostics are final. Clients may ignore `$/`
        notifications; tests, the latency benchmark and status bars use it."""
        self.protocol.notify(CHECKED, {"uri": document.uri, "version": document.version, "diagnostics": problems})

    def check_failed(self, document: Document, error: BaseException) -> None:
        self.log_failure(f"checking {document.uri}", error)
        self.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(uri=document.uri, diagnostics=[internal_error_diagnostic(error)], version=document.version)
        )
        self.announce_checked(document, 1)

    def log_failure(self, what: str, error: BaseException) -> None:
        details = "".join(traceback.format_exception(error))
        logger.error("%s failed:\n%s", what, details)
        self.window_log_message(types.LogMessageParams(type=types.MessageType.Error, message=f"genhrlc: {what} failed:\n{details}"))

    # ------------------------------------------------------------ what features read

    def view(self, uri: str) -> View | None:
        document = self.documents.get(uri)
        if document is None:
            return None
        latest = self.analyses.get(uri)
        analysis = latest if latest is not None and latest.version == document.version and latest.text is document.text else None
        cached = self._views.get(uri)
        if cached is not None and cached[0] is document and cached[1] is analysis:
            return cached[2]
        if analysis is not None:
            module = analysis.module
        elif len(document.text) <= SYNC_PARSE_LIMIT:
            data = document_bytes(document.text)
            module = (parse_bytes(document.name, data) if data is not None else parse_text(document.text, document.name)).module
        else:
            module = latest.module if latest is not None else None
        index = SymbolIndex(module)
        built = View(document, LineIndex(document.text, self.encoding), module, index, World.of(index, module, self.tables.get(uri)), analysis)
        self._views[uri] = (document, analysis, built)
        return built

    def forget(self, uri: str) -> None:
        for table in (self.analyses, self.published, self.tables, self._views):
            table.pop(uri, None)


def guarded(handler):
    """Run a handler; if it raises, tell the client why (with the traceback) and re-raise, so a
    request gets a JSON-RPC error reply instead of no reply, and the next request is served."""

    @functools.wraps(handler)
    def run(ls: GenhrlServer, params):
        try:
            return handler(ls, params)
        except Exception as error:
            ls.log_failure(handler.__name__, error)
            raise

    return run


def build_server() -> GenhrlServer:
    server = GenhrlServer()

    @server.feature(types.INITIALIZE)
    @guarded
    def initialize(ls: GenhrlServer, params: types.InitializeParams):
        folders = params.workspace_folders or []
        root_uri = folders[0].uri if folders else params.root_uri
        root = to_fs_path(root_uri) if root_uri else params.root_path
        ls.workspace_root = Path(root) if root else None

    @server.feature(types.INITIALIZED)
    @guarded
    def initialized(ls: GenhrlServer, params):
        ls.start_checking()

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    @guarded
    def did_open(ls: GenhrlServer, params: types.DidOpenTextDocumentParams):
        item = params.text_document
        ls.documents.open(item.uri, item.version, item.text)
        ls.schedule(item.uri, immediately=True)

    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    @guarded
    def did_change(ls: GenhrlServer, params: types.DidChangeTextDocumentParams):
        uri = params.text_document.uri
        if ls.documents.change(uri, params.text_document.version, params.content_changes, ls.encoding) is not None:
            ls.schedule(uri)

    @server.feature(types.TEXT_DOCUMENT_DID_SAVE)
    @guarded
    def did_save(ls: GenhrlServer, params: types.DidSaveTextDocumentParams):
        if ls.documents.get(params.text_document.uri) is not None:
            ls.schedule(params.text_document.uri, immediately=True, force=True)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    @guarded
    def did_close(ls: GenhrlServer, params: types.DidCloseTextDocumentParams):
        uri = params.text_document.uri
        ls.documents.close(uri)
        ls.forget(uri)
        if ls.scheduler is not None:
            ls.scheduler.forget(uri)
        ls.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=[]))

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @guarded
    def hover(ls: GenhrlServer, params: types.HoverParams):
        view = ls.view(params.text_document.uri)
        if view is None:
            return None
        offset = view.lines.offset(params.position)
        occurrence = view.index.at(offset)
        diagnostics = [d for d in (view.analysis.diagnostics if view.analysis else ()) if d.span and d.span.start <= offset <= d.span.end]
        text = hover_markdown(occurrence, view.world, view.module, diagnostics)
        if text is None:
            return None
        where = view.lines.span_range(occurrence.span) if occurrence is not None else None
        return types.Hover(contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=text), range=where)

    @server.feature(types.TEXT_DOCUMENT_COMPLETION, types.CompletionOptions(trigger_characters=["."]))
    @guarded
    def completion(ls: GenhrlServer, params: types.CompletionParams):
        view = ls.view(params.text_document.uri)
        if view is None:
            return None
        items = complete(view.document.text, view.lines.offset(params.position), view.world)
        return types.CompletionList(is_incomplete=False, items=items)

    @server.feature(types.TEXT_DOCUMENT_DEFINITION)
    @guarded
    def definition(ls: GenhrlServer, params: types.DefinitionParams):
        view = ls.view(params.text_document.uri)
        occurrence = view.index.at(view.lines.offset(params.position)) if view else None
        if occurrence is None:
            return None
        return definition_locations(occurrence, view.world, view.lines, view.document.uri) or None

    @server.feature(types.TEXT_DOCUMENT_REFERENCES)
    @guarded
    def references(ls: GenhrlServer, params: types.ReferenceParams):
        view = ls.view(params.text_document.uri)
        occurrence = view.index.at(view.lines.offset(params.position)) if view else None
        if occurrence is None:
            return None
        return reference_locations(occurrence, view.world, view.lines, view.document.uri, params.context.include_declaration)

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @guarded
    def symbols(ls: GenhrlServer, params: types.DocumentSymbolParams):
        view = ls.view(params.text_document.uri)
        return document_symbols(view.module, view.index, view.lines) if view else None

    @server.feature(types.TEXT_DOCUMENT_FORMATTING)
    @guarded
    def formatting(ls: GenhrlServer, params: types.DocumentFormattingParams):
        document = ls.documents.get(params.text_document.uri)
        if document is None:
            return None
        result = format_source(document.text, document.name)
        if result.text is None or result.text == document.text:
            return []
        lines = LineIndex(document.text, ls.encoding)
        return [types.TextEdit(range=lines.range(0, len(document.text)), new_text=result.text)]

    @server.feature(
        types.TEXT_DOCUMENT_CODE_ACTION,
        types.CodeActionOptions(code_action_kinds=[types.CodeActionKind.QuickFix, FIX_ALL_KIND]),
    )
    @guarded
    def code_action(ls: GenhrlServer, params: types.CodeActionParams):
        view = ls.view(params.text_document.uri)
        if view is None or view.analysis is None:
            return []
        actions = code_actions(view.analysis.diagnostics, params.range, view.lines, view.document.uri, view.document.name)
        wanted = params.context.only
        if wanted:
            actions = [a for a in actions if any(str(a.kind).startswith(str(kind)) for kind in wanted)]
        return actions

    @server.feature(types.SHUTDOWN)
    @guarded
    def shutdown(ls: GenhrlServer, params):
        if ls.scheduler is not None:
            ls.scheduler.stop()

    return server


class _TolerantStdin:
    """The client's byte stream for pygls. A message body that is not valid UTF-8 is re-encoded
    so JSON reads each bad byte as a surrogate U+DC80-U+DCFF (`surrogateescape`): the document
    keeps the bytes the editor sent, and the checker reports them instead of pygls dropping the
    whole message."""

    def __init__(self, raw) -> None:
        self._raw = raw

    def readline(self) -> bytes:
        return self._raw.readline()

    def read(self, size: int) -> bytes:
        data = self._raw.read(size)
        try:
            data.decode("utf-8")
            return data
        except UnicodeDecodeError:
            return data.decode("utf-8", errors="surrogateescape").encode("utf-8", errors="surrogatepass")


def serve(log_level: str = "WARNING") -> int:
    """Serve on stdin/stdout until the client exits. Python's own stdout goes to stderr, so a
    stray print can never corrupt the protocol stream."""
    logging.basicConfig(stream=sys.stderr, level=getattr(logging, log_level.upper(), logging.WARNING), format="genhrlc lsp %(levelname)s %(name)s: %(message)s")
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr
    build_server().start_io(_TolerantStdin(stdin), stdout)
    return 0
