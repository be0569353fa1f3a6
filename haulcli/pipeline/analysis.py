"""The per-second pipeline: screened chunks in, contract rows, events and summary out.

Data flows one way: a reader yields canonical chunks, the screen checks them, and
:class:`Analysis` sends each chunk through the model chain (:mod:`haulcli.pipeline.chain`) for
every position, hands the results to the pieces that remember across chunks (oil-sand
ground state, event tracker, extremes, haul cycles, the figures' envelopes) and,
unless asked not to, builds the chunk's rows of the per-second table (one row per
second per position, ordered by time then LF, RF, LR, RR). Nothing here reads or writes files.

With ``cycle_columns`` the rows also carry each second's haul cycle and state. Those are
certain only once the cycle tracker has closed the cycle holding the second (up to
:data:`~haulcli.pipeline.cycles.levels.LEARN_MAX_S` while the truck's levels are
learned, then at most a cycle, :data:`~haulcli.pipeline.cycles.MAX_CYCLE_S`, and
:data:`~haulcli.pipeline.cycles.MARGIN`), so the chunks' rows are held back until every
second in them is in an emitted cycle and come out then, in order, with the two columns
joined by the order of the seconds kept; :meth:`Analysis.finish` gives the rest.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from haulcli import contract
from haulcli._version import __version__
from haulcli.errors import UsageError
from haulcli.models import suspension
from haulcli.pipeline import chain
from haulcli.pipeline.background import InOrder, threads
from haulcli.pipeline.cycles import CycleTracker
from haulcli.pipeline.cycles.table import PAYLOAD_CALIBRATIONS
from haulcli.pipeline.envelopes import Envelopes
from haulcli.pipeline.events import EventTracker
from haulcli.pipeline.fatigue import FatigueTally
from haulcli.pipeline.ground import STANDING_SPEED, GroundState
from haulcli.pipeline.reference import REFERENCES, with_reference
from haulcli.pipeline.road import SEGMENT_M, Locator, RoadTally, check_crs
from haulcli.pipeline.rows import SecondsRows
from haulcli.pipeline.summary import Extremes
from haulcli.profiles import POSITIONS, Ground, Truck, load_ground

GROUNDS = ("rigid", "oilsand")
GROUND_MODES = ("standing", "moving")


@dataclass(frozen=True)
class Options:
    """How to analyze a log.

    Attributes
    ----------
    ground : str
        ``rigid`` (default) or ``oilsand``.
    ground_mode : str or None
        ``standing`` or ``moving`` for logs without a speed channel (oil sand only).
    passes : int
        Which pass over this road the truck makes; sets the loading cycle n of moving
        seconds (1 is fresh ground).
    max_gap : float
        Models with memory restart after a gap longer than this. [s]
    target_payload : float or None
        Target payload of the 10/10/20 policy; None: the truck profile's. [t]
    balance : bool
        Add the load-balance columns to the per-second table.
    ground_profile : Ground or None
        The oil-sand ground profile; None: the default (11 % bitumen oil sand).
    bands : bool
        On oil sand, add the ``_low``/``_high`` band columns from the ground profile's
        parameter ranges.
    payload_calibration : str
        Where the factor on the strut payload comes from: ``profile`` (the truck
        profile's ``payload_calibration``, the default, which leaves the on-board
        channel an independent check) or ``onboard`` (fitted to this log's own cycles
        against its on-board payload channel; the profile's where it cannot be).
    cycle_columns : bool
        Add ``cycle`` and ``state`` (each second's haul cycle and state, as in the cycles
        table) to the per-second table.
    reference : str
        Where each strut's reference pressure ``P_u`` of the gas law [3.3] comes from:
        ``profile`` (the truck profile's, the default) or ``log`` (the log's own pressure
        of the empty truck standing, ``S_u`` the profile's;
        :mod:`haulcli.pipeline.reference`).
    road : bool
        Tally what each road segment did to the truck (:mod:`haulcli.pipeline.road`)
        even without positions in the log: the road is then the distance along the
        cycle. A log with positions is always tallied.
    segment_m : float
        Edge of a road segment's grid cell (or distance bin). [m]
    crs : str or None
        The metric grid positions are placed on (``EPSG:32612``); None: the UTM zone of
        the first fix, or a local grid for x/y positions.
    """

    ground: str = "rigid"
    ground_mode: str | None = None
    passes: int = 1
    max_gap: float = contract.DEFAULT_MAX_GAP
    target_payload: float | None = None
    balance: bool = False
    ground_profile: Ground | None = None
    bands: bool = False
    payload_calibration: str = "profile"
    cycle_columns: bool = False
    reference: str = "profile"
    road: bool = False
    segment_m: float = SEGMENT_M
    crs: str | None = None

    def __post_init__(self):
        if self.ground not in GROUNDS:
            raise UsageError(f"ground {self.ground!r}: expected rigid or oilsand", field="ground")
        if self.ground_mode not in (None, *GROUND_MODES):
            raise UsageError(
                f"ground_mode {self.ground_mode!r}: expected standing or moving",
                field="ground_mode",
            )
        if self.passes < 1:
            raise UsageError(
                f"passes {self.passes}: the first pass over fresh ground is 1", field="passes"
            )
        if (self.bands or self.ground_profile is not None) and self.ground != "oilsand":
            name = "bands" if self.bands else "ground_profile"
            raise UsageError(f"{name} is for oil sand: add ground='oilsand'", field=name)
        if not self.max_gap > 0:
            raise UsageError(f"max_gap {self.max_gap}: must be > 0 seconds", field="max_gap")
        if self.target_payload is not None and not self.target_payload > 0:
            raise UsageError(
                f"target_payload {self.target_payload}: must be > 0 tonnes",
                field="target_payload",
            )
        if self.payload_calibration not in PAYLOAD_CALIBRATIONS:
            raise UsageError(
                f"payload_calibration {self.payload_calibration!r}: expected "
                f"{' or '.join(PAYLOAD_CALIBRATIONS)}",
                field="payload_calibration",
            )
        if self.reference not in REFERENCES:
            raise UsageError(
                f"reference {self.reference!r}: expected {' or '.join(REFERENCES)}",
                field="reference",
            )
        if not self.segment_m > 0:
            raise UsageError(
                f"segment_m {self.segment_m:g}: a segment's edge in metres, > 0", field="segment_m"
            )
        try:
            check_crs(self.crs)
        except ValueError as exc:
            raise UsageError(f"crs {exc}", field="crs") from None


class Analysis:
    """Chunk by chunk from screened canonical chunks to per-second tables.

    Parameters
    ----------
    truck : Truck
        The truck profile.
    options : Options
        Ground, passes, gap limit.
    time_kind : str
        ``timestamp`` or ``seconds``: how the log's time is written out.
    has_speed : bool
        Whether the log has a ground-speed channel (oil sand: standing or moving).
    reference_kpa : dict, optional
        With ``options.reference`` ``log``: each position's reference pressure ``P_u``,
        the log's own (:class:`~haulcli.pipeline.reference.LogReference`; None for a
        position the log has no sample of). [kPa]
    location : str, optional
        The log's positions: ``geo`` (``lat`` and ``lon`` channels) or ``grid`` (``x``
        and ``y``); None: the log has none.

    Attributes
    ----------
    profile : Truck
        The truck profile as given: its name and hash in :meth:`parameters`; the haul
        cycles use it (their strut-health gas law compares axle partners, whose
        profile ``P_u`` cancel).
    truck : Truck
        The truck every per-second figure is computed with: the profile, with the log's
        ``P_u`` under ``--reference log``.
    """

    def __init__(
        self,
        truck: Truck,
        options: Options,
        time_kind: str,
        has_speed: bool,
        reference_kpa: dict | None = None,
        location: str | None = None,
    ):
        self.profile, self.options, self.time_kind = truck, options, time_kind
        self.reference_kpa = reference_kpa
        self.truck = truck = _computed_with(truck, options, reference_kpa)
        self.oilsand = options.ground == "oilsand"
        if self.oilsand and not has_speed and options.ground_mode is None:
            raise UsageError(
                "the log has no ground-speed channel, so standing and moving seconds cannot "
                "be told apart: pass ground_mode='standing' or ground_mode='moving'",
                field="ground_mode",
            )
        bands = options.bands and self.oilsand
        self.location = location
        self._road_feed = RoadFeed(options, location, self.oilsand, time_kind, truck.fatigue)
        self.locator, self.road = self._road_feed.locator, self._road_feed.road
        self._rows = SecondsRows(options, time_kind, bands, location is not None)
        self.schema, self.columns = self._rows.schema, self._rows.columns
        self.ground_profile = options.ground_profile or load_ground()
        self.ground = GroundState(
            truck, self.ground_profile, has_speed, options.ground_mode, options.passes, bands
        )
        self._stats = PositionStats(truck, self.oilsand, bands)
        self.extremes, self.events = self._stats.extremes, self._stats.events
        self.has_speed = has_speed
        # Every second's state and cycle: the fatigue per cycle and state needs them.
        self._states = True
        #: Rainflow cycles and damage per cycle, state and log (:mod:`.fatigue`).
        self.fatigue = FatigueTally(truck.fatigue, options.max_gap)
        # The fatigue count and the envelopes are made beside the rest of each chunk's
        # work, their calls in order (read them once finish has returned).
        self._tallies = InOrder(name="haulcli-tallies", inline=threads() == 1)
        self._prepared = False
        self.cycles = CycleTracker(
            self.profile, has_speed, options.target_payload, states=self._states
        )
        self.envelopes = Envelopes(truck, time_kind, self.oilsand)
        self._restart_flags = 0
        self.first_seconds = np.nan
        self.last_seconds = np.nan

    def process(self, chunk, screened, table: bool = True) -> pa.Table | None:
        """Compute one chunk; return its per-second rows (valid samples only), in contract
        order, or None with ``table=False`` (the statistics are kept either way).

        With ``cycle_columns``, the rows returned are those of the earlier chunks and this
        one whose every second now has its cycle (None while there are none): written
        one after the other, they are the table in order; :meth:`finish` gives the rest.
        """
        if not self._prepared:  # the compiled count loads on the tallies' thread meanwhile
            self._tallies.call(self.fatigue.prepare)
            self._prepared = True
        seconds, kept = chunk.seconds, screened.keep
        if kept.any():
            if np.isnan(self.first_seconds):
                self.first_seconds = seconds[kept][0]
            self.last_seconds = seconds[kept][-1]
        self._restart_flags += int(screened.restart.sum())
        stops = None
        if self.oilsand:
            speed = chunk.optional.get("speed")
            stops = self.ground.stops(seconds, speed, kept, screened.restart)
        per_position = {}
        for position in POSITIONS:
            valid = screened.valid[position]
            pressure = np.where(valid, chunk.pressure[position], np.nan)
            strut = self.truck.strut(position)
            values = chain.rigid_ground(pressure, strut, self.truck, table=table)
            if stops is not None:
                force = values["tire_force_kn"]
                values.update(self.ground.values(position, force, valid, seconds, stops))
            values["total_strain"] = chain.total_strain(values, self.truck)
            per_position[position] = values
            self._stats.update(position, values, valid, seconds, chunk)
        self._cycles(chunk, kept, per_position)
        values = {p: dict(v) for p, v in per_position.items()}  # later keys not seen
        self._tallies.call(self.envelopes.update, seconds, kept, dict(screened.valid), values)
        placed = None
        if self.locator is not None:
            placed = self._road_feed.place(chunk, kept)
            if table:
                self._rows.place(chunk, placed)
        forces = np.stack([per_position[p]["strut_force_kn"] for p in POSITIONS], axis=1)
        speed = _speed(chunk, placed)
        if self.road is not None:
            self._road_feed.add(chunk, kept, screened, per_position, placed, forces, speed)
        self._fatigue(chunk, kept, forces, speed)
        codes = numbers = None
        if self._states:
            codes, numbers, rows = self.cycles.take_states(rows=True)
            self._tallies.call(self.fatigue.take, codes, rows)
            if self.road is not None:
                self.road.take(codes, contract.CYCLE_STATES)
        if self._rows.held is not None:
            return self._rows.hold(chunk, screened, per_position, table, codes, numbers)
        return self._rows.table(chunk, screened, per_position) if table else None

    def _fatigue(self, chunk, kept, forces, speed) -> None:
        """Hand the kept seconds' strut forces and ground speed to the fatigue tally (a
        log faster than 1 Hz: its own samples, :func:`_sampled_forces`)."""
        speed = None if speed is None else speed[kept]
        if chunk.raw is None:
            self._tallies.call(self.fatigue.add, chunk.seconds[kept], forces[kept], speed)
            return
        forces, place = _sampled_forces(chunk, kept, self.truck)
        self._tallies.call(self.fatigue.add, chunk.seconds[kept], forces, speed, place)

    def _cycles(self, chunk, kept, per_position) -> None:
        """Hand the chunk's strut forces and per-position values to the cycle tracker."""

        def each(name):
            return {p: per_position[p][name] for p in POSITIONS}

        optional = chunk.optional
        self.cycles.update(
            chunk.seconds,
            optional.get("speed"),
            each("strut_force_kn"),
            each("stroke_m"),
            each("bottoming_out"),
            each("g_level"),
            each("tire_force_kn"),
            optional.get("payload"),
            optional.get("cycle"),
            kept,
        )

    # -- at the end ------------------------------------------------------------------

    def finish(self) -> pa.Table | None:
        """Close the events and the haul cycle still open at the end of the log; with
        ``payload_calibration`` ``onboard``, fit the factor to the log's cycles.

        Returns the per-second rows still held back with ``cycle_columns`` (to be
        written after those :meth:`process` returned), else None.
        """
        self.events.finish()
        self.cycles.finish()
        if self.options.payload_calibration == "onboard":
            self.cycles.table.calibrate_onboard()
        codes = numbers = rows = None
        if self._states:
            codes, numbers, rows = self.cycles.take_states(rows=True)
        self._tallies.call(self.fatigue.take, codes, rows, final=True)
        self._tallies.wait()
        table = self.cycles.table
        for name, values in self.fatigue.cycle_columns().items():
            table.set_column(name, values)
        if self.road is not None:
            self.road.take(codes, contract.CYCLE_STATES, final=True)
            self.road.finish()
        if self._rows.held is None:
            return None
        rest = self._rows.release(codes, numbers)
        if self._rows.held:  # every second kept is in a cycle: cannot happen
            raise RuntimeError("per-second rows left without their haul cycle")
        return rest

    @property
    def restarts(self) -> int:
        """Times the models with memory restarted after a gap longer than ``--max-gap``."""
        return max(self._restart_flags - 1, 0)

    @property
    def standing_seconds(self) -> int:
        return self.ground.standing_seconds

    def event_table(self) -> pa.Table:
        """Bottoming-out events, the events file's rows, by start time then position."""
        return self.events.table(self.time_kind)

    def position_summary(self) -> dict:
        """Per-position extremes (with when they happened) and bottoming counts."""
        return self._stats.summary(self.time_kind)

    def parameters(self) -> contract.Parameters:
        """What the analysis used, so any output can be traced back to how it was made."""
        return _parameters(self)


