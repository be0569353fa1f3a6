"""A fleet's logs in one run: discovery, the per-file work, resumability, executors and
the fleet tables.

The rooms:

- :mod:`~haulcli.fleet.discovery`: which files are the logs, where their outputs go;
- :mod:`~haulcli.fleet.worker`: one log, the unit of work (:func:`run_one`), whether its
  outputs are up to date, its truck id;
- :mod:`~haulcli.fleet.executors`: this process, a process pool or a dask cluster, each
  stopping cleanly;
- :mod:`~haulcli.fleet.plan`: the batch as a whole (:class:`Batch`);
- :mod:`~haulcli.fleet.tables`: the fleet tables made from the logs' summaries.

The fleet tables depend only on the logs, so they are the same byte for byte whichever
executor ran, with however many workers, and whether a log was analyzed now or skipped
as up to date.
"""

from haulcli.fleet import worker
from haulcli.fleet.discovery import Found, discover
from haulcli.fleet.executors import EXECUTORS, check_executor, cpu_count, run, start_executor
from haulcli.fleet.plan import Batch
from haulcli.fleet.tables import FLEET_FILES, FLEET_FOLDER, FLEET_SCHEMA_VERSION, log_seconds
from haulcli.fleet.worker import READ_FLAGS, Job, LogResult, parameters, run_one, up_to_date

__all__ = [
    "EXECUTORS",
    "FLEET_FILES",
    "FLEET_FOLDER",
    "FLEET_SCHEMA_VERSION",
    "READ_FLAGS",
    "Batch",
    "Found",
    "Job",
    "LogResult",
    "check_executor",
    "cpu_count",
    "discover",
    "log_seconds",
    "parameters",
    "run",
    "run_one",
    "start_executor",
    "up_to_date",
    "worker",
]
