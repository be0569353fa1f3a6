"""Faults from outside the data: signals, unwritable outputs, a full disk, a missing log.

Each ends with one clear line and its exit code, never a traceback, and leaves no
temporary or partial file behind.
"""

import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time
import types

import pytest
from helpers import SAMPLES, default_signals
from typer.testing import CliRunner

from haulcli.cli import app
from haulcli.synth import cycles as synth

CYCLE = str(SAMPLES / "cycle.csv")


@pytest.fixture(scope="module")
def long_log(tmp_path_factory):
    """A log long enough that a signal lands while it is being analyzed: about 9 s of
    work here, its temporary seen after about 1.5 s, so a test process that a loaded
    machine holds back for a few seconds still signals a run in progress."""
    path = tmp_path_factory.mktemp("long") / "long.parquet"
    synth.write(path, 1, 3, seconds=1_000_000)
    return path


def _haulcli(*args, **kwargs):
    kwargs.setdefault("preexec_fn", default_signals)
    return subprocess.Popen(
        [sys.executable, "-m", "haulcli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _wait_for_temporary(folder, process, limit=60.0):
    """Until the run has a temporary output open (it is mid-write)."""
    start = time.monotonic()
    while time.monotonic() - start < limit and process.poll() is None:
        if folder.exists() and any(p.name.endswith(".tmp") for p in folder.iterdir()):
            return True
        time.sleep(0.02)
    return False


@pytest.mark.parametrize(
    ("signum", "code", "said"),
    [
        (signal.SIGTERM, 143, "stopped by SIGTERM"),
        (signal.SIGINT, 130, "interrupted (Ctrl-C)"),
        (signal.SIGHUP, 129, "stopped by SIGHUP"),
    ],
)
def test_a_signal_mid_run_stops_cleanly(tmp_path, long_log, signum, code, said):
    out = tmp_path / "out"
    process = _haulcli("analyze", long_log, "--out", out, "--quiet")
    assert _wait_for_temporary(out, process), process.communicate()
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == code, stderr
    assert said in stderr and "Traceback" not in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert sorted(os.listdir(out)) == []  # no temporary, no partial set


def _started(*args):
    """haulcli with ``args``, returned once its own code runs: Python reports each import
    as it completes (``-X importtime``), and the first of the command line's modules
    (``haulcli.cli.*``) is imported inside the guard of ``haulcli.__main__``. Before
    that, while the interpreter itself starts, an interrupt is Python's to report. The
    stderr lines are collected on a thread (``lines``), the import times left out."""
    process = subprocess.Popen(
        [sys.executable, "-X", "importtime", "-m", "haulcli", *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_signals,
    )
    lines, ready = [], threading.Event()

    def read():
        for line in process.stderr:
            if not line.startswith("import time:"):
                lines.append(line)
            elif "haulcli.cli." in line:
                ready.set()
        ready.set()  # the process ended (it says why in the lines)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert ready.wait(120), "haulcli did not start within 120 s"
    return process, reader, lines


@pytest.mark.parametrize("delay", [0.0, 0.02, 0.1, 0.3, 0.6])
def test_ctrl_c_during_start_up_is_one_line(delay):
    """A Ctrl-C at any moment once haulcli's code runs: while the command line loads,
    while the command runs, or after it finished while the interpreter shuts down."""
    process, reader, lines = _started("analyze", "--help")
    time.sleep(delay)
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    process.wait(timeout=120)
    reader.join(timeout=120)
    stderr = "".join(lines)
    assert "Traceback" not in stderr and "Exception ignored" not in stderr, stderr
    # 0: done before the signal; 1: click's own "Aborted!"; -SIGINT: the signal came as
    # the interpreter's last step, its handlers gone, and ended it without a word
    assert process.returncode in (0, 1, 130, -signal.SIGINT), stderr
    said = stderr.strip().splitlines()
    assert len(said) <= 1, stderr
    assert not said or "interrupted (Ctrl-C)" in stderr or "Aborted" in stderr, stderr


#: A command that finishes (exit 3) and leaves a thread that, once the interpreter shuts
#: down (the main thread done), sends Ctrl-C while the shutdown waits for it.
LATE_CTRL_C = """
import os, signal, sys, threading, time
from haulcli.cli import _guard

def app():
    def late():
        while threading.main_thread().is_alive():
            time.sleep(0.005)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(30)

    threading.Thread(target=late).start()
    print("done", flush=True)
    sys.exit(3)

_guard.main(app)
"""


def test_ctrl_c_after_the_command_finished_says_nothing():
    """A Ctrl-C that lands while the interpreter shuts down after a finished command
    (waiting for a thread in ``threading._shutdown``): no traceback, the command's own
    exit code, at once."""
    done = subprocess.run(
        [sys.executable, "-c", LATE_CTRL_C], capture_output=True, text=True, timeout=120
    )
    assert done.stdout == "done\n"
    assert done.stderr == "" and done.returncode == 3, done.stderr


def test_a_signal_after_the_command_finished_ends_it_quietly():
    """SIGTERM in the same spot: the same, quietly with the command's exit code."""
    code = LATE_CTRL_C.replace("signal.SIGINT)", "signal.SIGTERM)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stderr == "" and done.returncode == 3, done.stderr


def test_a_signal_inside_the_import_machinery_comes_again(monkeypatch):
    """Raised inside Python's import machinery, the interruption could surface in one of
    its callbacks, printed there with a traceback and lost: it is sent again instead, a
    moment later; anywhere else it is raised."""
    from haulcli.cli import _guard

    again = []
    monkeypatch.setattr(_guard, "_again", again.append)
    monkeypatch.setitem(_guard.received, "signum", None)
    code = types.SimpleNamespace(co_filename="<frozen importlib._bootstrap>")
    assert _guard._interrupt(signal.SIGINT, types.SimpleNamespace(f_code=code)) is None
    assert _guard._stop(signal.SIGTERM, types.SimpleNamespace(f_code=code)) is None
    assert again == [signal.SIGINT, signal.SIGTERM]
    with pytest.raises(KeyboardInterrupt):
        _guard._interrupt(signal.SIGINT, sys._getframe())
    with pytest.raises(_guard.Stopped):
        _guard._stop(signal.SIGTERM, sys._getframe())


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, long_log):
    out = tmp_path / "out"
    out.mkdir()

    def cap():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # the write fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))

    process = _haulcli("analyze", long_log, "--out", out, "--quiet", preexec_fn=cap)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 1, stderr
    assert "cannot write its outputs" in stderr and "File too large" in stderr
    assert "Traceback" not in stderr
    assert os.listdir(out) == []


@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("afile", "is a file, not a folder"),
        ("afile/below", "cannot write there (Not a directory)"),
    ],
)
def test_an_unusable_out_is_a_usage_error_before_any_work(tmp_path, out, message):
    (tmp_path / "afile").write_text("x")
    result = CliRunner().invoke(app, ["analyze", CYCLE, "--out", str(tmp_path / out)])
    assert result.exit_code == 2 and message in result.stderr
    assert "Traceback" not in result.output


def test_a_folder_in_the_way_of_an_output_costs_that_log_alone(tmp_path):
    """One output's name taken by a folder: analyze says nothing of the log was written
    and leaves its earlier set as it was; batch reports that log, goes on and writes the
    fleet."""
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("a.csv", "b.csv"):
        (logs / name).write_bytes((SAMPLES / "cycle.csv").read_bytes())
    for command in ("analyze", "batch"):
        out = tmp_path / command
        first = CliRunner().invoke(app, [command, str(logs), "--out", str(out), "-q"])
        assert first.exit_code == 0, first.output
        before = {p.name: p.read_bytes() for p in out.glob("a.*")}
        (out / "a.seconds.csv").mkdir()  # this run's per-second table cannot go there
        args = [command, str(logs), "--out", str(out), "-q", "--seconds", "csv", "--force"]
        result = CliRunner().invoke(app, args[:-1] if command == "analyze" else args)
        assert result.exit_code == 1, result.output
        assert "Traceback" not in result.output and "internal error" not in result.output
        assert f"{logs / 'a.csv'}: cannot write its outputs in {out} (Is a directory: " in (
            result.stderr.replace("\n", " ")
        )
        after = {p.name: p.read_bytes() for p in out.glob("a.*") if p.is_file()}
        assert after == before  # the earlier set, whole and unchanged
        assert (out / "b.seconds.csv").is_file() and (out / "b.summary.json").is_file()
        assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    assert (tmp_path / "batch" / "fleet" / "summary.json").is_file()


def test_a_read_only_out_is_refused(tmp_path, monkeypatch):
    out = tmp_path / "ro"
    out.mkdir()

    def refuse(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr("tempfile.mkstemp", refuse)
    result = CliRunner().invoke(app, ["analyze", CYCLE, "--out", str(out)])
    assert result.exit_code == 2
    assert f"--out {out}: cannot write there (Read-only file system)" in result.stderr


def test_a_missing_log_is_a_usage_error_and_writes_nothing(tmp_path):
    result = CliRunner().invoke(
        app, ["analyze", str(tmp_path / "gone.csv"), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 2 and "gone.csv: no such file or folder" in result.stderr
    assert not (tmp_path / "o").exists()


def test_a_flag_value_gets_a_hint(tmp_path):
    result = CliRunner().invoke(app, ["analyze", CYCLE, "--out", str(tmp_path), "--plot", "true"])
    assert result.exit_code == 2
    assert (
        "'true' was taken as a log" in result.stderr
        and "write --plot, not --plot true" in result.stderr
    )
    assert not list(tmp_path.iterdir())


def test_an_unexpected_error_is_one_line_asking_for_a_report(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr("haulcli.jobs.analyze_log", broken)
    result = CliRunner().invoke(app, ["analyze", CYCLE, "--out", str(tmp_path)])
    assert result.exit_code == 1
    assert f"internal error on {CYCLE}: ZeroDivisionError: division by zero" in result.stderr
    assert "please report it" in result.stderr and "Traceback" not in result.output
    debug = CliRunner().invoke(app, ["--debug", "analyze", CYCLE, "--out", str(tmp_path)])
    assert isinstance(debug.exception, ZeroDivisionError)


def test_outputs_in_the_input_folder_are_not_read_as_logs(tmp_path):
    (tmp_path / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    runner = CliRunner()
    for _ in range(2):
        result = runner.invoke(
            app, ["analyze", str(tmp_path), "--out", str(tmp_path), "--seconds", "csv", "--quiet"]
        )
        assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("cycle.")) == [
        "cycle.csv",
        "cycle.cycles.csv",
        "cycle.cycles.parquet",
        "cycle.damage.parquet",
        "cycle.envelopes.parquet",
        "cycle.events.csv",
        "cycle.rainflow.parquet",
        "cycle.seconds.csv",
        "cycle.summary.json",
    ]


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_log_that_became_bad_keeps_its_last_good_set(tmp_path):
    """A re-run the data stop leaves the last good set byte for byte (its figures, its
    tables and its summary), says so, and writes its own problems beside it; the next
    good run removes that record. With no good set before, the failed summary alone."""
    log = tmp_path / "log.csv"
    log.write_bytes((SAMPLES / "cycle.csv").read_bytes())
    out = tmp_path / "out"
    runner = CliRunner()
    args = ["analyze", str(log), "--out", str(out), "--quiet", "--plot"]
    assert runner.invoke(app, args).exit_code == 0
    good = _files(out)
    assert "log.seconds.parquet" in good and "log.tires.png" in good
    for bad in (["--map", "LR=Nope"], ["--strict"]):  # an option's typo, a log gone bad
        if bad == ["--strict"]:
            log.write_bytes((SAMPLES / "cycle_faulty.csv").read_bytes())
        result = runner.invoke(app, [*args, *bad])
        assert result.exit_code == 1
        assert "the last good outputs are kept as they were" in result.stderr
        assert "log.failed.json" in result.stderr
        now = _files(out)
        failed = json.loads(now.pop("log.failed.json"))
        assert now == good  # not one file of the good set touched
        assert failed["quality"]["status"] == "failed" and failed["problems"]
    log.write_bytes((SAMPLES / "cycle.csv").read_bytes())
    # The record's removal needs a good run, not its figures drawn again.
    assert runner.invoke(app, [a for a in args if a != "--plot"]).exit_code == 0
    assert "log.failed.json" not in _files(out)
    fresh = tmp_path / "fresh"
    log.write_bytes((SAMPLES / "cycle_faulty.csv").read_bytes())
    result = runner.invoke(app, ["analyze", str(log), "--out", str(fresh), "--strict"])
    assert result.exit_code == 1 and "kept as they were" not in result.stderr
    assert sorted(_files(fresh)) == ["log.summary.json"]


def test_a_batch_lists_a_failed_rerun_as_failed_beside_its_kept_set(tmp_path):
    log = tmp_path / "logs" / "T01.csv"
    log.parent.mkdir()
    log.write_bytes((SAMPLES / "cycle.csv").read_bytes())
    out = tmp_path / "out"
    args = ["batch", str(log.parent), "--out", str(out), "--jobs", "1", "--quiet"]
    assert CliRunner().invoke(app, args).exit_code == 0
    good = (out / "T01.summary.json").read_bytes()
    log.write_bytes((SAMPLES / "cycle_faulty.csv").read_bytes())
    assert CliRunner().invoke(app, [*args, "--strict"]).exit_code == 1
    assert (out / "T01.summary.json").read_bytes() == good
    rows = (out / "fleet" / "logs.csv").read_text().splitlines()
    assert rows[1].split(",")[2] == "failed", rows


@pytest.mark.parametrize("command", ["analyze", "batch"])
def test_a_ctrl_c_a_library_swallowed_still_stops_the_run(tmp_path, monkeypatch, command):
    """pyarrow swallows an exception raised in the Python code it calls while turning a
    timestamp into Python: a Ctrl-C landing there was lost, and the run went on to exit 0
    (1 run in about 20 of the signal test, on a loaded machine). The signal is remembered
    and raised again at the next chunk."""
    import signal as signals

    from haulcli.cli import _guard
    from haulcli.io import validation

    real = validation.time_values

    def swallowed(time):
        _guard.received["signum"] = signals.SIGINT  # what the handler records, then lost
        return real(time)

    monkeypatch.setattr(validation, "time_values", swallowed)
    out = tmp_path / "out"
    args = [command, CYCLE, "--out", str(out)] + (["--jobs", "1"] if command == "batch" else [])
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 130, result.output
    assert "interrupted (Ctrl-C)" in result.stderr
    files = [p for p in out.rglob("*") if p.is_file()] if out.exists() else []
    assert files == []  # nothing of the log: not a half set, not a whole one
