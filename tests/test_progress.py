"""Training progress on disk and on screen: history lines that survive a torn write, TensorBoard
event files read back record by record, report merges, and the progress line's numbers."""

from __future__ import annotations

import io
import json
import struct
from pathlib import Path

import jax
import pytest
from pydantic import ValidationError
from rich.console import Console
from tensorboardX.proto.event_pb2 import Event

from genhrl_dsl.train.progress import History, Progress, Report, TensorBoard, device_name


# ---------------------------------------------------------------- history


def test_history_round_trips_and_survives_a_torn_last_line(tmp_path) -> None:
    path = tmp_path / "skills" / "reach" / "history.jsonl"
    history = History(path)
    records = [{"env_steps": 512 * k, "wall_s": 0.5 * k, "success_rate": k / 10, "loss/total": -1.5} for k in (1, 2, 3)]
    for record in records:
        history.append(record)
    assert History.read(path) == records
    with path.open("a", encoding="utf-8") as handle:
        handle.write('{"env_steps": 2048, "wall_s": 2')  # a kill in the middle of a line
    assert History.read(path) == records

    reopened = History(path)  # cuts the torn line off, so the next line starts clean
    assert path.read_text(encoding="utf-8").endswith('"loss/total":-1.5}\n')
    reopened.append({"env_steps": 2048, "wall_s": 2.0, "success_rate": 0.4})
    assert History.read(path) == [*records, {"env_steps": 2048, "wall_s": 2.0, "success_rate": 0.4}]
    assert len(path.read_text(encoding="utf-8").splitlines()) == 4


def test_history_resumed_from_a_checkpoint_drops_the_lines_after_it(tmp_path) -> None:
    path = tmp_path / "history.jsonl"
    history = History(path)
    for k in range(1, 6):
        history.append({"env_steps": 100 * k})
    History(path, resume_from=300).append({"env_steps": 400, "again": True})
    assert History.read(path) == [{"env_steps": 100}, {"env_steps": 200}, {"env_steps": 300}, {"env_steps": 400, "again": True}]
    assert History.read(tmp_path / "missing.jsonl") == []


# ---------------------------------------------------------------- tensorboard


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli), bit by bit: TFRecord's checksum, independent of tensorboardX's."""
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def masked(crc: int) -> int:
    return ((((crc >> 15) | (crc << 17)) & 0xFFFFFFFF) + 0xA282EAD8) & 0xFFFFFFFF


def read_events(path: Path) -> list[Event]:
    """The records of a TFRecord event file: length, its masked CRC, data, the data's masked CRC."""
    events, data, offset = [], path.read_bytes(), 0
    while offset < len(data):
        header = data[offset : offset + 8]
        (length,) = struct.unpack("<Q", header)
        (header_crc,) = struct.unpack("<I", data[offset + 8 : offset + 12])
        assert header_crc == masked(crc32c(header))
        payload = data[offset + 12 : offset + 12 + length]
        (payload_crc,) = struct.unpack("<I", data[offset + 12 + length : offset + 16 + length])
        assert payload_crc == masked(crc32c(payload))
        events.append(Event.FromString(payload))
        offset += 16 + length
    return events


def test_tensorboard_writes_scalars_an_event_reader_gets_back(tmp_path) -> None:
    logdir = tmp_path / "tb" / "reach"
    with TensorBoard(logdir) as board:
        for update in range(1, 4):
            board.scalars(1024 * update, {"success_rate": update / 4, "loss/total": -float(update)})
    (event_file,) = logdir.glob("events.out.tfevents.*")
    scalars = {
        (value.tag, event.step): value.simple_value
        for event in read_events(event_file)
        for value in event.summary.value
    }
    assert scalars == {
        **{("success_rate", 1024 * k): pytest.approx(k / 4) for k in range(1, 4)},
        **{("loss/total", 1024 * k): pytest.approx(-k) for k in range(1, 4)},
    }


# ---------------------------------------------------------------- report


ENTRY = {
    "env_steps": 1000, "wall_s": 12.5, "successes": 40, "final_success_rate": 0.8, "steps_per_s": 80.0,
    "status": "done", "card": "cpu",
}


