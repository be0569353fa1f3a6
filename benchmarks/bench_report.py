"""Benchmark: the CPU seconds a log's report costs (figures, HTML, Markdown), before and after.

Writes ``--logs`` sample logs (``haulcli sample``: ``--cycles`` haul cycles each, the
scenarios in turn: field, leak, overload, off-centre) and analyzes each once into
``bench_output/report_logs/`` (no report); then times
:func:`haulcli.reports.build.write_log_report` on every log's outputs, in a process of
its own per tree, for this tree and for the haulcli of ``--before`` (a git revision,
default the one before the report's cost was cut; checked out with ``git archive`` into
the work folder), the two alternating ``--repeat`` times in the same run so that a
machine's load weighs on both alike. One report per process is drawn first and not timed
(matplotlib's fonts and caches, as every run of a batch worker pays once).

Prints the CPU seconds a log (best of the repeats, the median over the logs) of each
tree, and the ratio; then each figure's CPU seconds, drawn and saved as the report draws
and saves it (best of the repeats, the median over the logs that have the figure). Usage:
``python benchmarks/bench_report.py [--logs N] [--cycles N] [--repeat N] [--before REV]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
#: The haulcli before its figures were drawn with fewer panels and ticks (the tire
#: figure's two columns, one line scaled, made one; ticks only where they show, at most six
#: up a panel, an axis's ticks computed once for the panels sharing it), from each layout's
#: empty figure made once a process and copied, and written as RGB PNGs at zlib level 1.
#: Measured on 2 busy CPUs (load 4-9), 4-cycle logs, best of 4: 1.45 s a log before,
#: 0.97 s after (0.67); by figure, drawn and saved, before/after: struts 0.33/0.24, tires
#: 0.30/0.18, worst 0.11/0.09, stroke-deflection 0.21/0.15, cycles 0.17/0.13, rainflow
#: 0.22/0.16. Then the struts figure on one scale a position (the stroke read on the right
#: through the gas law, as the panel's right-hand ticks): struts 0.283/0.220 against this
#: revision, 0.257/0.216 against the one before it (load 1).
#: (The round before: 2.18 s a log to 1.56 s, from 609b8dec: the collector held
#: off while drawing, PNG level 3, plain log labels, fewer minor ticks.)
BEFORE = "b0a0555ae65e394179cc81c172d31e4a64c9306f"
SCENARIOS = ("field", "leak", "overload", "off-centre")

TIMED = r"""
import contextlib, json, sys, time
from pathlib import Path
from haulcli.contract import LogOutputs
from haulcli.reports import build, figures
from haulcli.reports.build import write_log_report
DRAWN = {"struts": "struts", "intervals": "intervals", "tires": "tires", "oilsand": "oilsand",
         "worst": "worst_seconds", "stroke-deflection": "stroke_deflection", "cycles": "cycles",
         "rainflow": "rainflow"}

def per_figure(paths):
    # each figure's CPU seconds, drawn and saved as write_log_report draws and saves it
    summary = json.loads(paths.summary.read_text(encoding="utf-8"))
    truck, _, _ = build.profiles(summary)
    env, rows = build.read_envelopes(paths), build.cycle_rows(summary, paths)
    rainflow = build.read_rainflow(paths)
    took = {}
    def timed(key, draw):
        def call(*args, **kwargs):
            start = time.process_time()
            fig = draw(*args, **kwargs)
            took[key] = time.process_time() - start
            return fig
        return call
    originals = {key: getattr(figures, name) for key, name in DRAWN.items()}
    paused = getattr(figures, "collection_paused", contextlib.nullcontext)
    try:
        for key, draw in originals.items():
            setattr(figures, DRAWN[key], timed(key, draw))
        with paused():
            made = build.log_figures(summary, env, truck, rows, rainflow, paths)
            for key, fig in made.items():
                start = time.process_time()
                figures.save(fig)
                took[key] += time.process_time() - start
    finally:
        for key, draw in originals.items():
            setattr(figures, DRAWN[key], draw)
    return took

stems, out = json.loads(sys.argv[1]), Path(sys.argv[2])
first = stems[0]
write_log_report(LogOutputs(Path(first[0]), first[1]), out / "warm")
took, each = [], []
for folder, stem in stems:
    start = time.process_time()
    write_log_report(LogOutputs(Path(folder), stem), out / stem)
    took.append(time.process_time() - start)
