"""A batch that nothing corrupts: one batch at a time into a folder, no worker outliving
its batch, nothing stale left by a kill, outputs checked against their summaries, a full
disk a line, no hostile cell or name reaching the user, bounded input, workers that
import haulcli whatever the current folder holds."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import default_signals

from haulcli.fleet.worker import HOLD_ENV
from haulcli.synth import cycles as synth

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = Path(sys.executable).with_name("haulcli")


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """Four small logs of two trucks."""
    folder = tmp_path_factory.mktemp("fault_logs")
    synth.write(folder / "T01_2024-03-04.csv", 4, 11, scenario="haul")
    synth.write(folder / "T01_2024-03-05.csv", 4, 12, scenario="haul")
    synth.write(folder / "T02_2024-03-04.csv", 4, 13, scenario="overload")
    synth.write(folder / "T02_2024-03-05.parquet", 4, 14, scenario="haul")
    return folder


@pytest.fixture
def logs(made, tmp_path):
    copy = tmp_path / "logs"
    shutil.copytree(made, copy)
    return copy


@pytest.fixture(scope="module")
def busy_logs(tmp_path_factory):
    """Short logs of a batch that is still at work when it is killed: the batch run with
    :data:`BUSY` holds each log after its first chunk until it is stopped."""
    folder = tmp_path_factory.mktemp("busy_logs")
    first = folder / "truck_00.parquet"
    synth.write(first, 1, 5)
    for k in range(1, 4):
        shutil.copy(first, folder / f"truck_{k:02}.parquet")
    return folder


#: The environment of a batch held at work: every process holds its first log after its
#: first chunk until the batch is stopped; its per-second table, written chunk by chunk,
#: is a temporary in the output folder meanwhile.
BUSY = {**os.environ, HOLD_ENV: "0"}
BUSY_OPTIONS = ["--seconds", "parquet", "-q"]


def _leftovers(out: Path) -> list[str]:
    """Temporary or hidden files anywhere below ``out``."""
    return sorted(str(p) for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp")


# -- 1. one batch at a time ------------------------------------------------------------------


def test_a_second_batch_into_a_busy_folder_refuses_and_sweeps_nothing(run, logs, tmp_path):
    """A batch holds ``<out>/.haulcli.lock``: a second one into the same folder says who
    holds it and exits 2 at once, the first's temporaries untouched; once the first has
    gone, the same command runs (and sweeps what a killed run left)."""
    from haulcli.fleet.lock import LOCK_NAME, holding

    out = tmp_path / "out"
    out.mkdir()
    in_flight = out / ".T01_2024-03-04.summary.json.1a2b3c4d.tmp"
    in_flight.write_text("being written\n")
    with holding(out):
        record = json.loads((out / LOCK_NAME).read_text())
        assert record["pid"] == os.getpid()
        busy = run("batch", logs, "--out", out, "--jobs", "1", "-q")
        assert busy.exit_code == 2, busy.output
        assert f"another batch is writing there (pid {os.getpid()} on " in busy.stderr
        assert "give another --out" in busy.stderr
        assert in_flight.exists()
        assert not list(out.rglob("*.summary.json"))
    assert not (out / LOCK_NAME).exists()  # the lock goes with its batch
    done = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    assert done.exit_code == 0, done.output
    assert not in_flight.exists()  # nobody's now: swept
    assert _leftovers(out) == []


@pytest.mark.skipif(not SCRIPT.exists(), reason="runs the installed command")
def test_a_second_batch_started_while_one_runs_refuses(busy_logs, tmp_path):
    """Two real processes into one folder: the second refuses with exit 2 while the
    first runs on, its temporaries untouched; the first is stopped and leaves none."""
    out = tmp_path / "out"
    command = [str(SCRIPT), "batch", str(busy_logs), "--out", str(out), *BUSY_OPTIONS]
    first = subprocess.Popen(
        [*command, "--jobs", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=default_signals,
        env=BUSY,
    )
    deadline = time.monotonic() + 60
    while not list(out.glob(".*.tmp")) and time.monotonic() < deadline:  # a log in flight
        assert first.poll() is None, first.communicate()
        time.sleep(0.01)
    second = subprocess.run([*command, "--jobs", "2", "--force"], capture_output=True)
    assert first.poll() is None, "the first batch finished before the second was refused"
    assert second.returncode == 2, second.stderr
    assert b"another batch is writing there (pid " in second.stderr
    first.send_signal(signal.SIGTERM)
    _, stderr = first.communicate(timeout=120)
    assert first.returncode == 143, stderr
    assert _leftovers(out) == []


# -- 2. no orphans ---------------------------------------------------------------------------


def _children() -> dict[int, list[int]]:
    found: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            text = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        parent = int(text.rsplit(")", 1)[1].split()[1])
        found.setdefault(parent, []).append(int(entry))
    return found


def _descendants(pid: int) -> set[int]:
    tree, found, todo = _children(), set(), [pid]
    while todo:
        for child in tree.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _start_busy_batch(busy_logs, out, **popen):
    command = [str(SCRIPT), "batch", str(busy_logs), "--out", str(out), "--jobs", "2"]
    command += BUSY_OPTIONS
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=default_signals,
        env=BUSY,
        **popen,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # the forkserver and its two workers
        assert process.poll() is None, process.communicate()
        tree = _descendants(process.pid)
        if len(tree) >= 4:
            return process, tree
        time.sleep(0.01)
    process.kill()
    pytest.fail("the batch's workers never started")


def _gone_within(pids: set[int], seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return _alive(pids)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree")
def test_a_batch_killed_outright_leaves_no_process_behind(busy_logs, tmp_path):
    """kill -9 of the batch: its workers, the forkserver and the resource tracker end
    within seconds, and write no log after it."""
    out = tmp_path / "out"
    process, tree = _start_busy_batch(busy_logs, out)
    written = len(list(out.rglob("*.summary.json")))
    process.kill()
    process.communicate(timeout=30)
    left = _gone_within(tree, 20)
    assert left == set(), f"still running: {left}"
    # At most the logs the two workers were committing; none of the queued ones.
    assert len(list(out.rglob("*.summary.json"))) <= written + 2


_IDLE_WORKER = """
import os, sys, time
from haulcli.fleet.worker import worker_start
owner = int(sys.argv[1]) if len(sys.argv) > 1 else None
worker_start(1, owner) if owner else worker_start(1)
print("ready", flush=True)
os.read(os.pipe()[0], 1)  # waiting for work, as a pool worker does, forever
"""


def _idle_worker(*owner: int):
    process = subprocess.Popen(
        [sys.executable, "-c", _IDLE_WORKER, *map(str, owner)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=default_signals,
    )
    assert process.stdout.readline() == b"ready\n", process.communicate()
    return process


def test_a_worker_whose_batch_is_gone_exits():
    """A pool worker waiting for work when its batch's process ends (killed outright)
    exits by itself: it never waits for work that cannot come."""
    owner = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    worker = _idle_worker(owner.pid)
    owner.kill()
    owner.wait()
    worker.communicate(timeout=10)
    assert worker.returncode is not None


def test_sigterm_ends_a_waiting_worker_at_once():
    """SIGTERM to a pool worker with no log in hand ends it (143); with a log, the log
    stops at its next chunk first."""
    worker = _idle_worker(os.getpid())
    worker.send_signal(signal.SIGTERM)
    _, stderr = worker.communicate(timeout=10)
    assert worker.returncode == 143, stderr


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree")
def test_sigterm_to_the_process_group_ends_every_process_quietly(busy_logs, tmp_path):
    """What timeout, systemd and docker send: SIGTERM to the whole group, as soon as the
    workers are up. Exit 143, one line, no traceback, no process left, no temporary."""
    out = tmp_path / "out"
    process, tree = _start_busy_batch(busy_logs, out, start_new_session=True)
    os.killpg(process.pid, signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 143, stderr
    assert b"Traceback" not in stderr and b"InvalidStateError" not in stderr, stderr
    assert b"stopped by SIGTERM" in stderr
    assert _gone_within(tree, 20) == set()
    assert _leftovers(out) == []


def test_a_command_gives_back_the_signal_handlers_it_found(run, logs, tmp_path):
    """A library caller or a test runner keeps its own SIGTERM and SIGHUP handlers."""

    def mine(_signum, _frame):
        pass

    before = {s: signal.signal(s, mine) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        assert run("batch", logs, "--out", tmp_path / "out", "--jobs", "1", "-q").exit_code == 0
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.getsignal(signal.SIGHUP) is mine
    finally:
        for signum, handler in before.items():
            signal.signal(signum, handler)


# -- 3. nothing stale in fleet/ ----------------------------------------------------------------


def test_a_rerun_sweeps_what_a_kill_during_the_fleet_commit_left(run, logs, tmp_path):
    """Killed while the fleet tables were renamed in: a partition of the cycles moved
    aside and gone, temporaries in fleet/ and fleet/cache/. The re-run puts things right and leaves
    none of them."""
    out = tmp_path / "out"
    assert run("batch", logs, "--out", out, "--jobs", "1", "-q").exit_code == 0
    fleet = out / "fleet"
    part = next((fleet / "cycles.parquet").rglob("part-0.parquet"))
    clean = part.read_bytes()
    os.replace(part, part.parent / ".part-0.parquet.old-27256.tmp")
    (fleet / ".logs.csv.1a2b3c4d.tmp").write_text("half\n")
    (fleet / ".summary.json.old-27256.tmp").write_text("old\n")  # its target is there
    (fleet / "cache" / ".fleet.json.5e6f7a8b.tmp").write_text("{")
    trucks = fleet / "cache" / "trucks"
    (trucks / ".0123456789abcdef.json.9c8d7e6f.tmp").write_text("{")
    again = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    assert again.exit_code == 0, again.output
    assert part.read_bytes() == clean
    assert _leftovers(out) == []


# -- 8. a folder named haulcli where the batch runs ------------------------------------------


@pytest.mark.skipif(not SCRIPT.exists(), reason="runs the installed command")
def test_workers_import_haulcli_whatever_the_current_folder_holds(logs, tmp_path):
    here = tmp_path / "here"
    (here / "haulcli").mkdir(parents=True)  # empty: a namespace package, first on a path
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONSAFEPATH")}
    done = subprocess.run(
        [str(SCRIPT), "batch", str(logs), "--out", "out", "--jobs", "2"],
        cwd=here,
        env=env,
        capture_output=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert b"4 logs: 4 analyzed" in done.stdout
    assert b"ImportError" not in done.stderr


# -- 6. no hostile cell or name reaches the user ---------------------------------------------


@pytest.mark.parametrize(
    ("value", "cell"),
    [
        ('=HYPERLINK("http://x"&A1,"click")', '\'=HYPERLINK("http://x"&A1,"click")'),
        ("+cmd|'-c calc'!A1", "'+cmd|'-c calc'!A1"),
        ("-2+3", "'-2+3"),
        ("@SUM(A1)", "'@SUM(A1)"),
        ("\tx", "'\tx"),
        ("\rx", "'\rx"),
        ("-12.5", "-12.5"),  # a negative number stays a number
        ("+3", "+3"),
        ("1e-05", "1e-05"),
        ("T01", "T01"),
        (-12.5, -12.5),
    ],
)
def test_a_formula_like_text_cell_is_quoted_a_number_is_not(value, cell):
    import pyarrow as pa

    from haulcli.contract import csv_cell, spreadsheet_text
    from haulcli.io.writers import csv_cells

    assert spreadsheet_text(value) == cell
    if isinstance(value, str):  # the vectorised form says the same, and reads back
        written = csv_cells(pa.array([value])).to_pylist()[0]
        assert written.strip('"').replace('""', '"') == cell
        assert csv_cell(cell) == (csv_cell(value) if cell == value else value)


HOSTILE = {
    "js": "javascript:alert(document.domain).csv",
    "img": "<img src=x onerror=alert(1)>.csv",
    "cmd": "+cmd|'-c calc'!A1.csv",
    "link": '=HYPERLINK("http:x"&A1,"click").csv',
}


def test_hostile_names_reach_no_spreadsheet_or_terminal(run, made, tmp_path):
    """Logs named to attack whoever opens the fleet tables: every CSV cell from a name is
    text to a spreadsheet; the terminal is sent no escape sequence."""
    import csv

    logs = tmp_path / "logs"
    logs.mkdir()
    for name in (HOSTILE["cmd"], HOSTILE["link"]):
        shutil.copy(made / "T01_2024-03-04.csv", logs / name)
    (logs / "T9\x1b[2J\x1b]0;owned\x07.csv").write_text("")  # an empty log: an error line
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--jobs", "1")
    assert result.exit_code == 1, result.output
    assert "\x1b" not in result.stdout + result.stderr and "\x07" not in result.stderr
    assert "/T9.csv: " in result.stderr  # named, its escape sequences left out
    fleet = out / "fleet"
    for table in ("logs.csv", "policy.csv", "struts.csv"):
        with open(fleet / table, newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                for value in row.values():
                    assert value[:1] not in ("=", "+", "@") or value.startswith("'"), value
    with open(fleet / "logs.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert {"'" + HOSTILE["cmd"], "'" + HOSTILE["link"]} <= {row["log"] for row in rows}
    assert {"'" + HOSTILE["cmd"][:-4], "'" + HOSTILE["link"][:-4]} <= {r["truck_id"] for r in rows}


def test_hostile_names_reach_no_page(run, made, tmp_path, monkeypatch):
    """No link of the fleet report runs script, the Markdown report holds no raw HTML,
    and the HTML reports carry a Content-Security-Policy that allows no script (the
    figures left out: they are drawn from the numbers, not the names)."""
    from haulcli.reports import build

    monkeypatch.setattr(build, "log_images", lambda *args: [])
    monkeypatch.setattr(build, "fleet_images", lambda *args: [])
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in (HOSTILE["js"], HOSTILE["img"]):
        shutil.copy(made / "T01_2024-03-04.csv", logs / name)
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--jobs", "1", "--report", "-q")
    assert result.exit_code == 0, result.output
    html = next(out.rglob("fleet.report.html")).read_text()
    assert 'href="javascript:' not in html
    assert 'href="javascript%3Aalert%28document.domain%29.report.html"' in html
    for report in out.rglob("*.report.html"):
        text = report.read_text()
        assert "Content-Security-Policy" in text and "script-src" not in text
    markdown = next(out.rglob("<img*.report.md")).read_text()
    assert "<img" not in markdown and "&lt;img src=x onerror=alert(1)&gt;" in markdown


# -- 5. a full disk, a read-only folder ------------------------------------------------------


def _failing_writes(monkeypatch, where: str, error: int):
    """Every file written below a folder named ``where`` fails with ``error`` (ENOSPC:
    a full disk; EROFS, EACCES: a read-only folder), as the operating system says it."""
    import pathlib

    write_text, write_bytes = pathlib.Path.write_text, pathlib.Path.write_bytes

    def refuse(path):
        if where in Path(path).parts:
            raise OSError(error, os.strerror(error), str(path))

    def text(self, *args, **kwargs):
        refuse(self)
        return write_text(self, *args, **kwargs)

    def data(self, *args, **kwargs):
        refuse(self)
        return write_bytes(self, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "write_text", text)
    monkeypatch.setattr(pathlib.Path, "write_bytes", data)


@pytest.mark.parametrize("error", ["ENOSPC", "EROFS"])
def test_fleet_tables_on_a_full_disk_are_one_line(run, logs, tmp_path, monkeypatch, error):
    import errno

    _failing_writes(monkeypatch, "fleet", getattr(errno, error))
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    assert result.exit_code == 1, result.output
    line = result.stderr.strip()
    assert line.startswith(f"Error: cannot write the fleet tables in {out / 'fleet'} (")
    assert os.strerror(getattr(errno, error)) in line and "\n" not in " ".join(line.split())
    assert "internal error" not in result.output and "Traceback" not in result.output
    assert len(list(out.glob("*.summary.json"))) == 4  # every log done
    assert not (out / "fleet").exists()  # no empty fleet folder left
    assert _leftovers(out) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_fleet_folder_is_one_line(run, logs, tmp_path):
    out = tmp_path / "out"
    assert run("batch", logs, "--out", out, "--jobs", "1", "-q").exit_code == 0
    (out / "fleet" / "logs.csv").unlink()  # the tables must be written again
    (out / "fleet").chmod(0o555)
    try:
        result = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    finally:
        (out / "fleet").chmod(0o755)
    assert result.exit_code == 1, result.output
    assert f"cannot write the fleet tables in {out / 'fleet'} (Permission denied" in result.stderr
    assert "internal error" not in result.output


def test_analyze_figures_on_a_full_disk_say_so_and_go_on(run, logs, tmp_path, monkeypatch):
    """``analyze --plot --report`` with no room for the figures: a line for each log, the
    logs analyzed, exit 1, no internal error."""
    import errno

    from haulcli.io import writers

    atomic = writers.atomic_path

    def full(target):
        if str(target).endswith((".png", ".html", ".md")):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target))
        return atomic(target)

    monkeypatch.setattr(writers, "atomic_path", full)
    out = tmp_path / "out"
    first, second = sorted(logs.glob("T01_*.csv"))
    result = run("analyze", first, second, "--out", out, "--plot", "--report", "-q")
    assert result.exit_code == 1, result.output
    assert "internal error" not in result.output
    for log in (first, second):
        assert f"{log}: cannot write its figures and reports in {out} (No space left" in (
            " ".join(result.stderr.split())
        )
        assert (out / f"{log.stem}.summary.json").exists()


# -- 4. up to date only when every output is the file its summary records --------------------


def test_outputs_not_as_their_summary_records_are_made_again(run, logs, tmp_path):
    """A cycles file truncated, an events file emptied, an envelopes file deleted, one
    log's cycles copied over another's: each log is analyzed again with a note, the
    untouched one stays up to date, and the fleet tables are a clean run's."""
    out = tmp_path / "out"
    assert run("batch", logs, "--out", out, "--jobs", "1", "-q").exit_code == 0
    clean = {n: (out / "fleet" / n).read_bytes() for n in ("logs.csv", "policy.csv")}
    summary = json.loads((out / "T01_2024-03-04.summary.json").read_text())
    recorded = summary["outputs"]["T01_2024-03-04.cycles.parquet"]
    assert recorded["bytes"] == (out / "T01_2024-03-04.cycles.parquet").stat().st_size
    assert (
        recorded["sha256"].startswith("sha256:")
        and "T01_2024-03-04.summary.json" not in (summary["outputs"])
    )
    with open(out / "T01_2024-03-04.cycles.parquet", "r+b") as fh:
        fh.truncate(500)
    (out / "T01_2024-03-05.events.csv").write_text("")
    (out / "T02_2024-03-04.envelopes.parquet").unlink()
    shutil.copy(out / "T01_2024-03-05.cycles.csv", out / "T02_2024-03-05.cycles.csv")
    again = run("batch", logs, "--out", out, "--jobs", "1")
    assert again.exit_code == 0, again.output
    assert "4 logs: 4 analyzed, 0 up to date" in again.stdout
    said = " ".join(again.stderr.split())
    for name, why in (
        ("T01_2024-03-04.cycles.parquet", "its size"),
        ("T01_2024-03-05.events.csv", "its size"),
        ("T02_2024-03-04.envelopes.parquet", "missing"),
    ):
        assert f"analyzed again: {name} " in said and why in said.split(name, 1)[1][:60]
    assert "analyzed again: T02_2024-03-05.cycles.csv is not the file its summary" in said
    assert {n: (out / "fleet" / n).read_bytes() for n in clean} == clean
    third = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    assert third.exit_code == 0 and "Note:" not in third.stderr


