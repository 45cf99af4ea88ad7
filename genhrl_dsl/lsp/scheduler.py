"""When documents are checked: debounced, one at a time, on a worker thread.

The first edit after a quiet spell is checked at once (it is what the user waits for); edits that
follow within the debounce delay reset a short per-document timer instead, so a burst of
keystrokes or a multi-cursor edit costs one more check when it ends. Checks go to one worker
thread, which checks whatever text is current *then*, and a check that is overtaken by an edit
stops between analysis passes. Results
go back to the event loop (the only thread that talks to the client), which drops any that no
longer match the document. The worker is a daemon thread with a large stack: the checker lowers
expressions recursively and a slow check must not delay the process's exit.
"""

from __future__ import annotations

import asyncio
import logging
import queue
import threading
from pathlib import Path
from typing import Callable

from genhrl_dsl.lsp.analysis import Analysis, resolve, run_passes
from genhrl_dsl.lsp.documents import Document, DocumentStore

DEBOUNCE_S = 0.05
"""Edits closer together than this are one burst, checked when it ends: about the gap between
keystrokes of fast typing."""
WORKER_STACK_BYTES = 256 * 1024 * 1024

logger = logging.getLogger(__name__)

Publish = Callable[[Analysis], None]
Fail = Callable[[Document, BaseException], None]


class CheckScheduler:
    def __init__(
        self,
        loop: asyncio.AbstractEventLoop,
        documents: DocumentStore,
        workspace_root: Path | None,
        publish: Publish,
        fail: Fail,
        delay: float = DEBOUNCE_S,
    ) -> None:
        self._loop = loop
        self._documents = documents
        self._workspace_root = workspace_root
        self._publish = publish
        self._fail = fail
        self._delay = delay
        self._timers: dict[str, asyncio.TimerHandle] = {}
        self._last_edit: dict[str, float] = {}
        self._requests: queue.SimpleQueue[tuple[str, bool] | None] = queue.SimpleQueue()
        self._checked: dict[str, Document] = {}
        previous = threading.stack_size()
        threading.stack_size(WORKER_STACK_BYTES)
        try:
            self._worker = threading.Thread(target=self._work, name="genhrl-check", daemon=True)
            self._worker.start()
        finally:
            threading.stack_size(previous)

    # ------------------------------------------------------------ event-loop side

    def schedule(self, uri: str, *, immediately: bool = False, force: bool = False) -> None:
        """Check `uri` now if it was quiet (or `immediately`), else when the burst of edits
        ends; `force` re-checks an unchanged text (after a save: files the spec names may have
        changed)."""
        now = self._loop.time()
        quiet = now - self._last_edit.get(uri, -self._delay) >= self._delay
        self._last_edit[uri] = now
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()
        if immediately or (quiet and timer is None):
            self._enqueue(uri, force)
        else:
            self._timers[uri] = self._loop.call_later(self._delay, self._enqueue, uri, force)

    def forget(self, uri: str) -> None:
        self._last_edit.pop(uri, None)
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()
        self._requests.put((uri, False))

    def stop(self) -> None:
        for timer in self._timers.values():
            timer.cancel()
        self._timers.clear()
        self._requests.put(None)

    def _enqueue(self, uri: str, force: bool) -> None:
        self._timers.pop(uri, None)
        self._requests.put((uri, force))

    # ------------------------------------------------------------ worker side

    def _work(self) -> None:
        while (request := self._requests.get()) is not None:
            uri, force = request
            document = self._documents.get(uri)
            if document is None:
                self._checked.pop(uri, None)
                continue
            if self._checked.get(uri) is document and not force:
                continue
            self._checked[uri] = document
            try:
                self._check(document)
            except Exception as error:  # a checker bug: report it and keep serving
                logger.exception("checking %s failed", uri)
                self._loop.call_soon_threadsafe(self._fail, document, error)

    def _check(self, document: Document) -> None:
        spec_dir = document.spec_dir(self._workspace_root)
        analysis = resolve(document.uri, document.version, document.text, document.name, spec_dir)
        self._loop.call_soon_threadsafe(self._publish, analysis)
        if analysis.complete:
            return
        complete = run_passes(analysis, lambda: self._documents.get(document.uri) is document)
        if complete is not None:
            self._loop.call_soon_threadsafe(self._publish, complete)
