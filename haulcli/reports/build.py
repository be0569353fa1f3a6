"""Reports from outputs on disk: a log's figures, HTML and Markdown, and a fleet's.

Everything here reads what analyze and batch wrote (the summary, the envelopes, the
cycle rows, the fleet tables) and never re-runs the model, so ``haulcli report`` redraws
any output folder, and ``analyze --report`` writes the same bytes in the same run.
Matplotlib and jinja2 are imported only when a figure or a page is made.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from haulcli import contract
from haulcli.contract import FLEET_FOLDER, FleetOutputs, LogOutputs, find_summaries
from haulcli.errors import HaulError, UsageError
from haulcli.io.cycle_file import cycle_rows
from haulcli.profiles import POSITIONS

if TYPE_CHECKING:
    from haulcli.jobs import LogRun

#: The figures of a log: key (the file is ``<stem>.<key>.png``, the first ``<stem>.png``),
#: heading, and the Markdown image's alternative text.
LOG_FIGURES = (
    ("struts", "Strut pressure and available stroke", "stroke and pressure over time"),
    ("intervals", "Trend intervals: strut pressure and stroke", "pressure and stroke per interval"),
    ("tires", "Tire deflection and g-level", "tire deflection and g-level over time"),
    ("oilsand", "Oil sand: sinkage, ground strain and rut depth", "oil sand over time"),
    ("worst", "The worst seconds at 1 Hz", "the worst seconds at 1 Hz"),
    ("stroke-deflection", "Available stroke against tire deflection", "stroke and deflection"),
    ("cycles", "Haul cycles", "haul cycles"),
    ("rainflow", "Rainflow cycles and fatigue damage by range", "rainflow histogram"),
)
#: The fleet's figures: key (``fleet.<key>.png``), heading.
FLEET_FIGURES = (
    ("payload", "Payload against the 10/10/20 policy"),
    ("bottoming", "Bottoming seconds per truck and position"),
    ("strut-charge", "Strut gas charge against its axle partner, cycle after cycle"),
    ("damage", "Fatigue damage accumulated per truck"),
)
#: The fleet report's file, in the report folder.
FLEET_REPORT = "fleet.report.html"


@dataclass(frozen=True)
class Image:
    """One figure as it is shown: key, heading, alternative text, file name, PNG bytes."""

    key: str
    title: str
    alt: str
    name: str
    png: bytes


def envelopes_path(paths: LogOutputs) -> Path:
    return paths.envelopes


def figure_name(stem: str, key: str) -> str:
    """``<stem>.png`` for the first figure (its name since the first release), else
    ``<stem>.<key>.png``."""
    name = stem if key == LOG_FIGURES[0][0] else f"{stem}.{key}"
    return f"{name}{LogOutputs.FIGURE}"


def fleet_figure_name(key: str) -> str:
    """``fleet.<key>.png``: a figure of the fleet report, beside :data:`FLEET_REPORT`."""
    return f"fleet.{key}{LogOutputs.FIGURE}"


def profiles(summary: dict):
    """The truck and ground profiles a summary names, read again, with a note each when
    one cannot be read or differs from the one analyzed (then None or the one read); the
    truck with the log's own reference pressures where it was analyzed so
    (``--reference log``), with a note saying so."""
    from haulcli.profiles import load_ground, load_truck

    params = summary.get("parameters") or {}
    notes = []
    truck = ground = None
    source = params.get("truck_source") or params.get("truck")
    if source:
        name = source.removeprefix("builtin:")
        try:
            truck = load_truck(name)
        except HaulError as exc:
            notes.append(f"truck profile {source}: cannot be read now ({exc})")
        else:
            if params.get("truck_hash") and contract.values_hash(truck) != params["truck_hash"]:
                notes.append(
                    f"truck profile {source}: its values changed since this log was analyzed; "
                    "the parameters shown are today's"
                )
            pressures = params.get("reference_pressure_kpa")
            if params.get("reference") == "log" and isinstance(pressures, dict):
                from haulcli.pipeline.reference import with_reference

                truck = with_reference(truck, pressures)  # as analyzed: the curve, P_u shown
                notes.append(
                    "reference pressures P_u: this log's own, of the empty truck standing "
                    "(--reference log); the reference strokes S_u are the profile's"
                )
    if params.get("ground") == "oilsand" and params.get("ground_profile"):
        try:
            ground = load_ground(params["ground_profile"])
        except HaulError as exc:
            notes.append(f"ground profile {params['ground_profile']}: cannot be read ({exc})")
        else:
            wanted = params.get("ground_profile_hash")
            if wanted and contract.values_hash(ground) != wanted:
                notes.append(
                    f"ground profile {params['ground_profile']}: its values changed since this "
                    "log was analyzed; the parameters shown are today's"
                )
    return truck, ground, notes


def read_envelopes(paths: LogOutputs):
    """The log's envelopes, or None where there is no readable envelopes file."""
    from haulcli.pipeline import envelope_file

    path = envelopes_path(paths)
    if not path.is_file():
        return None
    try:
        return envelope_file.read(path)
    except HaulError:
        return None


