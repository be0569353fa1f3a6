"""Check one log (every problem, nothing computed) and read one in the canonical
per-second form."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from haulcli.api._analyze import AnalysisError
from haulcli.api._options import checked_read, read_keywords, refuse_unknown, relabel, source_path
from haulcli.contract import DEFAULT_MAX_GAP, Summary

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pyarrow as pa

    from haulcli.api._options import LogSource
    from haulcli.io.options import ReadOptions
    from haulcli.io.validation import Problems


@dataclass
class CheckResult:
    """What :func:`check` found in a log: every problem, nothing computed.

    Attributes
    ----------
    problems : list of dict
        Every problem found (``file``, ``row``, ``column``, ``severity``, ``kind``,
        ``message``, ``value``), as ``haulcli check --json`` lists them.
    summary : dict
        What ``haulcli check --json`` gives for the log: ``input`` (its format, layout,
        which column became which channel, units, time kind), ``quality`` (seconds,
        gaps, missing seconds, dropped samples, problem counts) and ``problems``.
    file : str
        The log (a table source by its ``name``: ``<name>.parquet``).
    found : haulcli.io.validation.Problems
        The same problems as the screen found them (``listed``, ``errors``, ``counts``),
        as the command line prints them.
    """

    problems: list[dict]
    summary: Summary
    file: str
    found: Problems = field(repr=False)

    @property
    def failed(self) -> bool:
        """Whether a problem would stop the analysis (``haulcli check`` exits 1)."""
        return bool((self.summary.get("quality") or {}).get("errors"))

    @property
    def ok(self) -> bool:
        """Whether the log can be analyzed (warnings allowed): not :attr:`failed`."""
        return not self.failed


def check(
    source: LogSource,
    *,
    max_gap: float = DEFAULT_MAX_GAP,
    name: str = "log",
    read: ReadOptions | None = None,
    **read_options: Any,
) -> CheckResult:
    """Check one log as ``haulcli check`` does: every problem in its data, all at once,
    nothing computed and nothing written.

    Parameters
    ----------
    source : str, os.PathLike, pandas.DataFrame, polars.DataFrame or pyarrow.Table
        As :func:`analyze` takes it; a path that cannot be read is a problem of the
        result (``unreadable``), as in ``analyze``.
    max_gap : float
        Gaps longer than this are reported. [s]
    name : str
        The name of a table source in the problems and the summary (``<name>.parquet``).
    read : ReadOptions or None
        The read options made and checked already (:func:`read_options`), in place of
        their keywords.
    **read_options
        The read options of :class:`haulcli.io.options.ReadOptions`, as :func:`analyze`
        takes them (``units``, ``column_map``, ``machine``, ``strict``,
        ``max_bad_fraction``, ``timezone``, ``time_format``, ``dayfirst``,
        ``resample``, ``delimiter``, ``decimal``, ``sheet``, ``skip_rows``,
        ``positions``, ``positions_tolerance``). A ``positions`` file is checked as
        ``analyze`` checks it before any log: one that serves no log is refused.

    Returns
    -------
    CheckResult
        Its ``problems``, ``summary``, ``ok`` and ``failed``.

    Raises
    ------
    TypeError
        A keyword that is not a read option (the message names those that are).
    haulcli.errors.UsageError
        A wrong option value (its ``field`` names the keyword).
    """
    import haulcli.jobs as jobs
    from haulcli.io.writers import dumps_json
    from haulcli.pipeline import Options

    options = dict(read_options)
    refuse_unknown(options, set(read_keywords()) if read is None else set(), check)
    if read is None:
        read = checked_read(options)
    Options(max_gap=max_gap)  # the analysis's own test of a longest gap
    jobs.check_positions_input(read)
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    with contextlib.ExitStack() as stack:
        folder = Path(".")
        if not isinstance(source, str):  # a table, read as the Parquet file it would be
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="haulcli-")))
        path, label = source_path(source, folder, name)
        found = jobs.check_log(path, read, max_gap)
    summary = json.loads(dumps_json(found.summary))
    relabel(summary, path, label)
    return CheckResult(summary["problems"], summary, label, found.problems)


def read_log(
    source: LogSource, *, max_gap: float = DEFAULT_MAX_GAP, **read_options: Any
) -> pa.Table:
    """A log in the canonical per-second form the analysis reads: ``time``, the strut
    pressures ``LF``, ``RF``, ``LR``, ``RR`` [kPa] and, where the log has them,
    ``speed`` [km/h], ``payload`` [t] and ``cycle``; one row per second the screen
    kept, a pressure null where it was not valid (blank, text, implausible ...).

    Parameters
    ----------
    source
        As :func:`analyze` takes it.
    max_gap : float
        Gaps longer than this are reported (as ``haulcli check --max-gap``). [s]
    **read_options
        The read options of :class:`haulcli.io.options.ReadOptions`.

    Raises
    ------
    AnalysisError
        The log has errors (its ``problems`` list them all).
    """
    import numpy as np
    import pyarrow as pa

    from haulcli.io.readers import LogReader
    from haulcli.io.validation import Problems, Screen
    from haulcli.profiles import POSITIONS

    options = dict(read_options)
    refuse_unknown(options, set(read_keywords()), read_log)
    read = checked_read(options)
    with tempfile.TemporaryDirectory(prefix="haulcli-") as tmp:
        path, label = source_path(source, Path(tmp), "log")
        problems = Problems(path, strict=read.strict)
        reader = LogReader(
            path, problems, read.units, read.column_map, read.machine, **read.reader_options()
        )
        parts = []
        try:
            screen = Screen(
                problems, max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
            )
            for chunk in reader.chunks():
                screened = screen(chunk)
                keep = screened.keep
                columns = {"time": chunk.time.filter(pa.array(keep))}
                for p in POSITIONS:
                    values = chunk.pressure[p][keep]
                    columns[p] = pa.array(values, mask=~screened.valid[p][keep])
                for key, values in chunk.optional.items():
                    columns[key] = pa.array(np.asarray(values)[keep], from_pandas=True)
                parts.append(pa.table(columns))
            screen.finish(reader.units)
        finally:
            reader.close()
        if problems.errors:
            listed = [p.as_dict() for p in problems.listed]
            first = listed[0]["message"] if listed else "see the problems"
            raise AnalysisError(f"{label}: the log has errors ({first})", listed, {})
        if not parts:
            raise AnalysisError(f"{label}: no data row", [], {})
        return pa.concat_tables(parts, promote_options="default")
