"""Where haul cycles begin and end, found as the chunks arrive (:class:`CycleTracker`).

The tracker keeps only the seconds since the current cycle began (and a margin before
it), so its memory does not grow with the log; every quantity it computes from a second
depends on at most :data:`MARGIN` seconds around it, so where chunks are cut never
changes a cycle. The cycles a chunk closes are measured together, each quantity for all
of them in one pass over their seconds, and each cycle's numbers are those it would have
alone, to the last bit. With ``states`` it also hands over each second's state and cycle
number as the cycles holding them are emitted (the per-second ``--cycle-columns``).

:class:`LevelsTracker` learns the truck's levels alone, exactly as the cycle tracker
does: the pre-pass of ``--reference log``.
"""

from __future__ import annotations

import numpy as np

from haulcli.models import suspension
from haulcli.models.frame import balance
from haulcli.pipeline.cycles import levels as learned
from haulcli.pipeline.cycles.measure import CycleMeasure
from haulcli.pipeline.cycles.states import (
    STEP_LAG,
    Segments,
    fill,
    moving_seconds,
    segment,
    travel_threshold,
)
from haulcli.pipeline.cycles.table import COLUMNS, CycleTable
from haulcli.profiles import POSITIONS, Truck
from haulcli.profiles.fit import fitting_trucks, profile_fits, profile_sprung_t

__all__ = ["COLUMNS", "MARGIN", "MAX_CYCLE_S", "CycleTracker", "LevelsTracker", "balance"]

#: Seconds around a second that any quantity of it depends on.
MARGIN = 64
#: A cycle longer than this is cut (a truck parked for hours, a log without loading). [s]
MAX_CYCLE_S = 6 * 3600

_CHANNELS = ("force", "stroke", "bottoming", "g_level", "tire")
# The buffer holds the per-position channels one row per position (4 × seconds), the
# others one value a second.
_WIDE = (*_CHANNELS, "filled")


class _Learner:
    """When and from what the levels of one log are learned
    (:mod:`~haulcli.pipeline.cycles.levels`): its first ``LEARN_S`` seconds kept, else
    2, 4 … times as many up to ``LEARN_MAX_S``, else the profile's; a log that ends
    before, from all of it (else the profile's); with the strut pressures of the empty
    truck standing in those seconds.

    :class:`CycleTracker` learns with one, and so does :class:`LevelsTracker`, the
    pre-pass that needs the levels alone (``--reference log``): both learn the same
    levels from the same seconds.

    Parameters
    ----------
    area_m2 : ndarray
        Cylinder areas LF, RF, LR, RR. [m²]
    profile : Levels
        The profile's levels (:func:`~haulcli.pipeline.cycles.levels.prior`), taken
        where the log shows none.
    """

    def __init__(self, area_m2: np.ndarray, profile: learned.Levels):
        self._area, self._profile = np.asarray(area_m2, dtype=float), profile
        self._attempt = learned.LEARN_S
        #: The levels, once learned (None before).
        self.levels: learned.Levels | None = None
        #: Without a speed channel, the pressures' fluctuation above which the truck
        #: travels (:func:`~haulcli.pipeline.cycles.states.travel_threshold`). [kPa]
        self.travel_kpa = float("nan")

    def wants(self, seen: int, final: bool = False) -> bool:
        """Whether :meth:`step` has anything to do with ``seen`` seconds kept."""
        return self.levels is None and (final or seen >= self._attempt)

    def step(self, forces: np.ndarray, speed: np.ndarray | None, final: bool) -> bool:
        """Learn the levels once enough seconds have come (all of them with ``final``,
        the log's end); whether they are learned.

        Parameters
        ----------
        forces : ndarray
            Strut forces (4 × seconds) of every second kept since the log began, gaps
            filled. [kN]
        speed : ndarray or None
            Ground speed of the same seconds, gaps filled; None without a speed
            channel. [km/h]
        final : bool
            The log has ended: learn from what there is.
        """
        seen = forces.shape[1]
        while self.levels is None:
            if final:
                self._use(learned.learn(forces, self._area), forces, speed, seen)
                if self.levels is None:
                    self._use(self._profile, forces, speed, 0)
            elif seen >= self._attempt:
                count = self._attempt
                self._use(learned.learn(forces[:, :count], self._area), forces, speed, count)
                self._attempt *= 2
                if self.levels is None and self._attempt > learned.LEARN_MAX_S:
                    self._use(self._profile, forces, speed, 0)
            else:
                return False
        return True

    def _use(self, levels: learned.Levels | None, forces, speed, count: int) -> None:
        """Take ``levels`` (learned from the first ``count`` seconds), with the strut
        pressures of the empty truck standing in those seconds."""
        if levels is None:
            return
        self.travel_kpa = travel_threshold(levels.span_kn / self._area.sum(), levels.quiet_kpa)
        if levels.source == "log":
            forces = forces[:, :count]
            moving = moving_seconds(
                None if speed is not None else (forces / self._area[:, None]).T,
                None if speed is None else speed[:count],
                self.travel_kpa,
            )
            levels = learned.with_standing(levels, forces, moving, self._area)
        self.levels = levels