def read_rainflow(paths: LogOutputs):
    """The log's rainflow matrix (``<stem>.rainflow.parquet``) as a pandas DataFrame, or
    None where there is no readable one."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not paths.rainflow.is_file():
        return None
    try:
        return pq.read_table(paths.rainflow).to_pandas()
    except (OSError, pa.ArrowException):
        return None


def read_intervals(paths: LogOutputs):
    """A trend export's interval table as a DataFrame, or None where there is none."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return pq.read_table(paths.intervals).to_pandas()
    except (OSError, pa.ArrowException):
        return None


def log_images(
    summary: dict,
    env,
    truck,
    rows: list[dict],
    stem: str,
    rainflow=None,
    paths: LogOutputs | None = None,
) -> list[Image]:
    """The figures of one log (those its data has), rendered once as PNG; ``rainflow``
    its rainflow matrix (:func:`read_rainflow`); ``paths`` its outputs, for a trend
    export's intervals (:func:`read_intervals`)."""
    from haulcli.reports import figures

    images = []
    with figures.collection_paused():
        made = log_figures(summary, env, truck, rows, rainflow, paths)
        for key, title, alt in LOG_FIGURES:
            if key in made:
                png = figures.save(made[key])
                images.append(Image(key, title, alt, figure_name(stem, key), png))
    return images


def figures_of(paths: LogOutputs, summary: dict | None = None) -> dict:
    """The figures of one analyzed log from its outputs in ``paths``, as matplotlib
    figures by key (:data:`LOG_FIGURES`: ``struts``, ``tires``, ``worst`` ...), drawn
    and not saved (:meth:`haulcli.api.Result.plot`)."""
    if summary is None:
        summary = json.loads(paths.summary.read_text(encoding="utf-8"))
    if (summary.get("quality") or {}).get("status") != "ok" or not summary.get("parameters"):
        return {}
    truck, _, _ = profiles(summary)
    env = read_envelopes(paths)
    rows = cycle_rows(summary, paths)
    return log_figures(summary, env, truck, rows, read_rainflow(paths), paths)


def log_figures(
    summary: dict, env, truck, rows: list[dict], rainflow=None, paths: LogOutputs | None = None
) -> dict:
    """The figures of one log that its data has, by key, in the order of
    :data:`LOG_FIGURES` (see :func:`log_images`)."""
    from haulcli.reports import figures

    meta = {"log": Path(summary["input"]["file"]).name, "truck": summary["parameters"]["truck"]}
    params = summary["parameters"]
    rated = truck.tire.rated_load_kn if truck is not None else None
    made = {}
    if env is not None and not env.empty:
        env = env.with_meta(**meta)
        made["struts"] = figures.struts(env, truck)
        per_g = rated / truck.tire.radial_stiffness if rated else None
        made["tires"] = figures.tires(env, rated, per_g)
        if env.oilsand:
            made["oilsand"] = figures.oilsand(env)
        made["worst"] = figures.worst_seconds(env, rated)
        made["stroke-deflection"] = figures.stroke_deflection(env, truck)
    intervals = read_intervals(paths) if paths is not None and "resolution" in summary else None
    if intervals is not None:
        made["intervals"] = figures.intervals(
            intervals, meta, params["bottoming_threshold_m"], summary["resolution"]["interval_s"]
        )
    if rows:
        made["cycles"] = figures.cycles(
            rows,
            meta,
            params.get("target_payload_t") or 0.0,
            params["bottoming_threshold_m"],
            truck.ideal_front_share if truck is not None else None,
            truck.ideal_left_share if truck is not None else None,
        )
    if rainflow is not None and summary.get("fatigue"):
        made["rainflow"] = figures.rainflow(rainflow, meta, summary["fatigue"])
    return {key: made[key] for key, _, _ in LOG_FIGURES if key in made}


