"""Bottoming-out events: runs of consecutive bottoming seconds, tracked across chunks.

A :class:`EventTracker` is fed one chunk at a time (:meth:`~EventTracker.update`) with a
position's bottoming flags and values at its valid seconds; an event still running at the
end of a chunk stays open and is continued by the next one, so where a log is cut into
chunks never changes its events. :meth:`~EventTracker.finish` closes what is open.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from haulcli.contract import Event, format_time
from haulcli.profiles import POSITIONS

#: Consecutive bottoming seconds belong to one event while no more than this apart. [s]
EVENT_STEP = 1.5


@dataclass(frozen=True)
class _Run:
    position: str
    start: float
    end: float
    samples: int
    min_stroke: float
    peak_pressure: float
    context: dict = field(default_factory=dict)
    """The log's optional channels (cycle, payload t, speed km/h) at the first second."""

    def joined(self, later: _Run) -> _Run:
        """This run continued by ``later``."""
        return replace(
            self,
            end=later.end,
            samples=self.samples + later.samples,
            min_stroke=min(self.min_stroke, later.min_stroke),
            peak_pressure=max(self.peak_pressure, later.peak_pressure),
        )

    def event(self, time_kind: str) -> Event:
        return Event(
            position=self.position,
            start=format_time(self.start, time_kind),
            end=format_time(self.end, time_kind),
            duration_s=self.end - self.start + 1.0,
            seconds=self.samples,
            min_stroke_m=self.min_stroke,
            peak_pressure_kpa=self.peak_pressure,
            cycle=_whole(self.context.get("cycle")),
            payload_t=_finite(self.context.get("payload")),
            speed_kmh=_finite(self.context.get("speed")),
        )


class EventTracker:
    """Bottoming-out events of every position of one log."""

    def __init__(self):
        self._closed: list[_Run] = []
        self._open: dict[str, _Run | None] = dict.fromkeys(POSITIONS)

    def update(self, position, bottoming, seconds, stroke, pressure, channels) -> None:
        """Add one chunk of one position: arrays over its valid seconds only."""
        if not bottoming.size:
            return
        open_run = self._open[position]
        step = np.diff(seconds)
        follows = np.r_[False, bottoming[:-1] & bottoming[1:] & (step <= EVENT_STEP)]
        starts = np.flatnonzero(bottoming & ~follows)
        ends = np.flatnonzero(bottoming & ~np.r_[follows[1:], False])
        continues = (
            open_run is not None and bottoming[0] and seconds[0] - open_run.end <= EVENT_STEP
        )
        if open_run is not None and not continues:
            self._closed.append(open_run)
            open_run = None
        for first, last in zip(starts, ends, strict=True):
            part = slice(first, last + 1)
            run = _Run(
                position,
                float(seconds[first]),
                float(seconds[last]),
                int(last - first + 1),
                float(np.min(stroke[part])),
                float(np.max(pressure[part])),
                {name: float(channel[first]) for name, channel in channels.items()},
            )
            if first == 0 and open_run is not None:
                run, open_run = open_run.joined(run), None
            if last == len(bottoming) - 1:
                open_run = run
            else:
                self._closed.append(run)
        self._open[position] = open_run

    def finish(self) -> None:
        """Close the events still open at the end of the log."""
        for position, run in self._open.items():
            if run is not None:
                self._closed.append(run)
            self._open[position] = None
        order = {p: i for i, p in enumerate(POSITIONS)}
        self._closed.sort(key=lambda r: (r.start, order[r.position]))

    def count(self, position: str) -> int:
        """Closed events of one position."""
        return sum(r.position == position for r in self._closed)

    def events(self, time_kind: str) -> list[Event]:
        """Every closed event, by start time then position."""
        return [r.event(time_kind) for r in self._closed]


def _finite(value):
    return None if value is None or value != value else value


def _whole(value):
    value = _finite(value)
    return None if value is None else int(value)