class PositionStats:
    """Each position's extremes (:class:`~haulcli.pipeline.summary.Extremes`) and its
    bottoming-out events (:class:`~haulcli.pipeline.events.EventTracker`) over the log.

    Parameters
    ----------
    truck : Truck
        The truck the figures are computed with (its full-extension strokes).
    oilsand, bands : bool
        Whether the oil-sand quantities (and their bands) are kept.
    """

    def __init__(self, truck: Truck, oilsand: bool, bands: bool):
        self.truck = truck
        self.extremes = {p: Extremes(oilsand, bands) for p in POSITIONS}
        self.events = EventTracker()

    def update(self, position, values, valid, seconds, chunk) -> None:
        """One position's values of a chunk: its extremes and bottoming events."""
        bottoming = np.asarray(values["bottoming_out"]) & valid
        limit = self.truck.strut(position).full_extension_stroke_m
        topping = None
        if limit is not None:
            topping = suspension.topping_out(values["stroke_m"], limit) & valid
        self.extremes[position].update(values, valid, seconds, bottoming, topping)
        flags = bottoming[valid]
        if not flags.any():  # no event in the chunk: only an open one may close
            self.events.update(position, flags, seconds[valid], None, None, {})
            return
        self.events.update(
            position,
            flags,
            seconds[valid],
            values["stroke_m"][valid],
            values["pressure_kpa"][valid],
            {name: channel[valid] for name, channel in chunk.optional.items()},
        )

    def summary(self, time_kind: str) -> dict:
        """Per-position extremes (with when they happened) and bottoming counts."""
        return {
            p: self.extremes[p].summary(
                time_kind,
                self.events.count(p),
                self.truck.strut(p).full_extension_stroke_m is not None,
            )
            for p in POSITIONS
        }