def local_zone(summary: dict, timezone: str | None = None) -> str | None:
    """The IANA zone a log's report gives local times in beside UTC: ``timezone``, else
    the ``--timezone`` the log was read with; None for a log timed in seconds."""
    info = summary.get("input") or {}
    if info.get("time") != "timestamp":
        return None
    return timezone or (info.get("read") or {}).get("timezone")


def write_log_report(
    paths: LogOutputs,
    out: Path | None = None,
    html: bool = True,
    markdown: bool = True,
    png: bool = True,
    summary: dict | None = None,
    timezone: str | None = None,
    units: str = "kpa",
) -> list[Path]:
    """Figures, HTML and Markdown report of one log from its outputs in ``paths``,
    written into ``out`` (default the outputs' folder), local times in ``timezone``
    beside UTC (default: the zone the log was read with, :func:`local_zone`), the
    tables' pressures in ``units`` (``--display-units``); returns the files written."""
    from haulcli.io.writers import atomic_path, write_text

    out = Path(out) if out is not None else paths.folder
    if summary is None:
        summary = json.loads(paths.summary.read_text(encoding="utf-8"))
    zone = local_zone(summary, timezone)
    ok = (summary.get("quality") or {}).get("status") == "ok" and summary.get("parameters")
    notes: list[str]
    if ok:
        truck, ground, notes = profiles(summary)
    else:
        truck, ground, notes = None, None, []
    profile_note = ((summary.get("cycles") or {}).get("payload") or {}).get("profile_note")
    if ok and profile_note:  # the wrong truck, or a payload the on-board channel denies
        notes.append(profile_note)
    env = read_envelopes(paths) if ok else None
    if ok and env is None and "resolution" not in summary:  # a trend export has none
        notes.append(
            "no envelopes file beside the outputs: the figures over time need analyze to be "
            "run again with this haulcli"
        )
    rows = cycle_rows(summary, paths) if ok else []
    rainflow = read_rainflow(paths) if ok else None
    drawn = ok and (html or png)
    images = log_images(summary, env, truck, rows, paths.stem, rainflow, paths) if drawn else []
    written = []
    if png:
        for image in images:
            target = out / image.name
            with atomic_path(target) as tmp:
                tmp.write_bytes(image.png)
            written.append(target)
    if html:
        from haulcli.reports.html import render_log

        target = LogOutputs(out, paths.stem).html
        write_text(
            target, render_log(summary, images, truck, ground, rows, notes, env, zone, units)
        )
        written.append(target)
    if markdown and ok:
        from haulcli.reports.markdown import render

        shown = [(i.name, i.alt) for i in images] if png else []
        target = LogOutputs(out, paths.stem).markdown
        write_text(target, render(summary, figures=shown, zone=zone, rows=rows, unit=units))
        written.append(target)
    return written


# -- a folder of outputs ------------------------------------------------------------------


def outputs_of(summary_path: Path) -> LogOutputs:
    """The outputs beside a summary file (the stem is its name before ``.summary.json``)."""
    return LogOutputs.beside(summary_path)


def report_is_current(paths: LogOutputs, target: Path) -> bool:
    """Whether a log's reports in ``target`` (HTML and Markdown) are both there and newer
    than every output they are drawn from (summary, envelopes, cycles)."""
    try:
        report = LogOutputs(target, paths.stem)
        made = min(p.stat().st_mtime for p in (report.html, report.markdown))
    except OSError:
        return False
    sources = [paths.summary, paths.envelopes, paths.cycles, paths.cycles_parquet, paths.rainflow]
    return all(made >= p.stat().st_mtime for p in sources if p.exists())


