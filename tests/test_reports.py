"""HTML and Markdown reports: every section and image, deterministic bytes, a real browser.

The browser test drives headless Chromium over the DevTools protocol on a pipe (standard
library only): it loads the report from disk, checks that every image decoded and that
the page logged no error, and saves a screenshot beside it.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from test_envelopes import START, feed, pressures

from haulcli import contract
from haulcli.contract import LogOutputs
from haulcli.pipeline import envelope_file
from haulcli.profiles import POSITIONS
from haulcli.reports import build, html

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


# -- synthetic outputs ---------------------------------------------------------------------


def _summary(file="truck7.csv", bottoming=True, cycles=True, failed=False) -> dict:
    """A summary of the shape analyze writes, hand-made."""
    params = {
        "haulcli_version": "0.1.0",
        "truck": "cat-797b",
        "truck_source": "builtin:cat-797b",
        "truck_hash": None,
        "ground": "rigid",
        "ground_profile": None,
        "ground_profile_hash": None,
        "bands": False,
        "ground_mode": None,
        "pass": 1,
        "max_gap_s": 5.0,
        "bottoming_threshold_m": 0.025,
        "damping_frequency_hz": 1.0,
        "standing_speed_kmh": None,
        "target_payload_t": 345.0,
        "balance": False,
    }
    problems = {"missing-sample": 3, "gap": 1, "unit": 0, "text-in-number": 0}
    listed = [
        {
            "file": file,
            "row": 12,
            "column": "LR",
            "kind": "missing-sample",
            "message": "blank pressure <x>",
            "value": "",
            "severity": "warning",
        },
        {
            "file": file,
            "row": 40,
            "column": "LR",
            "kind": "missing-sample",
            "message": "second one",
            "value": "NaN",
            "severity": "warning",
        },
        {
            "file": file,
            "row": 90,
            "column": "time",
            "kind": "gap",
            "message": "30 seconds missing",
            "value": None,
            "severity": "warning",
        },
    ]
    quality = {
        "status": "failed" if failed else "ok",
        "errors": 1 if failed else 0,
        "warnings": 4,
        "problems": problems,
        "seconds": 3000,
        "gaps": 1,
        "missing_seconds": 30,
        "dropped_samples": {p: 0 for p in POSITIONS},
    }
    summary = {
        "schema_version": 3,
        "input": {"file": file, "first": "2024-03-04T06:00:00Z", "last": "2024-03-04T06:50:00Z"},
        "parameters": None if failed else params,
        "quality": quality,
        "problems": listed,
    }
    if failed:
        return summary
    entry = {
        "samples": 3000,
        "min_stroke_m": 0.02 if bottoming else 0.05,
        "max_pressure_kpa": 26000.0,
        "max_g_level": 1.3,
        "max_suspension_strain": 0.8,
        "max_tire_strain": 0.09,
        "max_total_strain": 0.9,
        "bottoming_events": 1 if bottoming else 0,
        "bottoming_seconds": 2 if bottoming else 0,
    }
    summary["positions"] = {p: dict(entry) for p in POSITIONS}
    worst = [
        {
            "position": "RR",
            "start": "2024-03-04T06:10:08Z",
            "end": "2024-03-04T06:10:09Z",
            "duration_s": 2.0,
            "seconds": 2,
            "min_stroke_m": 0.02,
            "peak_pressure_kpa": 26000.0,
            "cycle": 1,
            "onboard_payload_t": 340.0,
            "speed_kmh": 11.0,
        }
    ]
    summary["events"] = {"count": 1, "worst": worst} if bottoming else {"count": 0, "worst": []}
    if cycles:
        summary["cycles"] = {
            "count": 2,
            "whole": 1,
            "partial": 1,
            "policy": {
                "loads": 1,
                "target_t": 345.0,
                "mean_t": 350.0,
                "mean_percent": 101.4,
                "over_110": 0,
                "over_120": 0,
                "over_110_share": 0.0,
                "verdict": "fail",
                "failed": ["mean_over_target"],
            },
            "struts": {
                p: {
                    "state": None,
                    "cycles": 1,
                    "cycles_out_of_band": 0,
                    "charge_ratio": 1.0,
                    "first_empty_stroke_m": 0.2,
                    "last_empty_stroke_m": 0.2,
                }
                for p in POSITIONS
            },
            "rows": [_cycle(0, True, None), _cycle(1, False, 350.0)],
        }
    return summary


def _cycle(number, partial, payload):
    row = {
        "cycle": number,
        "partial": partial,
        "start": f"2024-03-04T06:{10 * number:02d}:00Z",
        "duration_s": 600.0,
        "passes": 4,
        "payload_t": payload,
        "onboard_payload_t": payload,
        "payload_diff_pct": 0.0 if payload else None,
        "policy": "ok" if payload else None,
        "front_share": 0.33,
        "left_share": 0.5,
        "placement": "ok",
        "peak_rack_kn": 100.0,
        "peak_pitch_kn": -900.0,
        "loading_s": 120 if payload else 0,
    }
    for p in POSITIONS:
        row[f"min_stroke_m_{p}"] = 0.05
        row[f"bottoming_s_{p}"] = 0
        row[f"empty_stroke_m_{p}"] = 0.2 - 0.001 * number
    return row


def _write_cycles(paths: LogOutputs, rows: list[dict]) -> None:
    """``<stem>.cycles.parquet`` of hand-made rows (times as ISO text)."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    schema = contract.cycles_schema("timestamp")
    columns = []
    for field in schema:
        values = [row.get(field.name) for row in rows]
        if field.name in ("start", "end"):
            columns.append(pc.cast(pa.array(values, pa.string()), field.type))
        else:
            columns.append(pa.array(values, field.type))
    pq.write_table(pa.Table.from_arrays(columns, schema=schema), paths.cycles_parquet)