def next_start(
    seg: Segments, a: int, reliable: int, leading: bool, flags: Flags | None = None
) -> int | None:
    """The next loading start after buffer second ``a`` of ``seg`` (its seconds
    before ``reliable`` certain; ``leading``: ``a`` begins the log's first, partial
    cycle); None while it is not certain. ``flags``: where ``seg`` is loaded and empty
    (:class:`Flags`), made once for every start looked for in it.

    After the truck was last emptied, the next load is where the level next reaches
    loaded; its loading starts at the first pass from the emptying up to there, or,
    where none is seen first (buckets landing in a gap of the log, on a coarse
    trend's minute steps, while the truck creeps), where the level last left empty
    before it. A pass of a later loading never starts this one: every load is a
    cycle of its own.
    """
    if leading and a < len(seg.empty) and seg.empty[a]:
        emptied = a
    else:
        k = int(np.searchsorted(seg.dump_ends, a, side="right"))
        if k == len(seg.dump_ends):
            return None
        emptied = int(seg.dump_ends[k])
    flags = Flags(seg) if flags is None else flags
    i = int(np.searchsorted(flags.loaded, emptied, side="left"))
    if i == len(flags.loaded) or flags.loaded[i] >= reliable:
        return None
    full = int(flags.loaded[i])
    k = int(np.searchsorted(flags.empty, full, side="left")) - 1  # the last empty before
    left = int(flags.empty[k]) + 1 if k >= 0 and flags.empty[k] >= emptied else emptied
    j = int(np.searchsorted(seg.passes, emptied, side="left"))
    if j < len(seg.passes) and seg.passes[j] <= left + STEP_LAG:
        return int(seg.passes[j])
    return left


class Flags:
    """Where a segmentation (:class:`~haulcli.pipeline.cycles.states.Segments`) is loaded
    and where it is empty, as sorted buffer indices: each start :func:`next_start` looks
    for is then a search, not a scan of the rest of the buffer."""

    def __init__(self, seg: Segments):
        self.loaded = np.flatnonzero(seg.loaded)
        self.empty = np.flatnonzero(seg.empty)


