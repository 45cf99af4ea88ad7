"""A scripted stand-in for the providers' HTTP APIs, on 127.0.0.1, for the generate tests.

It speaks each wire protocol as the official SDKs send and expect it: OpenAI chat completions
(`POST /v1/chat/completions`, plain answers or custom-tool calls), Anthropic Messages
(`POST /v1/messages`) and Gemini (`POST /v1beta/models/M:generateContent`). Each request takes
the next step of a script: an answer, an HTTP error with headers, or a stall longer than the
client's timeout. Every request is kept (path, headers, JSON body) for the tests to inspect.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


@dataclass(frozen=True)
class Answer:
    text: str


@dataclass(frozen=True)
class Failure:
    status: int
    headers: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Stall:
    seconds: float


@dataclass
class Request:
    path: str
    headers: dict[str, str]
    body: dict


class ScriptedServer:
    """`with ScriptedServer(steps) as server:` serves `steps` in order, then answers 500."""

    def __init__(self, steps: list):
        self.steps = list(steps)
        self.requests: list[Request] = []
        self._lock = threading.Lock()
        self._http = ThreadingHTTPServer(("127.0.0.1", 0), _handler(self))
        self._http.daemon_threads = True
        self._thread = threading.Thread(target=self._http.serve_forever, daemon=True)

    @property
    def root(self) -> str:
        return f"http://127.0.0.1:{self._http.server_address[1]}"

    def __enter__(self) -> "ScriptedServer":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._http.shutdown()
        self._http.server_close()

    def next_step(self, request: Request):
        with self._lock:
            self.requests.append(request)
            return self.steps.pop(0) if self.steps else Failure(500)


def _handler(server: ScriptedServer):
    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

        def do_POST(self) -> None:
            length = int(self.headers.get("content-length", 0))
            body = json.loads(self.rfile.read(length) or b"{}")
            request = Request(self.path, {k.lower(): v for k, v in self.headers.items()}, body)
            step = server.next_step(request)
            if isinstance(step, Stall):
                time.sleep(step.seconds)
                return
            if isinstance(step, Failure):
                self._send(step.status, {"error": {"message": "scripted failure", "type": "error", "code": step.status, "status": "UNAVAILABLE"}}, step.headers)
                return
            self._send(200, _answer(request, step.text))

        def _send(self, status: int, payload: dict, headers: dict[str, str] | None = None) -> None:
            data = json.dumps(payload).encode()
            self.send_response(status)
            self.send_header("content-type", "application/json")
            self.send_header("content-length", str(len(data)))
            for key, value in (headers or {}).items():
                self.send_header(key, value)
            self.end_headers()
            self.wfile.write(data)

    return Handler


def _answer(request: Request, text: str) -> dict:
    usage_in, usage_out = len(json.dumps(request.body)) // 4, len(text) // 4
    if request.path.endswith("/chat/completions"):
        tools = request.body.get("tools")
        message = {"role": "assistant", "content": text}
        if tools:
            name = tools[0]["custom"]["name"]
            message = {"role": "assistant", "content": None, "tool_calls": [
                {"id": "call_1", "type": "custom", "custom": {"name": name, "input": text}}]}
        return {
            "id": "chatcmpl-1", "object": "chat.completion", "created": 0, "model": request.body["model"],
            "choices": [{"index": 0, "message": message, "finish_reason": "tool_calls" if tools else "stop"}],
            "usage": {"prompt_tokens": usage_in, "completion_tokens": usage_out, "total_tokens": usage_in + usage_out},
        }
    if request.path.endswith("/messages"):
        return {
            "id": "msg_1", "type": "message", "role": "assistant", "model": request.body["model"],
            "content": [{"type": "text", "text": text}], "stop_reason": "end_turn", "stop_sequence": None,
            "usage": {"input_tokens": usage_in, "output_tokens": usage_out},
        }
    if ":generateContent" in request.path:
        return {
            "candidates": [{"content": {"role": "model", "parts": [{"text": text}]}, "finishReason": "STOP", "index": 0}],
            "usageMetadata": {"promptTokenCount": usage_in, "candidatesTokenCount": usage_out, "totalTokenCount": usage_in + usage_out},
            "modelVersion": "scripted",
        }
    raise ValueError(f"no provider serves {request.path}")