def write_outputs(folder: Path, stem="truck7", bottoming=True, cycles=True) -> LogOutputs:
    """A log's outputs as analyze writes them: summary and envelopes (hand-made)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = LogOutputs(folder, stem)
    summary = _summary(f"logs/{stem}.csv", bottoming, cycles)
    if cycles:  # the rows live in the cycles file, not the summary
        _write_cycles(paths, summary["cycles"].pop("rows"))
    paths.summary.write_text(json.dumps(summary), encoding="utf-8")
    seconds = START + np.arange(3000, dtype=float)
    env = feed(seconds, pressures(3000, potholes=(0.5,) if bottoming else ()))
    envelope_file.write(env, build.envelopes_path(paths))
    return paths


# -- parsing the page -----------------------------------------------------------------------


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.images, self.links, self.external, self.scripts = [], [], [], [], 0
        self.text = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.append(attrs["id"])
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "a" and "href" in attrs:
            self.links.append(attrs["href"])
        if tag == "script":
            self.scripts += 1
        for key in ("src", "href"):
            value = attrs.get(key) or ""
            if value.startswith(("http:", "https:", "//")):
                self.external.append(value)

    def handle_data(self, data):
        self.text.append(data)


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(Path(path).read_text(encoding="utf-8"))
    page.close()
    page.all_text = " ".join(" ".join(page.text).split())
    return page


# -- tests ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """One log's outputs and its report (figures, HTML, Markdown), made once."""
    tmp_path = tmp_path_factory.mktemp("report")
    paths = write_outputs(tmp_path / "out")
    files = build.write_log_report(paths, tmp_path / "report")
    return tmp_path, paths, files


def test_log_report_has_every_section_and_image(made):
    tmp_path, paths, files = made
    names = sorted(p.name for p in files)
    assert "truck7.report.html" in names and "truck7.report.md" in names
    page = parse(tmp_path / "report" / "truck7.report.html")
    for section in ("profile", "quality", "positions", "events", "cycles", "figures"):
        assert section in page.ids, section
    # Hand-made outputs without fatigue (an earlier haulcli's): no rainflow figure, the
    # rest as ever (tests/test_fatigue_outputs.py has the rainflow figure; a trend
    # export's intervals figure, tests/test_trend.py).
    keys = [k for k, _, _ in build.LOG_FIGURES if k not in ("oilsand", "rainflow", "intervals")]
    assert [f"figure-{k}" for k in keys] == [i for i in page.ids if i.startswith("figure-")]
    assert len(page.images) == len(keys)
    for src in page.images:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert not page.external and not page.scripts
    text = page.all_text
    assert "55/80R63" in text and "builtin:cat-797b" in text  # the profile and its source
    assert "missing-sample" in text and "blank pressure <x>" in text  # first of its kind
    assert "second one" not in text  # only the first of each kind
    assert "10/10/20" in text and "mean_over_target" not in text  # the verdict, in words
    assert "2024-03-04T06:10:08Z" in text  # the worst event
    md = (tmp_path / "report" / "truck7.report.md").read_text()
    assert "![stroke and pressure over time](truck7.png)" in md
    assert "| ground_mode | - |" in md  # not "None"
    for key in keys:
        assert (tmp_path / "report" / build.figure_name("truck7", key)).is_file()