class ChunkBuffer:
    """The chunks' kept seconds made one buffer of channels (a row a position for the
    strut channels), each strut force and the speed also filled across invalid samples
    (:func:`~haulcli.pipeline.cycles.states.fill`, from the last ones before the
    chunk), and the steps of the log's own cycle counter.

    Parameters
    ----------
    has_speed : bool
        Whether the log has a ground-speed channel.
    profile_empty : ndarray
        The profile's empty strut forces, filled in before the first valid sample. [kN]
    """

    def __init__(self, has_speed: bool, profile_empty: np.ndarray):
        self.has_speed = has_speed
        self._last_force, self._last_speed = profile_empty.copy(), np.array([0.0])
        self._counter_steps: list[np.ndarray] = []
        self._last_counter = np.nan

    def grown(self, old, seconds, speed, channels, payload, counter, keep) -> dict:
        """``old`` (the seconds still held; None: none) and after it the chunk's rows
        in ``keep``: ``channels`` the per-position force, stroke, bottoming, g-level and
        tire force (see :meth:`CycleTracker.update`)."""
        every = keep.all()

        def kept_rows(values):
            return np.nan if values is None else values if every else np.asarray(values)[keep]

        # The buffer grows by the chunk's kept rows: the seconds still held, then the new.
        names = ["seconds", *_WIDE, "payload", "counter"]
        names += ["speed", "speed_filled"] if self.has_speed else []
        held = 0 if old is None else len(old["seconds"])
        size = held + int(keep.sum())
        buf, new = {}, {}
        for name in names:
            buf[name] = np.empty((len(POSITIONS), size) if name in _WIDE else size)
            if old is not None:
                buf[name][..., :held] = old[name]
            new[name] = buf[name][..., held:]
        new["seconds"][:] = kept_rows(seconds)
        for name, values in zip(_CHANNELS, channels, strict=True):
            for i, p in enumerate(POSITIONS):
                new[name][i] = kept_rows(values[p])
        new["filled"][:] = fill(new["force"], self._last_force)
        self._last_force = new["filled"][:, -1].copy()
        if self.has_speed:
            new["speed"][:] = kept_rows(speed)
            new["speed_filled"][:] = fill(new["speed"][None], self._last_speed)[0]
            self._last_speed = new["speed_filled"][-1:].copy()
        new["payload"][:] = kept_rows(payload)
        new["counter"][:] = kept_rows(counter)
        if counter is not None:
            self._counter(new["seconds"], new["counter"])
        return buf

    def counter_steps(self) -> np.ndarray | None:
        """When the log's cycle counter stepped [s]; None without a counter."""
        return np.concatenate(self._counter_steps) if self._counter_steps else None

    def _counter(self, seconds: np.ndarray, counter: np.ndarray) -> None:
        """Record when the log's cycle counter steps."""
        previous = np.r_[self._last_counter, counter[:-1]]
        filled = fill(previous[None], np.array([np.nan]))[0]
        steps = np.isfinite(counter) & np.isfinite(filled) & (counter != filled)
        self._counter_steps.append(seconds[steps])
        finite = counter[np.isfinite(counter)]
        if len(finite):
            self._last_counter = finite[-1]


class StateRecord:
    """The state codes, cycle numbers and cycle rows of the seconds of the cycles
    emitted and not yet taken, in the order the seconds were kept (for the per-second
    table's ``cycle`` and ``state`` columns)."""

    def __init__(self):
        self._states: list[tuple[np.ndarray, ...]] = []

    def record(self, codes: np.ndarray, spans: list[tuple], count: int) -> None:
        """Keep the state codes of the seconds of ``spans`` (back to back, as measured,
        the last rows of the table, ``count`` rows long), each second's cycle number and
        its cycle's row."""
        length = np.array([b - a for a, b, *_ in spans])
        number = np.array([span[-1] for span in spans], dtype=np.int32)
        rows = np.arange(count - len(spans), count, dtype=np.int64)
        self._states.append((codes, np.repeat(number, length), np.repeat(rows, length)))

    def take(self, rows: bool = False) -> tuple[np.ndarray, ...]:
        """The states recorded since the last call (see :meth:`CycleTracker.take_states`)."""
        taken, self._states = self._states, []
        width = 3 if rows else 2
        if not taken:
            return (np.empty(0, np.int8), np.empty(0, np.int32), np.empty(0, np.int64))[:width]
        if len(taken) == 1:
            return taken[0][:width]
        return tuple(np.concatenate(parts) for parts in list(zip(*taken, strict=True))[:width])