def test_a_file_of_the_same_size_but_other_bytes_is_found_by_its_hash(run, logs, tmp_path):
    out = tmp_path / "out"
    assert run("batch", logs, "--out", out, "--jobs", "1", "-q").exit_code == 0
    events = out / "T02_2024-03-04.events.csv"
    data = bytearray(events.read_bytes())
    data[-2] = ord("7") if data[-2] != ord("7") else ord("8")  # one digit, same size
    events.write_bytes(bytes(data))
    again = run("batch", logs, "--out", out, "--jobs", "1", "-q")
    assert again.exit_code == 0, again.output
    assert "T02_2024-03-04.events.csv is not the file its summary records (its hash)" in (
        " ".join(again.stderr.split())
    )


# -- 7. bounded input ------------------------------------------------------------------------


def _workbook(path: Path, made: Path) -> Path:
    """A small one-sheet workbook of a log (xlsxwriter: its sheet has a ``<dimension>``)."""
    import pandas as pd

    pd.read_csv(made / "T01_2024-03-04.csv").head(50).to_excel(path, index=False)
    return path


def _rezip(path: Path, replace: dict[str, bytes]) -> None:
    """The workbook at ``path`` with the zip members ``replace`` names made so."""
    import zipfile

    with zipfile.ZipFile(path) as book:
        members = {i.filename: book.read(i) for i in book.infolist()}
    members.update(replace)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as book:
        for name, data in members.items():
            book.writestr(name, data)