def test_text_is_escaped(made):
    text = (made[0] / "report" / "truck7.report.html").read_text()
    assert "blank pressure &lt;x&gt;" in text and "blank pressure <x>" not in text


def test_a_log_without_bottoming_says_so(tmp_path):
    paths = write_outputs(tmp_path / "out", bottoming=False, cycles=False)
    build.write_log_report(paths, tmp_path / "r")
    page = parse(tmp_path / "r" / "truck7.report.html")
    assert "No bottoming-out" in page.all_text
    assert "cycles" not in page.ids and "figure-cycles" not in page.ids


def test_failed_log_report_shows_its_problems(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    paths = LogOutputs(folder, "bad")
    paths.summary.write_text(json.dumps(_summary("bad.csv", failed=True)))
    files = build.write_log_report(paths, tmp_path / "r")
    assert [p.name for p in files] == ["bad.report.html"]
    page = parse(files[0])
    assert "quality" in page.ids and not page.images
    assert "failed" in page.all_text and "30 seconds missing" in page.all_text


def test_reports_are_byte_identical_on_two_runs(made, tmp_path):
    _, paths, first = made
    second = build.write_log_report(paths, tmp_path / "b")
    for a, b in zip(first, second, strict=True):
        assert a.name == b.name and a.read_bytes() == b.read_bytes(), a.name


def test_report_of_outputs_without_envelopes_says_why(tmp_path):
    paths = write_outputs(tmp_path / "out")
    build.envelopes_path(paths).unlink()
    build.write_log_report(paths, tmp_path / "r")
    page = parse(tmp_path / "r" / "truck7.report.html")
    assert "no envelopes file" in page.all_text
    assert page.ids.count("figure-cycles") == 1 and len(page.images) == 1


def _fleet(folder: Path) -> Path:
    """Two logs' outputs and the fleet tables batch writes, hand-made."""
    write_outputs(folder / "a", "t1_day1")
    write_outputs(folder / "b", "t2_day1", bottoming=False)
    fleet = folder / "fleet"
    fleet.mkdir()
    logs = [
        {
            "log": "a/t1_day1.csv",
            "truck_id": "t1",
            "status": "ok",
            "seconds": 3000,
            "cycles": 2,
            "loads": 1,
            "mean_payload_t": 350.0,
            "policy": "fail",
            **{f"bottoming_seconds_{p}": 2 for p in POSITIONS},
        },
        {
            "log": "b/t2_day1.csv",
            "truck_id": "t2",
            "status": "ok",
            "seconds": 3000,
            "cycles": 2,
            "loads": 1,
            "mean_payload_t": 300.0,
            "policy": "pass",
            **{f"bottoming_seconds_{p}": 0 for p in POSITIONS},
        },
        {
            "log": "b/broken.csv",
            "truck_id": "t2",
            "status": "error",
            "message": "not a readable CSV",
        },
    ]
    _csv(fleet / "logs.csv", logs)
    policy = [
        {
            "scope": "truck",
            "truck_id": "t1",
            "logs": 1,
            "cycles": 2,
            "loads": 1,
            "target_t": 345.0,
            "mean_t": 350.0,
            "mean_percent": 101.4,
            "over_110": 0,
            "over_120": 0,
            "over_110_share": 0.0,
            "verdict": "fail",
            "failed": "mean_over_target",
        },
        {
            "scope": "fleet",
            "truck_id": "",
            "logs": 3,
            "cycles": 4,
            "loads": 2,
            "target_t": 345.0,
            "mean_t": 325.0,
            "mean_percent": 94.2,
            "over_110": 0,
            "over_120": 0,
            "over_110_share": 0.0,
            "verdict": "pass",
            "failed": "",
        },
    ]
    _csv(fleet / "policy.csv", policy)
    _csv(
        fleet / "struts.csv",
        [
            {
                "truck_id": "t1",
                "position": p,
                "state": "under-charged" if p == "LR" else "ok",
                "cycles": 3,
                "charge_ratio": 0.7,
            }
            for p in POSITIONS
        ],
    )
    (fleet / "summary.json").write_text(
        json.dumps(
            {
                "haulcli_version": "0.1.0",
                "logs": {"total": 3, "ok": 2, "failed": 0, "error": 1},
                "trucks": 2,
                "seconds": 6000,
                "cycles": 4,
                "options": {"parameters": {"truck": "cat-797b", "bottoming_threshold_m": 0.025}},
            }
        )
    )
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = []
    for truck, log in (("t1", "a/t1_day1.csv"), ("t2", "b/t2_day1.csv")):
        for n in range(5):
            row = _cycle(n, False, 330.0 + 10 * n)
            row.update(
                {
                    "log": log,
                    "truck_id": truck,
                    "date": "2024-03-04",
                    "start": f"2024-03-0{4 + n}T06:00:00Z",
                }
            )
            rows.append(row)
    for truck in ("t1", "t2"):  # the fleet's cycles: a partition per truck and month
        part = fleet / "cycles.parquet" / f"truck={truck}" / "month=2024-03"
        part.mkdir(parents=True)
        mine = [row for row in rows if row["truck_id"] == truck]
        pq.write_table(pa.Table.from_pylist(mine), part / "part-0.parquet")
    return folder


def _csv(path: Path, rows: list[dict]) -> None:
    import csv

    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, keys)
        writer.writeheader()
        writer.writerows(rows)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """Hand-made batch outputs and their reports, made once."""
    tmp_path = tmp_path_factory.mktemp("fleet")
    folder = _fleet(tmp_path / "batch")
    return tmp_path, build.report_folder(folder, tmp_path / "reports")


