"""The in-order calls on a thread of their own (haulcli.pipeline.background)."""

from __future__ import annotations

import gc
import threading
import time

import pytest

from haulcli.io import readers
from haulcli.pipeline.background import THREADS_ENV, InOrder, threads
from haulcli.synth import cycles as synth


class _Log:
    def __init__(self):
        self.seen: list[int] = []
        self.threads: set[str] = set()

    def add(self, value: int, slow: float = 0.0) -> None:
        time.sleep(slow)
        self.threads.add(threading.current_thread().name)
        self.seen.append(value)

    def fail(self) -> None:
        raise ValueError("a bad call")


def test_calls_are_made_in_order_on_one_other_thread():
    log = _Log()
    calls = InOrder(depth=2, name="tally-test")
    for i in range(50):
        calls.call(log.add, i, slow=0.001 if i % 7 == 0 else 0.0)
    calls.wait()
    assert log.seen == list(range(50))
    assert log.threads == {"tally-test"}


def test_an_error_in_a_call_is_raised_to_the_caller_and_the_later_calls_are_not_made():
    log = _Log()
    calls = InOrder()
    calls.call(log.add, 1)
    calls.call(log.fail)
    deadline = time.monotonic() + 10
    with pytest.raises(ValueError, match="a bad call"):
        while time.monotonic() < deadline:  # raised by the next call once it happened
            calls.call(log.add, 2)
            time.sleep(0.01)
    with pytest.raises(ValueError, match="a bad call"):
        calls.wait()
    assert log.seen == [1]


def test_no_call_after_wait():
    calls = InOrder()
    calls.wait()
    with pytest.raises(RuntimeError, match="after wait"):
        calls.call(_Log().add, 1)


def test_an_owner_dropped_half_way_lets_its_thread_end():
    calls = InOrder(name="tally-dropped")
    calls.call(_Log().add, 1)
    del calls
    gc.collect()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        if not any(t.name == "tally-dropped" for t in threading.enumerate()):
            break
        time.sleep(0.05)
    assert not any(t.name == "tally-dropped" for t in threading.enumerate())


def test_an_owner_dropped_after_a_call_failed_lets_its_thread_end():
    # The calls after the failed one are skipped; none may keep the owner alive.
    log = _Log()
    calls = InOrder(name="tally-failed")
    calls.call(log.fail)
    for _ in range(3):
        try:
            calls.call(log.add, 1, slow=0.01)
        except ValueError:
            break
    del calls
    gc.collect()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        gc.collect()
        if not any(t.name == "tally-failed" for t in threading.enumerate()):
            break
        time.sleep(0.05)
    assert not any(t.name == "tally-failed" for t in threading.enumerate())


def test_a_wait_interrupted_waits_again_the_next_time():
    log = _Log()
    calls = InOrder()
    calls.call(log.add, 1, slow=0.3)
    done = threading.Event()
    real = calls._done.wait

    def interrupted(timeout=None):  # the first wait is cut short, as by Ctrl-C
        if not done.is_set():
            done.set()
            raise KeyboardInterrupt
        return real(timeout)

    calls._done.wait = interrupted  # type: ignore[method-assign]
    with pytest.raises(KeyboardInterrupt):
        calls.wait()
    calls.wait()
    assert log.seen == [1]


# -- the number of threads (HAULCLI_THREADS) ------------------------------------------


def test_inline_calls_are_made_at_once_in_the_callers_thread():
    log = _Log()
    calls = InOrder(name="tally-inline", inline=True)
    calls.call(log.add, 1)
    assert log.seen == [1]  # made before call returned
    calls.call(log.add, 2)
    calls.wait()
    assert log.seen == [1, 2]
    assert log.threads == {threading.current_thread().name}
    with pytest.raises(RuntimeError, match="a call after wait"):
        calls.call(log.add, 3)
    failing = InOrder(inline=True)
    with pytest.raises(ValueError, match="a bad call"):
        failing.call(log.fail)


@pytest.mark.parametrize(
    ("value", "expected"), [("1", 1), ("2", 2), (" 4 ", 4), ("0", 2), ("-3", 2), ("two", 2)]
)
def test_the_thread_count_is_read_from_the_environment(monkeypatch, value, expected):
    monkeypatch.setenv(THREADS_ENV, value)
    assert threads() == expected
    monkeypatch.delenv(THREADS_ENV)
    assert threads() == 2


@pytest.mark.parametrize("seconds", ["parquet", "csv"])
def test_one_thread_or_two_write_the_same_bytes(run, tmp_path, monkeypatch, seconds):
    """Every output of a log (the per-second table with its cycle columns, the tallies'
    files, the summary) is the same file whether one thread does all or several share it."""
    log = tmp_path / "mixed.csv"
    synth.write(log, 3, 11, scenario="mixed", faults=("missing-sample", "gap"))
    monkeypatch.setattr(readers, "BATCH_ROWS", 997)  # many chunks, the threads overlapping
    made = {}
    for count in ("1", "2"):
        monkeypatch.setenv(THREADS_ENV, count)
        out = tmp_path / f"threads-{count}"
        result = run(
            "analyze", log, "--out", out, "--seconds", seconds, "--cycle-columns", "--quiet"
        )
        assert result.exit_code == 0, result.output
        made[count] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert len(made["1"]) >= 7 and f"mixed.seconds.{seconds}" in made["1"]
    assert made["1"] == made["2"]