class CycleTracker:
    """The haul cycles of one log, fed chunk by chunk (see the module's description).

    Parameters
    ----------
    truck : Truck
        The truck profile: areas, empty-truck forces, target payload, ideal shares.
    has_speed : bool
        Whether the log has a ground-speed channel.
    target_payload_t : float, optional
        Target payload of the 10/10/20 policy instead of the profile's. [t]
    states : bool, optional
        Also record the state code and the cycle number of every second kept, as the
        cycles holding them are emitted (:meth:`take_states`), for the per-second
        table's ``cycle`` and ``state`` columns.
    """

    def __init__(
        self,
        truck: Truck,
        has_speed: bool,
        target_payload_t: float | None = None,
        states: bool = False,
    ):
        self.truck, self.has_speed = truck, has_speed
        self.target_t = float(target_payload_t or truck.target_payload_t)
        self._area = truck.areas()
        self._profile_empty = np.array([truck.strut(p).empty_force_kn for p in POSITIONS])
        # The states are judged against the levels the log shows (learned from its first
        # seconds, see levels.py), or the profile's where it shows none; never against
        # the policy's target, so --target-payload never moves a cycle.
        self.levels: learned.Levels | None = None
        self._learner = _Learner(self._area, self._prior())
        self._seen = 0
        self._measure = CycleMeasure(truck, self.target_t)
        #: The cycles found so far.
        self.table = CycleTable(truck, self.target_t)
        self._buffer: dict[str, np.ndarray] | None = None
        self._chunks = ChunkBuffer(has_speed, self._profile_empty)
        self._offset = self._anchor = self._number = 0
        self._leading = True
        # With ``states``: the states of the seconds emitted and not yet taken.
        self._states = StateRecord() if states else None

    # -- feeding -----------------------------------------------------------------------

    def update(
        self,
        seconds,
        speed,
        force,
        stroke,
        bottoming,
        g_level,
        tire_force,
        payload=None,
        counter=None,
        kept=None,
    ) -> None:
        """Add one chunk.

        Parameters
        ----------
        seconds : ndarray
            Time of each row. [s]
        speed : ndarray or None
            Ground speed. [km/h]
        force, stroke, bottoming, g_level, tire_force : dict
            Per position: strut force [kN], available stroke [m], bottoming flags, g-level
            [-], tire force [kN]; NaN (False) where the sample is not valid.
        payload : ndarray or None
            The on-board payload channel. [t]
        counter : ndarray or None
            The log's cycle counter. [-]
        kept : ndarray of bool, optional
            The rows the screen kept (default all).
        """
        keep = np.ones(len(seconds), bool) if kept is None else np.asarray(kept, bool)
        if not keep.any():
            return
        held = 0 if self._buffer is None else len(self._buffer["seconds"])
        channels = (force, stroke, bottoming, g_level, tire_force)
        self._buffer = self._chunks.grown(
            self._buffer, seconds, speed, channels, payload, counter, keep
        )
        self._seen += len(self._buffer["seconds"]) - held
        if self.levels is None and not self._learn(final=False):
            return
        self._scan(final=False)

    def finish(self) -> None:
        """The log has ended: close the cycles still open."""
        if self._buffer is not None:
            if self.levels is None:
                self._learn(final=True)
            self._scan(final=True)
            self._buffer = None
        if self.truck.placement_against == "log":
            self.table.place_against_usual_split()

    # -- the truck's levels -------------------------------------------------------------

    def _learn(self, final: bool) -> bool:
        """Learn the levels from the first seconds kept, once enough have come (all of
        them at the end of the log); the profile's when they show one mode. Until then
        the buffer keeps every second since the log began. Whether learned."""
        if not self._learner.wants(self._seen, final):
            return self.levels is not None
        buf = self._buffer
        assert buf is not None  # called once a chunk has been added
        self._learner.step(buf["filled"], buf.get("speed_filled"), final)
        if self._learner.levels is None:
            return False
        self._travel_kpa = self._learner.travel_kpa
        self.levels = self._measure.levels = self._learner.levels
        return True

    def _prior(self) -> learned.Levels:
        return learned.prior(self._profile_empty, self.truck.target_payload_t)

    # -- finding cycles ----------------------------------------------------------------

    def _scan(self, final: bool) -> None:
        """Emit every cycle whose end is now certain; drop the seconds before the current."""
        buf, levels = self._buffer, self.levels
        assert buf is not None and levels is not None  # a chunk added, the levels learned
        n = len(buf["seconds"])
        speed = buf.get("speed_filled")
        seg = segment(
            buf["filled"].sum(axis=0),
            buf["filled"][:2].sum(axis=0),
            None if speed is not None else (buf["filled"] / self._area[:, None]).T,
            speed,
            levels.empty_kn,
            levels.span_kn,
            self._travel_kpa,
        )
        reliable = n if final else n - MARGIN
        a = self._anchor - self._offset
        spans = []  # (start, end, partial, loading, number) of each cycle now certain
        flags = Flags(seg)
        while True:
            b, cut = next_start(seg, a, reliable, self._leading, flags), False
            if b is None:
                if reliable - a <= MAX_CYCLE_S:
                    break
                b, cut = a + MAX_CYCLE_S, True
            if b > a:
                spans.append((a, b, self._leading or cut, not self._leading, self._number))
            self._number += 0 if cut else 1
            a, self._leading = b, cut
        if final and a < n:
            spans.append((a, n, True, not self._leading, self._number))
            a = n
        if spans:
            numbers, words, codes = self._measure.measure(buf, seg, spans)
            self.table.add(numbers, words)
            if self._states is not None:
                self._states.record(codes, spans, self.table.count)
        self._anchor = self._offset + a
        drop = max(a - MARGIN, 0)
        self._buffer = {k: v[..., drop:] for k, v in buf.items()}
        self._offset += drop

    # -- results -------------------------------------------------------------------------

    def take_states(self, rows: bool = False) -> tuple[np.ndarray, ...]:
        """The state codes (int8, :data:`~haulcli.pipeline.cycles.states.STATES`) and the
        cycle numbers (int32, as the cycles' ``cycle`` column) of the seconds kept whose
        cycle has been emitted since the last call, in the order the seconds came; with
        ``rows``, also each second's cycle row (int64: its place in the cycles table,
        from 0; two rows of a cycle cut at :data:`MAX_CYCLE_S` share a number).

        Every second kept is in exactly one cycle, so over a log the calls return each
        second kept once (the last after :meth:`finish`). Needs ``states=True``.
        """
        if self._states is None:
            raise ValueError("CycleTracker(states=True) records the states of the seconds")
        return self._states.take(rows)

    @property
    def count(self) -> int:
        """Cycles found so far."""
        return self.table.count

    def iter_rows(self, time_kind: str):
        """One dict per cycle (the columns :data:`COLUMNS`), times written as
        ``time_kind``, made a few at a time."""
        return self.table.iter_rows(time_kind)

    def rows(self, time_kind: str) -> list[dict]:
        """Every cycle as a dict (see :meth:`iter_rows`)."""
        return list(self.iter_rows(time_kind))

    def summary(self, time_kind: str) -> dict:
        """The cycles section of the summary (:meth:`CycleTable.summary`)."""
        steps = self._chunks.counter_steps()
        out = self.table.summary(time_kind, steps)
        wrong = wrong_truck(
            self.truck, self.levels, self.table, self._area, out["payload"]["mean_t"]
        )
        if wrong is not None:
            known = out["payload"]["profile_note"]
            out["payload"]["profile_note"] = wrong if known is None else f"{wrong}; {known}"
        levels = (self.levels or self._prior()).record(self._area)
        at = list(out).index("seconds") + 1
        return dict([*list(out.items())[:at], ("levels", levels), *list(out.items())[at:]])