def test_fleet_report_links_every_log(fleet):
    tmp_path, done = fleet
    assert len(done["logs"]) == 2 and not done["skipped"]
    page = parse(tmp_path / "reports" / build.FLEET_REPORT)
    assert page.links[-2:] == ["a/t1_day1.report.html", "b/t2_day1.report.html"]
    for link in page.links[-2:]:
        assert (tmp_path / "reports" / link).is_file()
    assert "not a readable CSV" in page.all_text  # the failed log has a row, no link
    assert "t1 LR under-charged" in page.all_text
    shown = [f"figure-{k}" for k, _ in build.FLEET_FIGURES if k != "damage"]  # no fatigue
    assert [i for i in page.ids if i.startswith("figure-")] == shown
    assert len(page.images) == 3 and not page.external


def test_fleet_figures_without_bottoming_say_so(tmp_path):
    from matplotlib.text import Text

    from haulcli.reports import figures

    fig = figures.fleet_bottoming({"t1": dict.fromkeys(POSITIONS, 0)}, {"log": "fleet"})
    texts = [t.get_text() for t in fig.axes[0].findobj(Text)]
    assert any("no bottoming" in t for t in texts)
    assert not fig.axes[0].patches


# -- a real browser ------------------------------------------------------------------------


def _browser() -> str | None:
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return None


class _Devtools:
    """The DevTools protocol over ``--remote-debugging-pipe`` (fds 3 and 4)."""

    def __init__(self, browser: str, profile: str):
        ours_r, theirs_w = os.pipe()
        theirs_r, ours_w = os.pipe()

        def plumbing():
            os.dup2(theirs_r, 3)
            os.dup2(theirs_w, 4)

        args = [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--remote-debugging-pipe",
            f"--user-data-dir={profile}",
            "--window-size=1200,900",
            "about:blank",
        ]
        self.process = subprocess.Popen(
            args,
            pass_fds=(3, 4),
            preexec_fn=plumbing,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(theirs_r)
        os.close(theirs_w)
        self.read_fd, self.write_fd = ours_r, ours_w
        self.buffer, self.next_id, self.events = b"", 0, []

    def call(self, method, params=None, session=None, timeout=60.0):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.write_fd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" in self.buffer:
                raw, self.buffer = self.buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self.next_id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})
                self.events.append(reply)
            if time.monotonic() > deadline:
                raise TimeoutError(method)
            data = os.read(self.read_fd, 1 << 20)
            if not data:
                raise RuntimeError("the browser closed the pipe")
            self.buffer += data

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
        os.close(self.read_fd)
        os.close(self.write_fd)