def _parameters(analysis: Analysis) -> contract.Parameters:
    """What ``analysis`` used (:meth:`Analysis.parameters`): its profile's name and
    hash, its options, the ground profile, the reference pressures, the road's grid."""
    o, t = analysis.options, analysis.profile
    out: contract.Parameters = {
        "haulcli_version": __version__,
        "truck": t.name,
        "truck_source": t.source,
        "truck_hash": contract.values_hash(t),
        "ground": o.ground,
        "ground_profile": analysis.ground_profile.name if analysis.oilsand else None,
        "ground_profile_hash": (
            contract.values_hash(analysis.ground_profile) if analysis.oilsand else None
        ),
        "bands": bool(o.bands and analysis.oilsand),
        "ground_mode": o.ground_mode,
        "pass": o.passes,
        "max_gap_s": o.max_gap,
        "bottoming_threshold_m": t.bottoming_threshold_m,
        "damping_frequency_hz": t.damping_frequency_hz,
        "standing_speed_kmh": STANDING_SPEED if analysis.oilsand else None,
        "target_payload_t": analysis.cycles.target_t,
        "balance": o.balance,
        "cycle_columns": o.cycle_columns,
        "reference": o.reference,
        "reference_pressure_kpa": {
            p: analysis.truck.strut(p).reference_pressure_kpa for p in POSITIONS
        },
        "road": o.road,
        "segment_m": o.segment_m,
        "location": analysis.location,
        "crs": analysis.locator.crs if analysis.locator is not None else o.crs,
    }
    return out