class LevelsTracker:
    """The truck's levels alone, learned from a log's first seconds exactly as
    :class:`CycleTracker` learns them (the same seconds kept, gaps filled alike, the same
    :class:`~haulcli.pipeline.cycles.levels.Learner`), without finding a cycle: a
    pre-pass that needs the levels before the analysis starts (``--reference log``).

    It holds the strut forces (and speed) of the seconds read until the levels are
    learned, as the cycle tracker does: at most
    :data:`~haulcli.pipeline.cycles.levels.LEARN_MAX_S` seconds.

    Parameters
    ----------
    truck : Truck
        The truck profile: cylinder areas, empty strut forces, nominal payload.
    has_speed : bool
        Whether the log has a ground-speed channel.
    """

    def __init__(self, truck: Truck, has_speed: bool):
        self.has_speed = has_speed
        self._area = truck.areas()
        self._profile_empty = np.array([truck.strut(p).empty_force_kn for p in POSITIONS])
        prior = learned.prior(self._profile_empty, truck.target_payload_t)
        self._learner = _Learner(self._area, prior)
        self._forces: list[np.ndarray] = []
        self._speed: list[np.ndarray] = []
        self._seen = 0
        #: Per position LF, RF, LR, RR: whether the seconds the levels were learned from
        #: hold a sample of it (set once they are learned).
        self.sampled: np.ndarray = np.zeros(len(POSITIONS), bool)

    @property
    def levels(self) -> learned.Levels | None:
        """The levels, once learned (None before)."""
        return self._learner.levels

    def update(self, force: dict, speed=None, kept=None) -> bool:
        """Add one chunk; whether the levels are learned (no more chunks are needed).

        Parameters
        ----------
        force : dict
            Per position the strut force, NaN where the sample is not valid. [kN]
        speed : ndarray or None
            Ground speed. [km/h]
        kept : ndarray of bool, optional
            The rows the screen kept (default all).
        """
        if self.levels is not None:
            return True
        keep = slice(None) if kept is None else np.asarray(kept, bool)
        forces = np.stack([np.asarray(force[p], dtype=float)[keep] for p in POSITIONS])
        if not forces.shape[1]:
            return False
        self._forces.append(forces)
        if self.has_speed:
            self._speed.append(np.asarray(speed, dtype=float)[keep])
        self._seen += forces.shape[1]
        if self._learner.wants(self._seen):
            self._step(final=False)
        return self.levels is not None

    def finish(self) -> learned.Levels:
        """The log has ended (or no more is read): the levels, from what there is."""
        if self.levels is None:
            self._step(final=True)
        levels = self.levels
        assert levels is not None  # a final step settles (on the profile's at worst)
        return levels

    def _step(self, final: bool) -> None:
        raw = np.concatenate(self._forces, axis=1) if self._forces else np.empty((4, 0))
        self._forces = [raw]
        speed = None
        if self.has_speed:
            speed = np.concatenate(self._speed) if self._speed else np.empty(0)
            self._speed = [speed]
            speed = fill(speed[None], np.array([0.0]))[0]
        self._learner.step(fill(raw, self._profile_empty), speed, final)
        if self.levels is not None:
            self.sampled = np.asarray(np.isfinite(raw[:, : self.levels.seconds]).any(axis=1))
            self._forces, self._speed = [], []