def browse(page: Path, screenshot: Path, browser: str | None = None) -> dict:
    """Open ``page`` in headless Chromium: each image's natural width, the console
    errors and uncaught exceptions, the page height; a full-page screenshot saved."""
    browser = browser or _browser()
    profile = tempfile.mkdtemp(prefix="haulcli-browser-")
    tools = _Devtools(browser, profile)
    try:
        target = tools.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = tools.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        for method in ("Page.enable", "Runtime.enable", "Log.enable"):
            tools.call(method, session=session)
        tools.call("Page.navigate", {"url": Path(page).resolve().as_uri()}, session)
        deadline = time.monotonic() + 60
        while not any(e.get("method") == "Page.loadEventFired" for e in tools.events):
            if time.monotonic() > deadline:
                raise TimeoutError("the page did not load")
            tools.call("Runtime.evaluate", {"expression": "1"}, session)
            time.sleep(0.05)
        probe = (
            "JSON.stringify({images: [...document.images].map(i => i.complete ? i.naturalWidth"
            " : -1), height: document.documentElement.scrollHeight})"
        )
        value = tools.call(
            "Runtime.evaluate", {"expression": probe, "returnByValue": True}, session
        )["result"]["value"]
        found = json.loads(value)
        errors = []
        for event in tools.events:
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                errors.append(str(params.get("args")))
            elif method == "Runtime.exceptionThrown":
                errors.append(str(params.get("exceptionDetails")))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                errors.append(params["entry"].get("text", ""))
        width, height = 1200, min(int(found["height"]), 16000)
        tools.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session,
        )
        shot = tools.call(
            "Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True}, session
        )
        Path(screenshot).write_bytes(base64.b64decode(shot["data"]))
        return {"images": found["images"], "errors": errors, "height": found["height"]}
    finally:
        tools.close()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.mark.skipif(
    _browser() is None,
    reason="no headless Chromium found (install the Debian package chromium; .ci/run does)",
)
def test_reports_render_in_a_real_browser(fleet):
    tmp_path, _ = fleet
    pages = [
        tmp_path / "reports" / "a" / "t1_day1.report.html",
        tmp_path / "reports" / build.FLEET_REPORT,
    ]
    for page in pages:
        seen = browse(page, page.with_suffix(".screenshot.png"))
        assert seen["images"] and all(width > 0 for width in seen["images"]), seen
        assert seen["errors"] == [], seen["errors"]
        assert page.with_suffix(".screenshot.png").read_bytes()[:4] == b"\x89PNG"


def test_number_cells():
    assert html.number(None) == "–" and html.number(float("nan")) == "–"
    assert html.number(0.12345, "{:.3f}") == "0.123" and html.number(True) == "yes"
    assert html.number(2_000_000) == html.number(2e6) == "2,000,000"  # never 2e+06
    assert html.number(2012920.4) == "2,012,920" and html.number(123.456789) == "123.457"


def test_a_mean_just_over_the_target_never_reads_as_the_target():
    """Seen: a truck whose loads averaged 345.1 t of a 345 t target showed "mean %
    100.0" beside the verdict "fail" (the mean must be at most 100 %). A percentage
    judged against 100 shows the decimals that tell it from 100, wherever it is shown."""
    from haulcli.contract.text import percent_against
    from haulcli.reports import figures

    assert percent_against(100.03) == "100.03"
    assert percent_against(99.96) == "99.96"
    assert percent_against(100.0004) == "100.0004"
    assert percent_against(100.000001) == "100.0+" and percent_against(99.9999999) == "100.0-"
    assert percent_against(100.0) == "100.0" and percent_against(96.24) == "96.2"
    assert percent_against(None) == "-" and percent_against(1234.56) == "1,234.6"
    policy = {"loads": 2, "mean_percent": 100.03, "over_110_share": 0.0, "over_120": 0,
              "verdict": "fail"}  # fmt: skip
    assert "FAIL: mean 100.03 % of target (≤ 100 %)" in figures._verdict_text(policy)