class RoadFeed:
    """A log's seconds on the road: placed on the grid by their positions (a located
    log's :class:`~haulcli.pipeline.road.Locator`) and, with positions or
    ``options.road``, handed to the road tally (:class:`~haulcli.pipeline.road.RoadTally`).

    Parameters
    ----------
    options : Options
        The analysis's options (segment, gap, grid, road).
    location : str or None
        The log's positions: ``geo``, ``grid``, or None.
    oilsand : bool
        Whether rut depth and permanent ground strain are tallied.
    time_kind : str
        ``timestamp`` or ``seconds``.
    curve : SNCurve
        The truck's S-N curve, for each pass's damage.
    """

    def __init__(self, options, location: str | None, oilsand: bool, time_kind: str, curve):
        self.location, self.oilsand = location, oilsand
        self.locator = None
        if location is not None:
            self.locator = Locator(location, options.crs, options.segment_m, options.max_gap)
        self.road = None
        if location is not None or options.road:
            self.road = RoadTally(
                location is not None,
                options.segment_m,
                options.max_gap,
                oilsand,
                time_kind == "timestamp",
                curve,
            )

    def place(self, chunk, kept):
        """The chunk's seconds on the grid."""
        from haulcli.io.columns import POSITION_CHANNELS

        assert self.locator is not None and self.location is not None  # a located log's
        a, b = (chunk.optional.get(c) for c in POSITION_CHANNELS[self.location])
        if a is None or b is None:  # a long export's chunk without the field yet
            a = b = np.full(len(chunk), np.nan)
        return self.locator.place(chunk.seconds, a, b, kept)

    def add(self, chunk, kept, screened, per_position, placed, forces, speed) -> None:
        """Hand the kept seconds' road inputs to the road tally (``forces`` the chunk's
        strut forces ``(n, 4)``, ``speed`` its ground speed or None, :func:`_speed`)."""

        def stack(name):
            return np.stack([per_position[p][name] for p in POSITIONS], axis=1)[kept]

        valid = np.stack([screened.valid[p] for p in POSITIONS], axis=1)[kept]
        values = {
            "pressure": stack("pressure_kpa"),
            "force": forces[kept],
            "bottoming": np.any(stack("bottoming_out").astype(bool) & valid, axis=1),
            "g_level": _nanmax(stack("g_level")),
            "speed": np.full(int(kept.sum()), np.nan) if speed is None else speed[kept],
        }
        if placed is not None:
            for name in ("ix", "iy", "heading"):
                values[name] = getattr(placed, name)[kept]
        if self.oilsand:
            values["rut_depth_m"] = _nanmax(stack("rut_depth_m"))
            values["ground_strain_permanent"] = _nanmax(stack("ground_strain_permanent"))
        assert self.road is not None  # tallied with a road
        self.road.add(chunk.seconds[kept], values)


