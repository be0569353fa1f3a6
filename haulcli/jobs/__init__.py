"""Whole jobs on one log file: check it, or analyze it into its outputs (or in memory).

This is where readers, the screen, the pipeline and the writers meet:

- :mod:`~haulcli.jobs.log` the one run of a log, for a file and for memory
  (:func:`analyze_log`, :func:`check_log`, :class:`LogRun`);
- :mod:`~haulcli.jobs.trend` a trend export's intervals, checked or analyzed;
- :mod:`~haulcli.jobs.reading` a log opened, its input and quality described;
- :mod:`~haulcli.jobs.placing` a log placed on the road (its positions);
- :mod:`~haulcli.jobs.outputs` a finished analysis's tables and summary;
- :mod:`~haulcli.jobs.discovery` which files are logs (:func:`find_logs`);
- :mod:`~haulcli.jobs.checks` what is checked before any work is done;
- :class:`ReadOptions` how a log is read (declared in :mod:`haulcli.io.options`).
"""

from haulcli.io.options import ReadOptions
from haulcli.jobs.checks import (
    check_out_folder,
    check_out_path,
    check_positions_input,
    check_reference_input,
)
from haulcli.jobs.discovery import LOG_KINDS, LOG_SUFFIXES, find_logs, is_log_file
from haulcli.jobs.log import (
    LogRun,
    analyze_log,
    check_log,
    log_reference,
)

__all__ = [
    "LOG_KINDS",
    "LOG_SUFFIXES",
    "ReadOptions",
    "LogRun",
    "analyze_log",
    "check_log",
    "check_out_folder",
    "check_out_path",
    "check_positions_input",
    "check_reference_input",
    "find_logs",
    "is_log_file",
    "log_reference",
]