def _sheet(path: Path) -> bytes:
    import zipfile

    with zipfile.ZipFile(path) as book:
        return book.read("xl/worksheets/sheet1.xml")


def test_a_workbook_declaring_more_rows_than_excel_is_refused_unread(run, made, tmp_path):
    import re

    book = _workbook(tmp_path / "huge.xlsx", made)
    sheet = re.sub(
        rb'<dimension ref="A1:([A-Z]+)\d+"', rb'<dimension ref="A1:\g<1>10200000"', _sheet(book)
    )
    _rezip(book, {"xl/worksheets/sheet1.xml": sheet})
    result = run("check", book)
    assert result.exit_code == 1, result.output
    said = " ".join(result.output.split())
    assert "holds 10,200,000 rows, more than Excel's 1,048,576: not read" in said


def test_a_sheet_without_its_dimension_is_counted_as_it_streams(made, tmp_path):
    from haulcli.io.formats.workbook import MAX_ROWS, check_declared
    from haulcli.io.validation import ReadError

    book = _workbook(tmp_path / "rows.xlsx", made)
    rows = b"".join(b'<row r="%d"/>' % i for i in range(1, MAX_ROWS + 10))
    sheet = re.sub(rb"<dimension[^>]*/>", b"", _sheet(book)).replace(
        b"<sheetData>", b"<sheetData>" + rows, 1
    )
    _rezip(book, {"xl/worksheets/sheet1.xml": sheet})
    with pytest.raises(ReadError, match="more than Excel's 1,048,576"):
        check_declared(book)