def _sampled_forces(chunk, kept, truck: Truck):
    """A log faster than 1 Hz (--resample): the strut forces of its own samples of the
    seconds kept, each plausible one (the screen judged the seconds, not them; NaN
    else), and each sample's place among the kept seconds."""
    from haulcli.io.unit_check import PLAUSIBLE_KPA

    raw = chunk.raw
    take = kept[raw.second]
    place = (np.cumsum(kept) - 1)[raw.second[take]]
    low, high = PLAUSIBLE_KPA
    pressure = np.stack([raw.pressure[p][take] for p in POSITIONS], axis=1)
    plausible = (pressure > 0) & (pressure >= low) & (pressure <= high)
    return truck.forces(np.where(plausible, pressure, np.nan)), place


def _computed_with(truck: Truck, options: Options, reference_kpa: dict | None) -> Truck:
    """The truck every per-second figure is computed with: the profile, with the log's
    own reference pressures under ``reference='log'``."""
    if options.reference == "log":
        if reference_kpa is None:
            raise UsageError(
                "reference='log': the log's own reference pressures are learned before "
                "the analysis (haulcli.pipeline.reference.LogReference)",
                field="reference",
            )
        return with_reference(truck, reference_kpa)
    if reference_kpa is not None:
        raise ValueError("reference pressures are for Options(reference='log')")
    return truck


