"""Which files are logs: a folder's logs (never an output of haulcli's own), and two
logs that would write the same outputs refused."""

from __future__ import annotations

import os
from pathlib import Path

from haulcli import contract
from haulcli.contract import (
    LogOutputs,
    SimulateOutputs,
)
from haulcli.errors import HaulError, UsageError
from haulcli.io.source import EXCEL_SUFFIXES, PARQUET_SUFFIXES

#: File endings read as logs when a folder is expanded: every kind the readers open.
LOG_SUFFIXES = (".csv", *PARQUET_SUFFIXES, *EXCEL_SUFFIXES)


#: The kinds of log a folder is searched for, as messages name them.
LOG_KINDS = ".csv, .parquet or Excel (.xlsx, .xls, .ods ...)"


def is_log_file(path: Path) -> bool:
    """Whether a file met in a folder is taken for a log: a kind the readers open, and
    not hidden, an Excel lock file (``~$name.xlsx``) or an output of haulcli's own (of
    analyze, or of simulate: :func:`_simulation_output`)."""
    name = path.name
    return (
        path.suffix.lower() in LOG_SUFFIXES
        and not name.startswith((".", "~$"))
        and not contract.is_output(name)
        and not _simulation_output(path)
    )


def _simulation_output(path: Path) -> bool:
    """A table ``haulcli simulate`` wrote: ``simulate.timeseries.csv`` beside its
    ``simulate.summary.json``, ``sweep_<x>.csv`` beside its ``sweep_<x>.json`` (so a log
    a user named ``sweep_T01.csv`` is still a log)."""
    made = SimulateOutputs.of(path)
    return path.name == made.table and path.with_name(made.summary).is_file()


def find_logs(logs: list[str], machine: str | None = None) -> list[str]:
    """Files as given; folders become the logs inside them, sorted (never an output of
    haulcli's own). Refuses two logs that would write the same outputs.
    """
    files: list[str] = []
    for log in logs:
        path = Path(log)
        if log != "-" and not path.exists():
            raise UsageError(f"{log}: no such file or folder{_flag_hint(log)}")
        if log != "-" and not os.access(path, os.R_OK):
            raise UsageError(f"{log}: not readable (permission denied)")
        if log != "-" and path.is_dir():
            found = sorted(str(p) for p in path.iterdir() if p.is_file() and is_log_file(p))
            if not found:
                raise HaulError(f"{log}: no {LOG_KINDS} logs in this folder")
            files += found
        else:
            files.append(log)
    stems: dict[str, str] = {}
    for f in files:
        name = LogOutputs.of(f, ".", machine=machine).stem
        if name in stems:
            raise HaulError(
                f"{stems[name]} and {f} would write the same outputs "
                f"({name}.*): analyze them into different output folders"
            )
        stems[name] = f
    return files


#: Words that look like a flag's value when a user writes ``--plot true``.
_FLAG_VALUES = {"true", "false", "yes", "no", "on", "off", "1", "0"}


def _flag_hint(word: str) -> str:
    if word.lower() in _FLAG_VALUES:
        return (
            f"; {word!r} was taken as a log: flags such as --plot and --strict take no "
            "value (write --plot, not --plot true)"
        )
    return ""
