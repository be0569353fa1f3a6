"""What the commands that fit a truck profile to logs share (calibrate-payload,
fit-truck): the profile and the logs found, the fit run, each log named for the guard."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from haulcli import api
from haulcli.cli._common import graded_errors, print_json, user_errors
from haulcli.cli._guard import current, on_chunk, on_log

if TYPE_CHECKING:
    from haulcli.api import ReadOptions


def fitted(fit: Callable[..., Any], logs: list[str], out, truck: str, read: ReadOptions, **given):
    """``fit`` (:func:`haulcli.api.calibrate_payload`, :func:`haulcli.api.fit_truck`) over
    the logs with the truck profile ``truck``: a wrong profile or log, exit 2; a wrong
    option or too little to fit, 2; a log or the tickets unreadable, the profile not
    written, 1. What ``fit`` returns."""
    from haulcli.profiles import load_truck  # here: --help loads no numpy

    with user_errors(code=2):
        base = load_truck(truck)
        files = api.find_logs(logs, machine=read.machine)
    with graded_errors():
        done = fit(files, out, truck=base, read=read, on_log=on_log, progress=on_chunk, **given)
    current["file"] = None
    return done


def print_written(result, out) -> None:
    """A fit as JSON (``--json``), with the file it was written to."""
    print_json(result.as_dict() | {"written": str(out)})