def planned_parameters(truck: Truck, options: Options) -> dict:
    """The parameters (:meth:`Analysis.parameters`) of every log analyzed with ``options``
    but those learned from each log's own data (:data:`PER_LOG_PARAMETERS`): what a batch
    holds each log's summary against."""
    planned = dataclasses.replace(options, reference="profile")
    made = dict(Analysis(truck, planned, "timestamp", has_speed=True).parameters())
    made["reference"] = options.reference
    return {k: v for k, v in made.items() if k not in PER_LOG_PARAMETERS}


#: Parameters that differ from log to log analyzed with the same options: learned from
#: the log's data (so its content hash stands for them).
PER_LOG_PARAMETERS = ("reference_pressure_kpa", "location", "crs")


def _speed(chunk, placed) -> np.ndarray | None:
    """A chunk's ground speed: its speed channel, else the speed its positions give
    (:class:`~haulcli.pipeline.road.Placed`), else None. [km/h]"""
    speed = chunk.optional.get("speed")
    if speed is None and placed is not None:
        speed = placed.speed_kmh
    return None if speed is None else np.asarray(speed, dtype=float)


def _nanmax(values: np.ndarray) -> np.ndarray:
    """Each row's largest value, NaN where the row has none (without a warning)."""
    with np.errstate(invalid="ignore"):
        filled = np.where(np.isnan(values), -np.inf, values).max(axis=1, initial=-np.inf)
    return np.where(np.isfinite(filled), filled, np.nan)
