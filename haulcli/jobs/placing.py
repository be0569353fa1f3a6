"""A log placed on the road: its positions channels, or a positions file beside it
joined to its seconds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from haulcli.errors import HaulError, UsageError
from haulcli.io.options import ReadOptions
from haulcli.io.readers import LogReader
from haulcli.io.validation import (
    Problems,
)
from haulcli.jobs.reading import open_log


def location_kind(channels) -> str | None:
    """The kind of positions a log's channels hold: ``geo``, ``grid`` or None."""
    from haulcli.io.columns import POSITION_CHANNELS

    for kind, pair in POSITION_CHANNELS.items():
        if all(c in channels for c in pair):
            return kind
    return None


def log_positions(path: str, read: ReadOptions, reader: LogReader, truck_id: str | None):
    """The ``--positions`` file of a log, read (None without one): its truck's fixes
    (``--positions-truck``, else ``truck_id``, else the log's file name), with the log's
    ground speed taken for the shares and the clocks' offset (the log read once more,
    its times and speed only).

    Raises UsageError for a file that cannot be joined to this log's times."""
    if read.positions is None:
        return None
    from haulcli.io.positions import Positions
    from haulcli.io.time_forms import TimeOptions

    times = TimeOptions(read.timezone, read.time_format, read.dayfirst)
    wanted = read.positions_truck or truck_id
    guessed = wanted is None and path != "-"
    if guessed:
        wanted = Path(path).stem
    positions = Positions(
        read.positions,
        read.positions_tolerance,
        times,
        sheet=read.positions_sheet,
        truck=wanted,
        max_gap_s=read.positions_max_gap,
        offset=read.positions_offset,
        guessed=guessed,
    )
    if positions.time_kind != reader.time_kind:
        raise UsageError(
            f"positions {read.positions}: its times are {positions.time_kind}, the log's "
            f"are {reader.time_kind}: both must be clock times (or both seconds)",
            field="positions",
        )
    if path == "-":
        positions.prepare(None, None, "the log came on stdin (read once)")
    elif not reader.has_speed:
        positions.prepare(None, None, "the log has no ground speed")
    else:
        seconds, speed = _log_speed(path, read)
        positions.prepare(seconds, speed)
    return positions


def _log_speed(path: str, read: ReadOptions) -> tuple[np.ndarray, np.ndarray]:
    """The log's seconds and ground speed (km/h), read as the analysis reads them."""

    problems = Problems(path, strict=read.strict)  # the analysis reports them, not this
    reader = open_log(path, read, problems)
    seconds, speed = [], []
    if reader is not None:
        try:
            for chunk in reader.chunks():
                seconds.append(chunk.seconds)
                found = chunk.optional.get("speed")
                speed.append(found if found is not None else np.full(len(chunk), np.nan))
        except HaulError:  # the reader stopped: the analysis reports why
            pass
        finally:
            reader.close()
    if not seconds:
        return np.empty(0), np.empty(0)
    return np.concatenate(seconds), np.concatenate(speed)


def positions_problems(positions, problems: Problems) -> None:
    """What a position file did not give this log: its truck's fixes, a clear match of
    the clocks; the times it gave twice at two places."""
    feed = positions.feed
    name = positions.path
    if positions.missing_truck is not None:
        problems.add(
            "positions-truck",
            f"{name} has no fix of truck {positions.missing_truck!r} (its trucks: "
            f"{', '.join(feed.trucks[:12])}{' ...' if len(feed.trucks) > 12 else ''}): "
            "the log is not placed (see --positions-truck)",
        )
    elif not len(positions.seconds):
        problems.add("positions-truck", f"{name} has no fix of the log's truck")
    if feed.repeated:
        problems.add(
            "positions-repeated",
            f"{name}: {feed.repeated} times given twice at two places (the first kept)",
            count=feed.repeated,
        )
    refused = positions.refused
    if refused is not None and len(positions.seconds):
        problems.add(
            "positions-clock",
            f"{name}: the clocks cannot be matched ({refused}); give the log's clock minus "
            "the file's with --positions-offset SECONDS (0: the same clock)",
        )
