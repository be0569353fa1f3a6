"""The reports and workbooks of an output folder, and outputs compared."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    from haulcli.reports.comparison import Comparison


@dataclass
class Reports:
    """What :func:`report` wrote; iterating it gives every file written.

    Attributes
    ----------
    logs : list of (pathlib.Path, list of pathlib.Path)
        Each log's summary and the files of its report (the HTML page first).
    fleet : list of pathlib.Path
        The fleet report's files (its HTML page last); none without a fleet folder.
    skipped : list of str
        A line for each summary that could not be reported, and why (the others are
        reported all the same).
    """

    logs: list[tuple[Path, list[Path]]]
    fleet: list[Path]
    skipped: list[str]

    @property
    def files(self) -> list[Path]:
        """Every file written: each log's, then the fleet's."""
        return [f for _, written in self.logs for f in written] + list(self.fleet)

    def __iter__(self) -> Iterator[Path]:
        return iter(self.files)

    def __len__(self) -> int:
        return len(self.files)


def report(
    outdir: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    timezone: str | None = None,
    xlsx: bool = False,
    display_units: str = "kpa",
) -> Reports:
    """Write the reports of an output folder as ``haulcli report`` does: every log's
    ``<stem>.report.html`` (self-contained), ``<stem>.report.md`` and figures, and
    ``fleet.report.html`` for a batch's fleet, drawn from the summaries, envelopes and
    fleet tables (the model is not run again). With ``xlsx`` also each log's Excel
    workbook (``<stem>.xlsx``: cycles, events, policy, struts, road places, a sheet
    each, units in the header row) and the fleet's (``fleet.xlsx``); the pressures of
    the log reports' tables and of the workbooks in ``display_units`` (``kpa``, ``psi``
    or ``bar``).

    Parameters
    ----------
    outdir : str or os.PathLike
        The output folder of :func:`analyze` (``Result.write``) or :func:`batch`.
    out : str, os.PathLike or None
        Where the reports go, mirroring the folders below ``outdir`` (default: beside
        the outputs).
    timezone : str or None
        Give times also on this IANA zone's clock (default: the ``timezone`` each log
        was analyzed with).

    Returns
    -------
    Reports
        The files written (each log's, then the fleet's: iterate it, or ``files``), and
        the summaries ``skipped`` that could not be reported, each with why.

    Raises
    ------
    haulcli.errors.UsageError
        ``timezone`` is not a time zone, ``display_units`` not a unit, ``out`` cannot
        be written (``field`` names it).
    haulcli.errors.HaulError
        ``outdir`` is not an output folder.
    """
    from haulcli.reports.build import write_reports

    done = write_reports(outdir, out, timezone, xlsx=xlsx, units=display_units)
    return Reports(list(done["logs"]), list(done["fleet"]), list(done["skipped"]))


def compare(
    expected: str | os.PathLike[str],
    actual: str | os.PathLike[str],
    *,
    rtol: float = 1e-9,
    atol: float = 1e-12,
) -> Comparison:
    """Compare two outputs (files, or folders of them file by file) as ``haulcli
    compare`` does: cells as typed values, numbers within ``atol + rtol·|expected|``,
    a summary's differences by key path.

    Parameters
    ----------
    expected, actual : str or os.PathLike
        The golden output and the new one, of the same kind.
    rtol, atol : float
        The relative and absolute tolerance for numbers.

    Returns
    -------
    haulcli.reports.comparison.Comparison
        Its ``differences`` (each with ``file``, ``what`` and ``detail``), the files
        ``compared``, and ``same``.

    Raises
    ------
    haulcli.errors.UsageError
        A tolerance below 0 (``field`` ``rtol`` or ``atol``).
    haulcli.errors.HaulError
        A path that is missing (``field`` ``expected`` or ``actual``), a file compared
        with a folder, a folder without outputs, a file that cannot be read.
    """
    from haulcli.reports.comparison import compare as compare_outputs

    return compare_outputs(Path(expected), Path(actual), rtol, atol)


def write_workbooks(
    folder: str | os.PathLike[str],
    *,
    display_units: str = "kpa",
    logs: Iterable[str | os.PathLike[str]] | None = None,
) -> list[Path]:
    """Write the Excel workbooks of an output folder beside its outputs, as
    ``analyze --xlsx`` and ``batch --xlsx`` do: ``<stem>.xlsx`` of each analyzed log
    (cycles, events, policy, struts, road places, a sheet each, units in the header row;
    with ``logs``, of those summary files only) and ``fleet.xlsx`` of a batch's fleet,
    pressures in ``display_units`` (``kpa``, ``psi``, ``bar``). Returns the files.

    Raises
    ------
    haulcli.errors.UsageError
        ``display_units`` is not a unit.
    """
    from haulcli.reports.build import write_workbooks as written

    return written(folder, display_units, logs)
