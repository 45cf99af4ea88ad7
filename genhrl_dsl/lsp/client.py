"""A small synchronous LSP client that runs a server as a child process and talks JSON-RPC over
its stdio: what the tests, the latency benchmark and scripts drive `genhrlc lsp` with.

Messages are framed by hand (`Content-Length` headers) and params may be `lsprotocol` types or
plain JSON; results come back as JSON. A reader thread files responses by id and keeps every
notification with the time it arrived, so a caller can wait, with a deadline, for the one it
expects. Requests the server sends (such as `window/workDoneProgress/create`) are answered with
`null`.
"""

from __future__ import annotations

import json
import subprocess
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from lsprotocol.converters import get_converter

DEFAULT_TIMEOUT_S = 30.0


class LspError(Exception):
    """The server answered a request with a JSON-RPC error."""

    def __init__(self, error: dict) -> None:
        super().__init__(f"{error.get('code')}: {error.get('message')}")
        self.code = error.get("code")
        self.message = error.get("message", "")


@dataclass(frozen=True)
class Notification:
    method: str
    params: Any
    received: float
    """`time.perf_counter()` when the reader thread read it."""


class LspClient:
    def __init__(self, command: Sequence[str], *, env: dict[str, str] | None = None, cwd: str | None = None) -> None:
        self.process = subprocess.Popen(
            list(command), stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=cwd,
        )
        self._converter = get_converter()
        self._lock = threading.Condition()
        self._responses: dict[int, dict] = {}
        self.notifications: list[Notification] = []
        self.stderr_lines: list[str] = []
        self._next_id = 0
        self._write_lock = threading.Lock()
        self._readers = [
            threading.Thread(target=self._read_messages, daemon=True),
            threading.Thread(target=self._read_stderr, daemon=True),
        ]
        for reader in self._readers:
            reader.start()

    # ------------------------------------------------------------ sending

    def send_raw(self, body: bytes) -> None:
        """Send one framed message whose body is exactly `body` (valid JSON or not)."""
        with self._write_lock:
            self.process.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
            self.process.stdin.flush()

    def _send(self, message: dict) -> None:
        self.send_raw(json.dumps(message).encode("utf-8"))

    def notify(self, method: str, params: Any = None) -> None:
        self._send({"jsonrpc": "2.0", "method": method, "params": self._plain(params)})

    def request_async(self, method: str, params: Any = None) -> int:
        with self._lock:
            self._next_id += 1
            request_id = self._next_id
        self._send({"jsonrpc": "2.0", "id": request_id, "method": method, "params": self._plain(params)})
        return request_id

    def response(self, request_id: int, timeout: float = DEFAULT_TIMEOUT_S) -> Any:
        deadline = time.monotonic() + timeout
        with self._lock:
            while request_id not in self._responses:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.process.poll() is not None and request_id not in self._responses:
                    raise TimeoutError(f"no response to request {request_id} within {timeout} s; server stderr:\n{self.stderr_text()}")
                self._lock.wait(min(remaining, 0.1))
            message = self._responses.pop(request_id)
        if "error" in message:
            raise LspError(message["error"])
        return message.get("result")

    def request(self, method: str, params: Any = None, timeout: float = DEFAULT_TIMEOUT_S) -> Any:
        return self.response(self.request_async(method, params), timeout)

    # ------------------------------------------------------------ waiting for notifications

    def wait_for(
        self, method: str, predicate: Callable[[Any], bool] = lambda params: True, *, after: int = 0, timeout: float = DEFAULT_TIMEOUT_S
    ) -> Notification:
        """The first notification `method` at index >= `after` whose params satisfy `predicate`."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while True:
                for notification in self.notifications[after:]:
                    if notification.method == method and predicate(notification.params):
                        return notification
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.process.poll() is not None:
                    raise TimeoutError(f"no {method} within {timeout} s; server stderr:\n{self.stderr_text()}")
                self._lock.wait(min(remaining, 0.1))

    def mark(self) -> int:
        """An index for `wait_for(after=...)`: only notifications from now on."""
        with self._lock:
            return len(self.notifications)

    def stderr_text(self) -> str:
        return "".join(self.stderr_lines[-200:])

    # ------------------------------------------------------------ ending

    def shutdown(self, timeout: float = DEFAULT_TIMEOUT_S) -> int:
        """`shutdown`, `exit`, and the server's exit status."""
        self.request("shutdown", None, timeout)
        self.notify("exit")
        status = self.process.wait(timeout)
        self._close_pipes()
        return status

    def kill(self) -> None:
        """End the server however it is doing, and release the pipes."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._close_pipes()

    def _close_pipes(self) -> None:
        for reader in self._readers:
            reader.join(timeout=5)
        for stream in (self.process.stdin, self.process.stdout, self.process.stderr):
            if not stream.closed:
                stream.close()

    # ------------------------------------------------------------ reader threads

    def _plain(self, params: Any) -> Any:
        return params if params is None or isinstance(params, (dict, list)) else self._converter.unstructure(params)

    def _read_messages(self) -> None:
        stream = self.process.stdout
        while True:
            length = None
            while True:
                header = stream.readline()
                if not header:
                    self._wake()
                    return
                if header in (b"\r\n", b"\n"):
                    break
                name, _, value = header.decode("ascii", errors="replace").partition(":")
                if name.strip().lower() == "content-length":
                    length = int(value.strip())
            if length is None:
                continue
            message = json.loads(stream.read(length))
            received = time.perf_counter()
            if "method" in message and "id" in message:
                self._send({"jsonrpc": "2.0", "id": message["id"], "result": None})
                continue
            with self._lock:
                if "method" in message:
                    self.notifications.append(Notification(message["method"], message.get("params"), received))
                else:
                    self._responses[message.get("id")] = message
                self._lock.notify_all()

    def _read_stderr(self) -> None:
        for line in iter(self.process.stderr.readline, b""):
            self.stderr_lines.append(line.decode("utf-8", errors="replace"))

    def _wake(self) -> None:
        with self._lock:
            self._lock.notify_all()
