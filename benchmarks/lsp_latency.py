"""How soon the language server shows diagnostics after an edit, as an editor sees it.

Starts `genhrlc lsp` over stdio, opens the standard course (`specs/obstacle_course.genhrl`) and
then, `--edits` times: types a typo (one incremental change, `block` -> `blokc`, as a keystroke
arrives) and times until the `publishDiagnostics` carrying its GH101 arrives; then undoes it and
times until the diagnostics are empty again and until `$/genhrl/checked` says the whole analysis
(the analysis passes included) is done. Times run from just before the change is written to the
server's stdin to when the client's reader thread has the notification, so they include the
debounce delay, the JSON-RPC round trip and the check itself. Goal: typo -> diagnostic within
150 ms (median).

    .venv/bin/python benchmarks/lsp_latency.py              # 30 edits
    .venv/bin/python benchmarks/lsp_latency.py --edits 100
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from genhrl_dsl.lsp.client import LspClient

REPO = Path(__file__).resolve().parents[1]
STANDARD = REPO / "specs" / "obstacle_course.genhrl"
SHARED_MENAGERIE = REPO.parent / "shared" / "menagerie"
GOAL_MS = 150.0
TIMEOUT_S = 120.0
TYPO_AT = "dist_xy(g1, block)"


def environment(cache: Path) -> dict[str, str]:
    path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p)
    env = {**os.environ, "GENHRL_CACHE_DIR": str(cache), "PYTHONPATH": path}
    if "MENAGERIE_ROOT" not in env and SHARED_MENAGERIE.is_dir():
        env["MENAGERIE_ROOT"] = str(SHARED_MENAGERIE)
    return env


def typo_range(text: str) -> dict:
    offset = text.index(TYPO_AT) + len("dist_xy(g1, ")
    line = text.count("\n", 0, offset)
    character = offset - (text.rfind("\n", 0, offset) + 1)
    return {"start": {"line": line, "character": character}, "end": {"line": line, "character": character + len("block")}}


def edit_and_wait(client: LspClient, uri: str, version: int, change: dict, wanted) -> tuple[float, float]:
    """Send one change; milliseconds until the first diagnostics of `version` satisfying
    `wanted`, and until the version is checked completely."""
    mark = client.mark()
    sent = time.perf_counter()
    client.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version}, "contentChanges": [change]})

    def shown(params) -> bool:
        return params["uri"] == uri and params.get("version") == version and wanted(params["diagnostics"])

    diagnostics = client.wait_for("textDocument/publishDiagnostics", shown, after=mark, timeout=TIMEOUT_S)
    checked = client.wait_for("$/genhrl/checked", lambda p: p["uri"] == uri and p["version"] == version, after=mark, timeout=TIMEOUT_S)
    return (diagnostics.received - sent) * 1000, (checked.received - sent) * 1000


def row(name: str, samples: list[float]) -> str:
    ordered = sorted(samples)
    p90 = ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))]
    return f"{name:<44} {statistics.median(ordered):>8.1f} {p90:>8.1f} {ordered[-1]:>8.1f}"


def main(argv: list[str] | None = None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--edits", type=int, default=30, help="typo/undo rounds (default 30)")
    options.add_argument("--cache", type=Path, help="robot-table cache folder to use (default: a fresh one, so the open is cold)")
    arguments = options.parse_args(argv)
    text = STANDARD.read_text(encoding="utf-8")
    uri = STANDARD.as_uri()
    where = typo_range(text)
    with tempfile.TemporaryDirectory(prefix="genhrl-lsp-bench-") as scratch:
        cache = arguments.cache.resolve() if arguments.cache else Path(scratch)
        client = LspClient([sys.executable, "-m", "genhrl_dsl", "lsp"], env=environment(cache), cwd=str(REPO))
        try:
            started = time.perf_counter()
            client.request("initialize", {"processId": os.getpid(), "rootUri": REPO.as_uri(), "capabilities": {}}, TIMEOUT_S)
            client.notify("initialized", {})
            initialised = time.perf_counter()
            mark = client.mark()
            client.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "genhrl", "version": 1, "text": text}})
            opened = client.wait_for("$/genhrl/checked", lambda p: p["uri"] == uri, after=mark, timeout=TIMEOUT_S)
            if opened.params["diagnostics"]:
                print(f"note: the standard course has {opened.params['diagnostics']} diagnostics in the server", file=sys.stderr)
            typo_ms, cleared_ms, complete_ms = [], [], []
            version = 1
            for _ in range(arguments.edits):
                version += 1
                shown, _ = edit_and_wait(client, uri, version, {"range": where, "text": "blokc"}, lambda ds: any(d["code"] == "GH101" for d in ds))
                typo_ms.append(shown)
                version += 1
                cleared, complete = edit_and_wait(client, uri, version, {"range": where, "text": "block"}, lambda ds: not ds)
                cleared_ms.append(cleared)
                complete_ms.append(complete)
            client.shutdown(TIMEOUT_S)
        finally:
            client.kill()
    print(f"genhrlc lsp, {STANDARD.relative_to(REPO)} ({text.count(chr(10))} lines), {arguments.edits} typo/undo rounds; "
          f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs")
    tables = "warm" if arguments.cache else "cold"
    print(f"start-up: initialize {1000 * (initialised - started):.0f} ms; open -> checked ({tables} robot tables) "
          f"{1000 * (opened.received - initialised):.0f} ms")
    print(f"{'milliseconds after the change':<44} {'median':>8} {'p90':>8} {'max':>8}")
    print(row("typo -> its GH101 diagnostic", typo_ms))
    print(row("undo -> diagnostics cleared", cleared_ms))
    print(row("undo -> whole analysis done (passes too)", complete_ms))
    median = statistics.median(typo_ms)
    verdict = "ok" if median <= GOAL_MS else "SLOWER THAN GOAL"
    print(f"goal: typo -> diagnostic <= {GOAL_MS:.0f} ms (median): {median:.1f} ms, {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