def test_report_updates_one_entry_and_keeps_the_others(tmp_path) -> None:
    path = tmp_path / "report.json"
    report = Report(path)
    assert report.read() == {} and report.skill("reach_a") == {}
    report.update("skills", "reach_a", ENTRY)
    report.update("skills", "reach_b", ENTRY | {"status": "budget", "env_steps": 2000})
    report.update("flat", "reach_a_then_b", ENTRY | {"status": "interrupted"})
    on_disk = json.loads(path.read_text(encoding="utf-8"))
    on_disk["note"] = "added by hand"
    path.write_text(json.dumps(on_disk), encoding="utf-8")

    Report(path).update("skills", "reach_a", ENTRY | {"env_steps": 3000})
    assert json.loads(path.read_text(encoding="utf-8")) == {
        "skills": {"reach_a": ENTRY | {"env_steps": 3000}, "reach_b": ENTRY | {"status": "budget", "env_steps": 2000}},
        "flat": {"reach_a_then_b": ENTRY | {"status": "interrupted"}},
        "note": "added by hand",
    }
    assert report.skill("reach_b")["env_steps"] == 2000
    assert report.skill("reach_a_then_b", "flat")["status"] == "interrupted"
    assert [entry.name for entry in tmp_path.iterdir()] == ["report.json"]


def test_report_refuses_entries_off_the_schema(tmp_path) -> None:
    report = Report(tmp_path / "report.json")
    with pytest.raises(ValidationError):
        report.update("skills", "reach", ENTRY | {"status": "finished"})
    with pytest.raises(ValidationError):
        report.update("skills", "reach", {key: value for key, value in ENTRY.items() if key != "card"})
    with pytest.raises(ValueError, match="'skills' or 'flat'"):
        report.update("other", "reach", ENTRY)
    assert not (tmp_path / "report.json").exists()


def test_device_name_is_the_device_kind_and_count() -> None:
    kind = jax.local_devices()[0].device_kind
    assert device_name(1) == kind
    assert device_name(2) == f"2 x {kind}"
    assert device_name() == (kind if jax.local_device_count() == 1 else f"{jax.local_device_count()} x {kind}")


# ---------------------------------------------------------------- progress


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_progress_off_a_terminal_prints_a_plain_line_every_interval(tmp_path) -> None:
    output, clock = io.StringIO(), Clock()
    console = Console(file=output, force_terminal=False, width=40)
    with Progress("reach", budget=20_000, target_successes=100, interval_s=10.0, console=console, clock=clock) as progress:
        clock.now += 4
        progress.update(env_steps=2_000, successes=4, success_rate=0.25)
        assert output.getvalue() == ""  # less than interval_s since the start
        clock.now += 6
        progress.update(env_steps=5_000, successes=10, success_rate=0.4)
        clock.now += 5
        progress.update(env_steps=7_500, successes=60, success_rate=0.5)
    lines = output.getvalue().splitlines()
    # 5,000 steps in 10 s: 500/s, 15,000 left: 30 s; 10 successes in 10 s: 90 s to 100.
    assert lines[0] == (
        "reach: 5,000 / 20,000 env steps (25.0%) | 500 steps/s | success rate 40.0% | successes 10 / 100 | ETA 0:00:30"
    )
    # At exit: 7,500 in 15 s, 12,500 left: 25 s; 60 successes in 15 s: 10 s to 100, sooner.
    assert lines[1] == (
        "reach: 7,500 / 20,000 env steps (37.5%) | 500 steps/s | success rate 50.0% | successes 60 / 100 | ETA 0:00:10"
    )
    assert len(lines) == 2


def test_progress_of_a_resumed_run_rates_only_its_own_steps() -> None:
    output, clock = io.StringIO(), Clock()
    console = Console(file=output, force_terminal=False)
    with Progress(
        "flat reach", budget=10_000, env_steps=6_000, successes=30, interval_s=0.0, console=console, clock=clock,
    ) as progress:
        assert progress.eta_s() is None
        clock.now += 2
        progress.update(env_steps=7_000, successes=31, success_rate=0.1)
    assert output.getvalue().splitlines() == [  # the closing line is not repeated
        "flat reach: 7,000 / 10,000 env steps (70.0%) | 500 steps/s | success rate 10.0% | successes 31 | ETA 0:00:06"
    ]


def test_progress_on_a_terminal_draws_a_rich_bar_with_the_numbers() -> None:
    output, clock = io.StringIO(), Clock()
    console = Console(file=output, force_terminal=True, width=200)
    with Progress("reach", budget=20_000, target_successes=100, console=console, clock=clock) as progress:
        clock.now += 10
        progress.update(env_steps=5_000, successes=10, success_rate=0.4)
    screen = output.getvalue()
    assert "reach" in screen and "━" in screen
    assert "5,000 / 20,000 env steps (25.0%) | 500 steps/s | success rate 40.0% | successes 10 / 100 | ETA 0:00:30" in screen