def report_folder(
    folder, out=None, only_stale: bool = False, timezone=None, xlsx: bool = False, units="kpa"
) -> dict:
    """Reports of every log in an analyze or batch output folder (and of the fleet when
    it has ``fleet/``), into ``out`` (default the folder itself, mirrored below it); with
    ``only_stale``, a log whose report is newer than its outputs is left as it is (a
    batch re-run that skipped it); local times in ``timezone`` (default: each log's own
    ``--timezone``, :func:`local_zone`); the tables' pressures in ``units``
    (``--display-units``); with ``xlsx`` each log's workbook and the fleet's too
    (:mod:`haulcli.reports.workbook`).

    Returns ``{"logs": [(summary path, [files])], "fleet": [files], "skipped": [...],
    "current": [summary paths left as they were], "seconds": the CPU seconds it took}``.
    """
    started = time.process_time()
    folder = Path(folder)
    out = Path(out) if out is not None else folder
    if not folder.is_dir():
        raise HaulError(f"{folder}: no such folder of outputs")
    summaries = find_summaries(folder)
    fleet = folder / FLEET_FOLDER
    if not summaries and not fleet.is_dir():
        raise HaulError(
            f"{folder}: no <stem>.summary.json below it: give the folder analyze or batch "
            "wrote into"
        )
    done, skipped, current, reports = [], [], [], {}
    for path in summaries:
        try:
            summary = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            skipped.append(f"{path}: not a readable summary ({exc})")
            continue
        if "quality" not in summary or "input" not in summary:
            skipped.append(f"{path}: not a haulcli summary")
            continue
        paths = outputs_of(path)
        target = out / path.parent.relative_to(folder)
        reports[path.relative_to(folder).as_posix()] = LogOutputs(target, paths.stem).html
        if only_stale and report_is_current(paths, target):
            current.append(path)
            continue
        files = write_log_report(paths, target, summary=summary, timezone=timezone, units=units)
        if xlsx and (summary.get("quality") or {}).get("status") == "ok":
            from haulcli.reports.workbook import LOG_WORKBOOK, log_workbook

            files.append(log_workbook(paths, target / LOG_WORKBOOK.format(stem=paths.stem), units))
        done.append((path, files))
    fleet_files = []
    if fleet.is_dir():
        fleet_files = write_fleet_report(fleet, out, folder, reports)
        if xlsx:
            from haulcli.reports.workbook import FLEET_WORKBOOK, fleet_workbook

            fleet_files.append(fleet_workbook(folder, out / FLEET_WORKBOOK, units))
    return {
        "logs": done,
        "fleet": fleet_files,
        "skipped": skipped,
        "current": current,
        "seconds": time.process_time() - started,
    }


def write_workbooks(folder, units: str = "kpa", logs=None) -> list[Path]:
    """The Excel workbooks of an analyze or batch output folder, beside its outputs:
    ``<stem>.xlsx`` of each analyzed log (of the summaries ``logs`` only, where given)
    and ``fleet.xlsx`` where it has ``fleet/`` (:mod:`haulcli.reports.workbook`),
    pressures in ``units``; returns the files written."""
    from haulcli.reports.workbook import FLEET_WORKBOOK, LOG_WORKBOOK, fleet_workbook, log_workbook

    _check_units(units)
    folder = Path(folder)
    wanted = None if logs is None else {Path(p).resolve() for p in logs}
    written = []
    for path in find_summaries(folder):
        if wanted is not None and path.resolve() not in wanted:
            continue
        try:
            summary = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if (summary.get("quality") or {}).get("status") != "ok":
            continue
        paths = outputs_of(path)
        written.append(
            log_workbook(paths, path.parent / LOG_WORKBOOK.format(stem=paths.stem), units)
        )
    if (folder / FLEET_FOLDER).is_dir() and logs is None:
        written.append(fleet_workbook(folder, folder / FLEET_WORKBOOK, units))
    return written


def _check_units(units: str) -> None:
    if units not in contract.PRESSURE_UNITS:
        raise UsageError(
            f"display_units {units!r}: expected one of {', '.join(contract.PRESSURE_UNITS)}",
            field="display_units",
        )


def write_reports(
    folder, out=None, timezone: str | None = None, xlsx: bool = False, units: str = "kpa"
) -> dict:
    """What ``haulcli report`` does (and :func:`haulcli.api.report`): the options checked
    before any work, then :func:`report_folder` (its dict returned).

    Raises
    ------
    UsageError
        ``timezone`` is not a time zone; ``out`` cannot be written.
    HaulError
        ``folder`` is not an output folder of analyze or batch.
    """
    from haulcli.io.times import zone
    from haulcli.io.writers import check_out_folder

    zone(timezone)
    _check_units(units)
    if out is not None:
        check_out_folder(out)
    return report_folder(folder, out, timezone=timezone, xlsx=xlsx, units=units)