def wrong_truck(truck: Truck, levels, table, area, mean_load_t: float | None) -> str | None:
    """Whether the log's empty truck (its learned ``levels``' empty level, read with
    this profile's ``area``) or its mean load lie far outside what the profile's model
    weighs (:func:`~haulcli.profiles.fits`): a note naming the built-in models that
    fit them; None where the profile fits, or the log shows no empty truck."""
    if levels is None or levels.source != "log":
        return None
    tare_t = levels.empty_kn / suspension.G
    onboard = table.column("onboard_payload_t")
    onboard = onboard[np.isfinite(onboard) & (onboard > 0)]
    onboard_t = float(onboard.mean()) if onboard.size else None
    # The on-board channel weighs the loads whatever the struts' areas: the profile is
    # judged by it where the log has one.
    if profile_fits(truck, tare_t, mean_load_t if onboard_t is None else onboard_t):
        return None
    others = [
        t.name
        for t in fitting_trucks(levels.empty_forces_kn, area, mean_load_t, onboard_t)
        if t.name != truck.name
    ]
    load = "" if mean_load_t is None else f" and its loads {mean_load_t:.0f} t on average"
    if onboard_t is not None:
        load += f" ({onboard_t:.0f} t on the on-board payload channel)"
    return (
        f"the log's empty truck weighs {tare_t:.0f} t on its struts{load}, read with "
        f"the {truck.name} profile, far from what a {truck.make_model} weighs "
        f"({profile_sprung_t(truck):.0f} t empty on its struts, "
        f"{truck.target_payload_t:g} t rated): the profile is likely not this "
        "truck's; models that fit: "
        + (", ".join(others) if others else "none of the built-in ones")
        + " (--truck NAME, then haulcli fit-truck)"
    )