for folder, stem in stems:
    each.append(per_figure(LogOutputs(Path(folder), stem)))
print(json.dumps({"total": took, "figures": each}))
"""


def haulcli(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "haulcli", *args], check=True, capture_output=True)


def make_outputs(folder: Path, logs: int, cycles: int) -> list[tuple[str, str]]:
    """``logs`` sample logs analyzed once each into ``folder``: (outputs folder, stem)."""
    done = []
    for i in range(logs):
        stem = f"log{i:02}"
        log = folder / f"{stem}.csv"
        out = folder / stem
        if not (out / f"{stem}.summary.json").is_file():
            scenario = SCENARIOS[i % len(SCENARIOS)]
            haulcli("sample", "--out", str(log), "--cycles", str(cycles), "--seed", str(i),
                    "--scenario", scenario)  # fmt: skip
            haulcli("analyze", str(log), "--out", str(out), "--quiet")
        done.append((str(out), stem))
    return done


def tree_of(rev: str, work: Path) -> Path:
    """The haulcli package of git revision ``rev``, unpacked below ``work``."""
    target = work / f"tree_{rev[:12]}"
    if not (target / "haulcli").is_dir():
        shutil.rmtree(target, ignore_errors=True)
        target.mkdir(parents=True)
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", rev, "haulcli"],
            check=True,
            capture_output=True,
        ).stdout
        with tempfile.TemporaryFile() as fh:
            fh.write(archive)
            fh.seek(0)
            with tarfile.open(fileobj=fh) as tar:
                tar.extractall(target, filter="data")
    return target


def timed(tree: Path, stems, out: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    run = subprocess.run(
        [sys.executable, "-c", TIMED, json.dumps(stems), str(out)],
        check=True,
        capture_output=True,
        text=True,
        env=env,
        cwd=str(out),
    )
    return json.loads(run.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=4, help="logs to report (default 4)")
    parser.add_argument("--cycles", type=int, default=4, help="haul cycles a log (default 4)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each tree (default 3)")
    parser.add_argument("--before", default=BEFORE, help="git revision to compare against")
    args = parser.parse_args()
    work = WORK / "report_logs"
    work.mkdir(parents=True, exist_ok=True)
    stems = make_outputs(work, args.logs, args.cycles)
    trees = {f"before ({args.before[:10]})": tree_of(args.before, work), "after (this tree)": ROOT}
    best: dict[str, list[float]] = {name: [float("inf")] * len(stems) for name in trees}
    # a figure's best CPU seconds over the repeats, by tree, figure and log
    figs: dict[str, dict[str, list[float]]] = {name: {} for name in trees}
    for _ in range(args.repeat):
        for name, tree in trees.items():
            run = timed(tree, stems, work / "reports" / name.split()[0])
            best[name] = [min(a, b) for a, b in zip(best[name], run["total"], strict=True)]
            for i, took in enumerate(run["figures"]):
                for key, seconds in took.items():
                    row = figs[name].setdefault(key, [float("inf")] * len(stems))
                    row[i] = min(row[i], seconds)
    print(
        f"{len(stems)} logs of {args.cycles} haul cycles, {os.cpu_count()} CPUs, best of "
        f"{args.repeat}; CPU seconds a log's report (figures, HTML, Markdown):"
    )
    per_log = {name: statistics.median(times) for name, times in best.items()}
    for name, seconds in per_log.items():
        each = ", ".join(f"{t:.2f}" for t in best[name])
        print(f"  {name:<26} {seconds:6.3f} s a log  (logs: {each})")
    before, after = per_log.values()
    print(f"  after / before: {after / before:.2f}")
    first, second = trees
    print("CPU seconds a figure, drawn and saved (the median over the logs that have it):")
    print(f"  {'figure':<18} {'before':>7} {'after':>7}")
    for key in figs[first]:
        was = statistics.median(t for t in figs[first][key] if t != float("inf"))
        now = figs[second].get(key)
        shown = statistics.median(t for t in now if t != float("inf")) if now else float("nan")
        print(f"  {key:<18} {was:7.3f} {shown:7.3f}")


if __name__ == "__main__":
    main()