def test_a_zip_bomb_workbook_is_refused_unread(run, made, tmp_path):
    book = _workbook(tmp_path / "bomb.xlsx", made)
    strings = b'<sst xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main">'
    strings += b"<si><t>" + b"A" * (64 << 20) + b"</t></si></sst>"
    _rezip(book, {"xl/sharedStrings.xml": strings})
    result = run("check", book)
    assert result.exit_code == 1, result.output
    said = " ".join(result.output.split())
    assert "the workbook's xl/sharedStrings.xml inflates to 67 MB from" in said
    assert "not read (a zip bomb?)" in said


def test_a_csv_line_past_the_cap_is_refused_with_its_number(run, made, tmp_path):
    from haulcli.io.formats.csv import MAX_LINE_BYTES

    log = tmp_path / "long_line.csv"
    lines = (made / "T01_2024-03-04.csv").read_text().splitlines(keepends=True)[:30]
    lines.insert(10, "1," + "9" * (MAX_LINE_BYTES + 10) + "\n")
    log.write_text("".join(lines))
    result = run("check", log)
    assert result.exit_code == 1, result.output
    assert "line 11 is longer than 1 MiB: not a log's line" in " ".join(result.output.split())


def test_repeated_header_names_are_made_unique_in_linear_time():
    """The names as before (a repeat gets ``\\x00<n>``, the n-th of its name), and 100,000
    repeats of one name take as long as 100,000 names (was quadratic: 17 s for 64 KB)."""
    from haulcli.io.formats.csv import _unique

    assert _unique(["t", "p", "p", "p", "q", "p"], extra=True) == [
        "t", "p", "p\x002", "p\x003", "q", "p\x004", "",
    ]  # fmt: skip
    assert _unique(["a\x002", "a", "a"], extra=False) == ["a\x002", "a", "a\x003"]
    names = _unique(["x"] * 100_000, extra=False)
    assert len(set(names)) == 100_000 and names[-1] == "x\x00100000"