# -- the fleet ------------------------------------------------------------------------------


def _read_csv(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return [{k: contract.csv_cell(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def read_fleet(fleet: Path) -> dict:
    """The fleet tables of a batch output folder: logs, policy and struts rows, the
    cycle rows and the fleet summary (missing tables are empty)."""
    files = FleetOutputs(Path(fleet))
    tables: dict[str, Any] = {
        "logs": _read_csv(files.logs),
        "policy": _read_csv(files.policy),
        "struts": _read_csv(files.struts),
        "summary": {},
        "cycles": [],
    }
    if files.summary.is_file():
        tables["summary"] = json.loads(files.summary.read_text(encoding="utf-8"))
    if next(files.cycles.glob("*/*/*.parquet"), None) is not None:  # a file a truck and month
        import pyarrow.parquet as pq

        tables["cycles"] = pq.read_table(files.cycles, partitioning=None).to_pylist()
    tables["damage"] = []
    if files.damage.is_file():
        import pyarrow.parquet as pq

        tables["damage"] = pq.read_table(files.damage).to_pylist()
    tables["road"] = None
    if files.road.is_file():
        from haulcli.fleet.road import places_of, read_fleet_road, read_roads

        rows, grid = read_fleet_road(fleet)
        tables["road"] = {"rows": rows, "grid": grid, "places": places_of(rows, grid),
                          "roads": read_roads(fleet)}  # fmt: skip
    return tables


def _fleet_policy(tables: dict) -> dict:
    """The fleet's 10/10/20 result: its row of policy.csv, else from its summary."""
    for row in tables["policy"]:
        if row.get("scope") == "fleet":
            failed = row.get("failed")
            return {**row, "failed": [c for c in str(failed or "").split(";") if c]}
    policy = (tables["summary"] or {}).get("policy") or {}
    return {"loads": 0, "target_t": 0.0, **policy}


def _log_summary_path(folder: Path, log: str) -> Path | None:
    """The summary of a fleet's log: ``<folder>/<log's folder>/<stem>[.machine].summary.json``."""
    below = folder / Path(log).parent
    stem = contract.log_stem(log)
    exact = LogOutputs(below, stem).summary
    if exact.is_file():
        return exact
    found = sorted(below.glob(f"{stem}.*{LogOutputs.SUMMARY}"))
    return found[0] if found else None


def _strut_band(truck: str | None) -> float | None:
    """The strut band of the fleet's truck profile (its under-charged line), None where
    it cannot be read again."""
    from haulcli.profiles import load_truck

    try:
        return float(load_truck(truck).strut_band) if truck else None
    except (HaulError, OSError, ValueError):
        return None


def fleet_images(tables: dict) -> list[Image]:
    """The fleet's figures (those its tables have), rendered once as PNG with the cyclic
    garbage collector held off (:func:`haulcli.reports.figures.collection_paused`)."""
    from haulcli.reports import figures

    with figures.collection_paused():
        return _fleet_images(tables)


def _fleet_images(tables: dict) -> list[Image]:
    from haulcli.reports import figures

    made, meta = fleet_figures(tables)
    images = [
        Image(key, title, title.lower(), fleet_figure_name(key), figures.save(made[key]))
        for key, title in FLEET_FIGURES
        if key in made
    ]
    road = tables.get("road")
    if road is not None:
        rows, places, grid = road["rows"], road["places"], road["grid"]
        for key, title, fig in (
            ("road-map", "Road segments on the map",
             figures.road_map(places, grid, meta, roads=road.get("roads"))),
            ("road-trend", "Roughness of the roughest segments by day",
             figures.road_trend(rows, places, meta)),
        ):  # fmt: skip
            images.append(
                Image(key, title, title.lower(), fleet_figure_name(key), figures.save(fig))
            )
    return images


def fleet_figures(tables: dict) -> tuple[dict, dict]:
    """The fleet's figures of :data:`FLEET_FIGURES` by key, drawn from its tables
    (:func:`read_fleet`), and the note they carry (the fleet, its truck)."""
    from haulcli.pipeline import policy as policies
    from haulcli.reports import figures

    summary = tables["summary"] or {}
    logs = tables["logs"]
    params = (summary.get("options") or {}).get("parameters") or {}
    count = len(logs)
    meta = {"log": f"fleet of {count} log{'' if count == 1 else 's'}", "truck": params.get("truck")}
    fleet_policy = _fleet_policy(tables)
    loads = policies.counted_loads(tables["cycles"])
    target = fleet_policy.get("target_t") or 0.0
    own = {r["truck_id"]: r.get("target_t") for r in tables["policy"] if r["scope"] == "truck"}
    if not target and fleet_policy.get("loads") and any(own.values()):
        # Trucks of several targets (batch --fleet): each load in % of its truck's.
        loads = [
            100 * r["payload_t"] / own[str(r["truck_id"])]
            for r in policies.counted_rows(tables["cycles"])
            if own.get(str(r["truck_id"]))
        ]
        fleet_policy = {**fleet_policy, "target_t": 100.0}
        meta["log"] = f"{meta['log']}, each load in % of its truck's target"
    elif target:
        fleet_policy = {**policies.payload_policy(loads, target), **fleet_policy}
    per_truck: dict = {}
    for row in logs:
        if row.get("status") != "ok":
            continue
        entry = per_truck.setdefault(str(row.get("truck_id")), dict.fromkeys(POSITIONS, 0))
        for p in POSITIONS:
            entry[p] += row.get(f"bottoming_seconds_{p}") or 0
    made = {
        "payload": figures.fleet_payload(loads, fleet_policy, meta),
        "bottoming": figures.fleet_bottoming(per_truck, meta),
        "strut-charge": figures.fleet_strut_charge(
            tables["cycles"], meta, tables.get("struts"), _strut_band(params.get("truck"))
        ),
    }
    fatigue = summary.get("fatigue")
    if fatigue:
        made["damage"] = figures.fleet_damage(tables["cycles"], meta, fatigue["label"])
    return made, meta


def write_fleet_report(fleet: Path, out: Path, folder: Path, reports: dict | None = None):
    """The fleet report (``fleet.report.html`` and its figures) of a batch output folder:
    a row per log linking to its report, the fleet's verdict and figures."""
    import os

    from haulcli.io.writers import atomic_path, write_text
    from haulcli.reports.html import relative_link, render_fleet

    tables = read_fleet(fleet)
    reports = reports or {}
    links = {}
    for row in tables["logs"]:
        path = _log_summary_path(folder, str(row.get("log")))
        if path is None:
            continue
        report = reports.get(path.relative_to(folder).as_posix())
        if report is not None and Path(report).is_file():
            links[row["log"]] = relative_link(Path(os.path.relpath(report, out)).as_posix())
    images = fleet_images(tables)
    written = []
    for image in images:
        target = out / image.name
        with atomic_path(target) as tmp:
            tmp.write_bytes(image.png)
        written.append(target)
    target = out / FLEET_REPORT
    write_text(target, render_fleet(tables, _fleet_policy(tables), images, links))
    written.append(target)
    return written


@dataclass(frozen=True)
class BatchReports:
    """The reports a batch draws (``batch --report``; a
    :class:`haulcli.fleet.worker.Reporter`): each log's by the worker that analyzed it
    (:func:`write_log_report`), the stale ones' and the fleet's at the end
    (:func:`report_folder`), their tables' pressures in ``units`` (``--display-units``)."""

    units: str = "kpa"

    def __post_init__(self) -> None:
        _check_units(self.units)

    def log(self, outputs: LogOutputs) -> list[Path]:
        return write_log_report(outputs, units=self.units)

    def is_current(self, outputs: LogOutputs, folder: Path) -> bool:
        return report_is_current(outputs, folder)

    def folder(self, out: Path, only_stale: bool) -> dict:
        return report_folder(out, only_stale=only_stale, units=self.units)


def add_extras(result: LogRun, plot: bool, report: bool, units: str = "kpa") -> None:
    """The figures (``--plot``) and the HTML and Markdown reports with their figures
    (``--report``, their tables' pressures in ``units``) of a log analyzed into a
    folder, beside its outputs, drawn from its envelopes (a log the data stopped gets
    none)."""
    if not (plot or report) or result.failed or result.paths is None:
        return
    paths = result.paths
    # The summary as written, so the report is the one ``haulcli report`` makes later.
    result.outputs += write_log_report(paths, html=report, markdown=report, png=True, units=units)
