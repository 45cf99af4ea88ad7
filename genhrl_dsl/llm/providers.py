"""One thin adapter per provider SDK, and the one retry policy they all share.

Each adapter turns a conversation (a system prompt plus user/assistant turns) into one call of
its official SDK and maps that SDK's failures onto `ProviderError` kinds, so the CLI prints one
line per kind whatever the provider. The SDKs' own retries are switched off: retries happen
here, bounded, honouring `Retry-After`, identical for every provider and testable.

Keys come from the environment and live only inside the SDK client; nothing here returns,
logs or records them.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable, Literal, Protocol

ProviderName = Literal["gemini", "anthropic", "openai"]
GrammarMode = Literal["off", "openai-tool", "vllm"]
ErrorKind = Literal["missing_key", "auth", "rate_limit", "server", "timeout", "unreachable", "bad_request", "empty"]

KEY_VARIABLES: dict[str, tuple[str, ...]] = {
    "gemini": ("GEMINI_API_KEY", "GOOGLE_API_KEY"),
    "anthropic": ("ANTHROPIC_API_KEY",),
    "openai": ("OPENAI_API_KEY",),
}
DEFAULT_MODELS = {"gemini": "gemini-2.5-pro", "anthropic": "claude-sonnet-4-5", "openai": "gpt-5"}
RETRIED: frozenset[str] = frozenset({"rate_limit", "server", "timeout", "unreachable"})
KEYLESS = "no-key"
"""Sent to a local server (`--base-url`) when no key is set: the SDKs refuse to run without one."""
TOOL_NAME = "write_genhrl"


class ProviderError(Exception):
    """A provider call that failed for a reason the user must act on (or wait out)."""

    def __init__(self, kind: ErrorKind, message: str, retry_after: float | None = None):
        super().__init__(message)
        self.kind = kind
        self.retry_after = retry_after


@dataclass(frozen=True)
class ProviderConfig:
    provider: ProviderName
    model: str
    base_url: str | None = None
    timeout_s: float = 120.0
    max_retries: int = 3
    max_retry_wait_s: float = 60.0
    """Longest wait before a retry, whatever `Retry-After` asks for."""
    max_tokens: int = 8192
    grammar_mode: GrammarMode = "off"


@dataclass(frozen=True)
class Completion:
    text: str
    input_tokens: int | None
    output_tokens: int | None
    attempts: int = 1
    waits_s: tuple[float, ...] = field(default=())


Message = dict[str, str]
"""{"role": "user" | "assistant", "content": text}."""


class ChatModel(Protocol):
    def __call__(self, system: str, messages: list[Message], grammar: str | None) -> Completion: ...


def api_key(provider: ProviderName, environ: dict[str, str] | None = None) -> str | None:
    environ = os.environ if environ is None else environ
    return next((environ[v] for v in KEY_VARIABLES[provider] if environ.get(v)), None)


def connect(config: ProviderConfig, environ: dict[str, str] | None = None) -> ChatModel:
    """The adapter for `config`, with the SDK client built once (and the key read once)."""
    key = api_key(config.provider, environ)
    if key is None and config.base_url is None:
        variables = " or ".join(KEY_VARIABLES[config.provider])
        raise ProviderError("missing_key", f"no API key for {config.provider}: set {variables}")
    key = key or KEYLESS
    adapter = {"openai": _openai, "anthropic": _anthropic, "gemini": _gemini}[config.provider](config, key)
    return lambda system, messages, grammar: with_retries(lambda: adapter(system, messages, grammar), config)


def with_retries(call: Callable[[], Completion], config: ProviderConfig, sleep: Callable[[float], None] = time.sleep) -> Completion:
    """`call`, retried up to `config.max_retries` times on 429, 5xx, timeouts and refused connections."""
    waits: list[float] = []
    for attempt in range(config.max_retries + 1):
        try:
            completion = call()
        except ProviderError as error:
            if error.kind not in RETRIED or attempt == config.max_retries:
                raise
            wait = min(error.retry_after if error.retry_after is not None else 2.0 ** attempt, config.max_retry_wait_s)
            waits.append(wait)
            sleep(wait)
            continue
        return Completion(completion.text, completion.input_tokens, completion.output_tokens, attempt + 1, tuple(waits))
    raise AssertionError("unreachable: the loop returns or raises")


def _retry_after(headers) -> float | None:
    value = headers.get("retry-after") if headers is not None else None
    try:
        return max(0.0, float(value)) if value is not None else None
    except ValueError:
        return None


def _status_error(status: int, headers, detail: str, provider: str) -> ProviderError:
    if status in (401, 403):
        return ProviderError("auth", f"{provider} rejected the API key (HTTP {status})")
    if status == 429:
        return ProviderError("rate_limit", f"{provider} rate limit (HTTP 429)", _retry_after(headers))
    if status >= 500:
        return ProviderError("server", f"{provider} server error (HTTP {status})", _retry_after(headers))
    return ProviderError("bad_request", f"{provider} refused the request (HTTP {status}): {detail[:200]}")


def _openai(config: ProviderConfig, key: str):
    import openai

    client = openai.OpenAI(api_key=key, base_url=config.base_url, timeout=config.timeout_s, max_retries=0)
    where = config.base_url or "api.openai.com"

    def complete(system: str, messages: list[Message], grammar: str | None) -> Completion:
        request = {"model": config.model, "messages": [{"role": "system", "content": system}, *messages]}
        request["max_tokens" if config.base_url else "max_completion_tokens"] = config.max_tokens
        if grammar is not None and config.grammar_mode == "openai-tool":
            request["tools"] = [{"type": "custom", "custom": {
                "name": TOOL_NAME, "description": "Write the .genhrl text asked for.",
                "format": {"type": "grammar", "grammar": {"syntax": "lark", "definition": grammar}},
            }}]
            request["tool_choice"] = {"type": "custom", "custom": {"name": TOOL_NAME}}
        elif grammar is not None and config.grammar_mode == "vllm":
            request["extra_body"] = {"structured_outputs": {"grammar": grammar}}
        try:
            response = client.chat.completions.create(**request)
        except openai.APITimeoutError:
            raise ProviderError("timeout", f"openai: no answer from {where} within {config.timeout_s:g} s") from None
        except openai.APIConnectionError:
            raise ProviderError("unreachable", f"openai: cannot reach {where}") from None
        except openai.APIStatusError as error:
            raise _status_error(error.status_code, error.response.headers, str(error.message), "openai") from None
        if not response.choices:
            raise ProviderError("empty", "openai: the response has no choices")
        message = response.choices[0].message
        calls = [c for c in (message.tool_calls or []) if getattr(c, "type", None) == "custom"]
        text = calls[0].custom.input if calls else (message.content or "")
        usage = response.usage
        return Completion(text, usage.prompt_tokens if usage else None, usage.completion_tokens if usage else None)

    return complete


def _anthropic(config: ProviderConfig, key: str):
    import anthropic

    client = anthropic.Anthropic(api_key=key, base_url=config.base_url, timeout=config.timeout_s, max_retries=0)
    where = config.base_url or "api.anthropic.com"

    def complete(system: str, messages: list[Message], grammar: str | None) -> Completion:
        try:
            response = client.messages.create(model=config.model, max_tokens=config.max_tokens, system=system, messages=messages)
        except anthropic.APITimeoutError:
            raise ProviderError("timeout", f"anthropic: no answer from {where} within {config.timeout_s:g} s") from None
        except anthropic.APIConnectionError:
            raise ProviderError("unreachable", f"anthropic: cannot reach {where}") from None
        except anthropic.APIStatusError as error:
            raise _status_error(error.status_code, error.response.headers, str(error.message), "anthropic") from None
        text = "".join(block.text for block in response.content if block.type == "text")
        return Completion(text, response.usage.input_tokens, response.usage.output_tokens)

    return complete


def _gemini(config: ProviderConfig, key: str):
    from google import genai
    from google.genai import errors, types

    options = types.HttpOptions(
        base_url=config.base_url, timeout=int(config.timeout_s * 1000), retry_options=types.HttpRetryOptions(attempts=1),
    )
    client = genai.Client(api_key=key, http_options=options)
    where = config.base_url or "generativelanguage.googleapis.com"
    timeouts, refusals = _httpx_failures()

    def complete(system: str, messages: list[Message], grammar: str | None) -> Completion:
        contents = [
            types.Content(role="model" if m["role"] == "assistant" else "user", parts=[types.Part(text=m["content"])])
            for m in messages
        ]
        settings = types.GenerateContentConfig(system_instruction=system, max_output_tokens=config.max_tokens)
        try:
            response = client.models.generate_content(model=config.model, contents=contents, config=settings)
        except errors.APIError as error:
            headers = getattr(error.response, "headers", None)
            raise _status_error(error.code, headers, str(error.message), "gemini") from None
        except timeouts:
            raise ProviderError("timeout", f"gemini: no answer from {where} within {config.timeout_s:g} s") from None
        except refusals:
            raise ProviderError("unreachable", f"gemini: cannot reach {where}") from None
        usage = response.usage_metadata
        return Completion(
            response.text or "",
            usage.prompt_token_count if usage else None,
            usage.candidates_token_count if usage else None,
        )

    return complete


def _httpx_failures() -> tuple[tuple[type[BaseException], ...], tuple[type[BaseException], ...]]:
    """The timeout and connection exceptions of whichever httpx generation google-genai uses."""
    timeouts, refusals = [], []
    for module in ("httpx2", "httpx"):
        try:
            http = __import__(module)
        except ImportError:
            continue
        timeouts.append(http.TimeoutException)
        refusals.append(http.TransportError)
    return tuple(timeouts), tuple(refusals)
