"""Analyze one log: in memory (written only when asked), or streamed into a folder as
``haulcli analyze`` does; the same run either way (:func:`haulcli.jobs.analyze_log`)."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from haulcli.api._options import call_options, find_logs, relabel, source_path
from haulcli.contract import LogOutputs, Summary
from haulcli.errors import HaulError, UsageError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pyarrow as pa

    from haulcli.api._options import LogSource
    from haulcli.io.options import ReadOptions
    from haulcli.io.validation import Problems
    from haulcli.jobs import LogRun
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck

#: The per-second formats by :func:`analyze`'s ``seconds`` (True: Parquet, False: none).
SECONDS_FORMATS = ("parquet", "csv", "none")


class AnalysisError(HaulError):
    """The data stopped the analysis of a log; ``problems`` says why (every problem, as
    dicts with ``file``, ``row``, ``column``, ``severity``, ``kind``, ``message``,
    ``value``), ``summary`` holds what the failed run's summary file holds, ``result``
    the :class:`Result` of the run (into a folder: its failed summary written)."""

    def __init__(
        self, message: str, problems: list[dict], summary: Summary, result: Result | None = None
    ):
        super().__init__(message)
        self.problems, self.summary, self.result = problems, summary, result


class Result:
    """What :func:`analyze` found for one log: its summary and problems, its tables, and
    where its outputs are once written.

    Attributes
    ----------
    file : str
        The log (a table source by its ``name``: ``<name>.parquet``).
    summary : dict
        What ``<stem>.summary.json`` holds (its ``outputs`` record once written).
    problems : list of dict
        Every problem found (warnings: the log was analyzed; errors: it failed).
    found : haulcli.io.validation.Problems
        The same problems as the screen found them (``listed``, ``errors``,
        ``warnings``, ``counts``), as the command line prints them.
    paths : haulcli.contract.LogOutputs or None
        Where its outputs are (``paths.summary``, ``paths.cycles`` ...); None for a log
        analyzed in memory and not written.
    files : list of pathlib.Path
        The files written (none until written).
    kept : pathlib.Path or None
        Where the data stopped a re-run into a folder: the last good run's summary,
        whose set was left as it was.
    seconds, events, cycles, road, intervals : pyarrow.Table or None
        The tables (:attr:`seconds`, ...): in memory for a log analyzed so, read from
        its files (memory-mapped) for a log analyzed into a folder.
    """

    def __init__(self, run: LogRun, label: str, plain: bool):
        self._run, self.file = run, label
        # in memory: JSON values (NaN as None), as the summary file holds them
        self.summary = json.loads(_json(run.summary)) if plain else run.summary
        self._scratch: Any = None
        self._streamed = not plain  # written as it ran: its tables are its files

    def __repr__(self) -> str:
        where = "in memory" if self.paths is None else str(self.paths.folder)
        status = "failed" if self.failed else "ok"
        return f"<Result {self.file!r}: {status}, {len(self.problems)} problems, {where}>"

    @property
    def found(self) -> Problems:
        return self._run.problems

    @property
    def problems(self) -> list[dict]:
        return list(self.summary.get("problems") or [])

    @property
    def failed(self) -> bool:
        """Whether the data stopped the analysis."""
        return self._run.failed

    @property
    def ok(self) -> bool:
        return not self.failed

    @property
    def paths(self) -> LogOutputs | None:
        return self._run.paths

    @property
    def files(self) -> list[Path]:
        return list(self._run.outputs)

    @property
    def kept(self) -> Path | None:
        return self._run.kept

    @property
    def seconds(self) -> pa.Table | None:
        """The per-second long table in the contract's schema (docs/outputs.md), one
        row per second per position; None without one (``seconds=False``)."""
        return self._table(LogOutputs.SECONDS_PARQUET)

    @property
    def events(self) -> pa.Table | None:
        """Bottoming-out events (``<stem>.events.csv``; every digit in memory)."""
        return self._table(LogOutputs.EVENTS)

    @property
    def cycles(self) -> pa.Table:
        """Haul cycles (``<stem>.cycles.parquet``, typed as
        :func:`haulcli.contract.cycles_schema`; no rows for a log without any)."""
        found = self._table(LogOutputs.CYCLES_PARQUET)
        if found is not None:
            return found
        from haulcli.contract import cycles_schema

        kind = (self.summary.get("input") or {}).get("time") or "timestamp"
        return cycles_schema(kind).empty_table()

    @property
    def road(self) -> pa.Table | None:
        """What each road segment did to the truck (``<stem>.road.parquet``): a log with
        positions, or ``road=True``; None otherwise."""
        return self._table(LogOutputs.ROAD)

    @property
    def intervals(self) -> pa.Table | None:
        """A VIMS trend export's interval table (``<stem>.intervals.parquet``: per
        interval and position, each quantity's exact min and max and its value at the
        mean pressure; docs/outputs.md, "Trend exports"); None for a log of seconds."""
        return self._table(LogOutputs.INTERVALS)

    def _table(self, suffix: str) -> pa.Table | None:
        if self._run.tables or self.paths is None:  # in memory
            return self._run.tables.get(suffix)
        if suffix == LogOutputs.SECONDS_PARQUET:
            path = self.paths.seconds if self.paths.seconds_format != "none" else None
        else:
            path = self.paths.folder / f"{self.paths.stem}{suffix}"
        if path is None or not path.is_file() or path not in self._run.outputs:
            return None
        if path.suffix == ".parquet":
            import pyarrow.parquet as pq

            return pq.read_table(path, memory_map=True)
        import pyarrow.csv as pacsv

        return pacsv.read_csv(path)

    def write(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Write the same set of files ``haulcli analyze`` writes into ``folder``
        (created if missing), all or none, as the run into a folder writes them (a log
        the data stopped: its failed summary); return their paths."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        if self._streamed:  # its files, copied
            return _copy(self.files, folder)
        written = self._run.write(folder)
        self.summary["outputs"] = json.loads(_json(self._run.summary.get("outputs") or {}))
        return written

    def draw(
        self, *, plot: bool = False, report: bool = False, display_units: str = "kpa"
    ) -> list[Path]:
        """The figures (``plot``) and the HTML and Markdown reports with their figures
        (``report``, their tables' pressures in ``display_units``: kpa, psi or bar) of a
        log written into a folder, beside its outputs, drawn from its envelopes as
        ``analyze --plot`` and ``--report`` draw them; the files are added to
        :attr:`files` and returned. A log the data stopped gets none.

        Raises
        ------
        haulcli.errors.UsageError
            The log is not written (:meth:`write` it first).
        OSError
            The figures could not be written (the outputs stand).
        """
        if self.paths is None:
            raise UsageError("draw: the log is analyzed in memory; write it first", field="out")
        from haulcli.reports.build import add_extras

        before = len(self._run.outputs)
        add_extras(self._run, plot, report, display_units)
        return self._run.outputs[before:]

    def plot(self, *which: str) -> dict[str, Any]:
        """The log's figures as matplotlib figures (``matplotlib.figure.Figure``), by key:
        ``struts`` (pressure and available stroke), ``tires``, ``oilsand``, ``worst``
        (the worst seconds), ``stroke-deflection``, ``intervals`` (a trend export),
        ``cycles``, ``rainflow`` (those the log has), drawn from the outputs as
        ``analyze --plot`` draws them (a log in memory written into a temporary folder
        for them, kept while the result lives); ``which`` picks some (all by default).
        Show one in a notebook by leaving it last in a cell, or save it with ``savefig``.

        Raises
        ------
        ValueError
            A key of ``which`` that is no figure's.
        """
        from haulcli.reports.build import LOG_FIGURES, figures_of

        keys = [key for key, _, _ in LOG_FIGURES]
        for key in which:
            if key not in keys:
                raise ValueError(f"figure {key!r}: expected one of {', '.join(keys)}")
        if self.failed:
            return {}
        paths = self.paths
        if paths is None:  # drawn from outputs: a run in memory written aside for them
            import weakref

            from haulcli.jobs import LogRun as Run

            self._scratch = tempfile.TemporaryDirectory(prefix="haulcli-")
            weakref.finalize(self, self._scratch.cleanup)
            aside = Run(self._run.file, self._run.problems, self._run.summary)
            aside.seconds_format, aside.machine, aside._tables = (
                "none",
                self._run.machine,
                self._run._tables,
            )
            aside.write(Path(self._scratch.name))
            paths = aside.paths
        assert paths is not None
        made = figures_of(paths, json.loads(_json(self.summary)))
        return {k: f for k, f in made.items() if not which or k in which}


def _copy(files: list[Path], folder: Path) -> list[Path]:
    """``files`` copied into ``folder``, each one atomically."""
    import shutil

    from haulcli.io.writers import atomic_path

    written = []
    for source in files:
        target = folder / source.name
        if target != source:
            with atomic_path(target) as tmp:
                shutil.copyfile(source, tmp)
        written.append(target)
    return written


def _json(data: Any) -> str:
    from haulcli.io.writers import dumps_json

    return dumps_json(data)


def analyze(
    source: LogSource,
    out: str | os.PathLike[str] | None = None,
    *,
    truck: str | Truck = "cat-797b",
    ground: str = "rigid",
    ground_profile: str | Ground | None = None,
    seconds: bool | str = True,
    name: str = "log",
    options: Options | None = None,
    read: ReadOptions | None = None,
    progress: Callable[[int], None] | None = None,
    **keywords: Any,
) -> Result:
    """Analyze one log as ``haulcli analyze`` does: in memory, or with ``out`` into that
    folder (the per-second table streamed chunk by chunk, memory flat on any length, and
    the set of outputs renamed in together when complete). The same run either way.

    Parameters
    ----------
    source : str, os.PathLike, pandas.DataFrame, polars.DataFrame or pyarrow.Table
        The log: a file of any format the readers take (``-``: CSV on stdin), or a table
        in any layout they take (wide or long; times, units and column names as a file
        would hold them).
    out : str, os.PathLike or None
        The output folder (created if missing); None: nothing is written until
        :meth:`Result.write`.
    truck : str or Truck
        A truck profile name, a TOML path, or a :class:`~haulcli.profiles.Truck`.
    ground : str
        ``rigid`` or ``oilsand``.
    ground_profile : str, Ground or None
        The oil-sand ground profile (name, TOML path or :class:`~haulcli.profiles.Ground`).
    seconds : bool or str
        The per-second table: True (Parquet) or False (none: events, cycles and summary
        only; memory flat on any length in memory too), or ``parquet``, ``csv``, ``none``.
    name : str
        The stem of a table source's outputs (a path's is its file name's).
    options, read : Options, ReadOptions or None
        How to analyze and read it, made and checked already (:func:`analysis_options`,
        :func:`read_options`), in place of their keywords.
    progress : callable or None
        Called with the rows of each chunk done (a stop asked for may be raised there).
    **keywords
        The analysis options of :class:`haulcli.pipeline.Options` (``ground_mode``,
        ``passes``, ``max_gap``, ``target_payload``, ``balance``, ``bands``,
        ``payload_calibration``, ``cycle_columns``, ``reference``, ``road``,
        ``segment_m``, ``crs``) and the read options of :class:`haulcli.io.options.ReadOptions`
        (``units``, ``column_map``, ``machine``, ``strict``, ``max_bad_fraction``,
        ``timezone``, ``time_format``, ``dayfirst``, ``resample``, ``delimiter``,
        ``decimal``, ``sheet``, ``skip_rows``, ``positions``, ``positions_tolerance``).

    Returns a :class:`Result`.

    Raises
    ------
    AnalysisError
        The data stopped the analysis (its ``problems`` say why; its ``result`` is the
        run, whose failed summary is written into ``out``).
    haulcli.errors.UsageError
        A wrong option, or one this log does not fit (no speed channel for oil sand
        without a ground mode ...); nothing of it is written.
    haulcli.errors.HaulError
        A file or profile that cannot be read.
    OSError
        The outputs could not be written into ``out``; nothing of this run's is left,
        the earlier set stays.
    """
    import haulcli.jobs as jobs

    seconds_format = _seconds_format(seconds)
    profile, options, read = _call(truck, ground, ground_profile, options, read, keywords)
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    streamed = out is not None and isinstance(source, str)  # a table source: in memory
    if out is not None:
        jobs.check_out_folder(out)
    target = Path(out) if streamed and out is not None else None
    run, label = _run(source, name, target, profile, options, read, seconds_format, progress)
    if out is not None and not streamed:
        Path(out).mkdir(parents=True, exist_ok=True)
        run.write(Path(out))
    result = Result(run, label, plain=not streamed)
    if result.failed:
        listed = run.problems.listed
        first = listed[0].message if listed else "see the problems"
        message = f"{label}: the data stopped the analysis ({first})"
        raise AnalysisError(message, result.problems, result.summary, result)
    return result


def _run(source: str | LogSource, name: str, out: Path | None, *args: Any) -> tuple[LogRun, str]:
    """The run of :func:`haulcli.jobs.analyze_log` on ``source`` (a table read as the
    Parquet file it would be, in a temporary folder while it is read), and the name
    its summary gives it."""
    import haulcli.jobs as jobs

    with contextlib.ExitStack() as stack:
        folder = Path(".")
        if not isinstance(source, str):
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="haulcli-")))
        path, label = source_path(source, folder, name)
        run = jobs.analyze_log(path, out, *args)
    relabel(cast(dict, run.summary), path, label)  # a table source's summary names it
    return run, label


def _seconds_format(seconds: bool | str) -> str:
    """The per-second format of :func:`analyze`'s ``seconds``."""
    if seconds is True or seconds is False:
        return "parquet" if seconds else "none"
    if seconds not in SECONDS_FORMATS:
        raise UsageError(
            f"seconds {seconds!r}: expected parquet, csv or none (or True, False)",
            field="seconds",
        )
    return str(seconds)


def _call(
    truck: str | Truck,
    ground: str,
    ground_profile: str | Ground | None,
    options: Options | None,
    read: ReadOptions | None,
    keywords: dict[str, Any],
) -> tuple[Truck, Options, ReadOptions]:
    """The truck, analysis options and read options of a call of :func:`analyze`: made
    from its keywords, or given made (``options``, ``read``), not both."""
    if options is None and read is None:
        return call_options(truck, ground, ground_profile, dict(keywords), analyze)
    given = [k for k in keywords] + (["ground"] if ground != "rigid" else [])
    if ground_profile is not None:
        given.append("ground_profile")
    if given:
        raise TypeError(
            f"unexpected keyword option {given[0]!r} beside options= and read=: give the "
            "options made (analysis_options, read_options) or as keywords, not both"
        )
    from haulcli.io.options import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    return profile, options or Options(), read or ReadOptions()


def logs_to_analyze(
    logs: Iterable[str], out: str | os.PathLike[str], *, options: Options, read: ReadOptions
) -> list[str]:
    """The logs ``analyze`` analyzes into ``out`` (:func:`find_logs`), once every check
    made before any work is done has passed: each log takes the options (``reference``
    ``log`` reads a log twice, so never stdin), the ``positions`` file serves a log,
    and ``out`` is a folder that can be written (created if missing).

    Raises
    ------
    haulcli.errors.UsageError
        A check that failed (its ``field`` names the keyword).
    haulcli.errors.HaulError
        As :func:`find_logs`.
    """
    from haulcli.jobs import check_out_folder, check_positions_input, check_reference_input

    files = find_logs(logs, machine=read.machine)
    for path in files:
        check_reference_input(path, options)
    check_positions_input(read)
    check_out_folder(out)
    return files
