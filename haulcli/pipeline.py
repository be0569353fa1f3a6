"""One pipeline from a log to the per-second contract table, bottoming events and summary.

Data flows one way: a reader yields canonical chunks, the screen checks them, and
:class:`Analysis` turns each chunk into rows of the per-second table (long layout: one
row per second per position, ordered by time then LF, RF, LR, RR), carrying across
chunks what has memory: the Burgers state of a standing tire, the current stop, open
bottoming events and the summary's extremes. Nothing here reads or writes files.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa

from haulcli import __version__
from haulcli.cycles import CycleStats
from haulcli.errors import UsageError
from haulcli.io.readers import TIME_TYPE, Chunk
from haulcli.io.validation import Screened
from haulcli.models import oilsand, suspension, tire
from haulcli.profiles import POSITIONS, Truck

#: The per-second contract (FORMATS.md): rigid-ground columns, in order.
RIGID_COLUMNS = (
    "pressure_kpa",
    "strut_force_kn",
    "stroke_m",
    "strut_travel_m",
    "suspension_strain",
    "bottoming_out",
    "tire_force_kn",
    "g_level",
    "tire_deflection_m",
    "footprint_m2",
    "tire_strain",
    "spring_stiffness_kn_per_m",
    "damping_ratio",
    "damping_kn_s_per_m",
)
#: Columns added on oil sand, before ``total_strain``.
OILSAND_COLUMNS = (
    "sinkage_m",
    "tire_deflection_oilsand_m",
    "contact_area_m2",
    "ground_stress_kpa",
    "ground_strain_elastic",
    "ground_strain_delayed",
    "ground_strain_permanent",
    "ground_strain_total",
    "rut_depth_m",
)
#: Below this ground speed a second is standing (the same patch loaded again). [km/h]
STANDING_SPEED = 0.5
#: Consecutive bottoming seconds belong to one event while no more than this apart. [s]
EVENT_STEP = 1.5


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
    """

    ground: str = "rigid"
    ground_mode: str | None = None
    passes: int = 1
    max_gap: float = 5.0

    def __post_init__(self):
        if self.ground not in ("rigid", "oilsand"):
            raise UsageError(f"--ground {self.ground!r}: expected rigid or oilsand")
        if self.ground_mode not in (None, "standing", "moving"):
            raise UsageError(f"--ground-mode {self.ground_mode!r}: expected standing or moving")
        if self.passes < 1:
            raise UsageError(f"--pass {self.passes}: the first pass over fresh ground is 1")
        if not self.max_gap > 0:
            raise UsageError(f"--max-gap {self.max_gap}: must be > 0 seconds")


def columns(ground: str) -> list[str]:
    """The per-second table's columns for a ground, in contract order."""
    extra = OILSAND_COLUMNS if ground == "oilsand" else ()
    return ["time", "position", *RIGID_COLUMNS, *extra, "total_strain"]


def schema(ground: str, time_type: pa.DataType) -> pa.Schema:
    """The per-second table's Arrow schema."""
    types = {"time": time_type, "position": pa.string(), "bottoming_out": pa.bool_()}
    return pa.schema([(c, types.get(c, pa.float64())) for c in columns(ground)])


def rigid_ground(pressure, strut, truck: Truck) -> dict:
    """Every rigid-ground quantity of one position for an array of pressures [kPa].

    Thesis [3.1]–[3.10], [5.9]–[5.24]; see :mod:`haulcli.models`.
    """
    t = truck.tire
    force = suspension.strut_force(pressure, strut.cylinder_area_m2)
    stroke = suspension.available_stroke(
        pressure, strut.reference_pressure_kpa, strut.reference_stroke_m, strut.gamma
    )
    travel = suspension.strut_travel(stroke, strut.reference_stroke_m)
    stiffness = suspension.secant_stiffness(force, travel)
    mass = suspension.sprung_mass(force)
    ratio = suspension.damping_ratio(
        suspension.natural_frequency(stiffness, mass), truck.damping_frequency_hz
    )
    tire_force = tire.tire_force(force, strut.tires)
    deflection = tire.deflection(tire_force, t.radial_stiffness)
    return {
        "pressure_kpa": pressure,
        "strut_force_kn": force,
        "stroke_m": stroke,
        "strut_travel_m": travel,
        "suspension_strain": suspension.suspension_strain(stroke, strut.reference_stroke_m),
        "bottoming_out": suspension.bottoming_out(stroke, truck.bottoming_threshold_m),
        "tire_force_kn": tire_force,
        "g_level": tire.g_level(tire_force, t.rated_load_kn),
        "tire_deflection_m": deflection,
        "footprint_m2": tire.footprint_area(deflection, t.diameter_m),
        "tire_strain": tire.tire_strain(deflection, t.diameter_m),
        "spring_stiffness_kn_per_m": stiffness,
        "damping_ratio": ratio,
        "damping_kn_s_per_m": suspension.damping_coefficient(ratio, mass, stiffness),
    }


def oilsand_ground(tire_force, cycle, truck: Truck) -> dict:
    """Sinkage, deflection on sand, contact area and ground stress, thesis [4.1]–[4.12]."""
    t = truck.tire
    c = oilsand.oilsand_constant(cycle)
    sink = oilsand.sinkage(tire_force, t.modulus, t.diameter_m, c)
    deflection = oilsand.tire_deflection_on_sand(tire_force, sink, t.modulus, c)
    area = oilsand.contact_area(sink, deflection, t.diameter_m, c)
    return {
        "sinkage_m": sink,
        "tire_deflection_oilsand_m": deflection,
        "contact_area_m2": area,
        "ground_stress_kpa": oilsand.ground_stress(tire_force, area),
    }


@dataclass
class _Stand:
    """Burgers memory of one position's standing tire, carried across chunks."""

    stop: int = -1
    delayed: float = 0.0
    permanent: float = 0.0
    last_seconds: float = np.nan


@dataclass
class _Event:
    position: str
    start: float
    end: float
    samples: int
    min_stroke: float
    peak_pressure: float
    context: dict = field(default_factory=dict)
    """The log's optional channels (cycle, payload t, speed km/h) at the first second."""


@dataclass
class _Extremes:
    """Per-position extremes and counts for the summary."""

    samples: int = 0
    values: dict = field(default_factory=dict)
    at: dict = field(default_factory=dict)
    bottoming_seconds: int = 0
    topping_seconds: int = 0

    def update(self, name: str, values: np.ndarray, seconds: np.ndarray, largest: bool):
        finite = np.isfinite(values)
        if not finite.any():
            return
        pick = np.nanargmax if largest else np.nanargmin
        i = int(pick(np.where(finite, values, np.nan)))
        old = self.values.get(name)
        if old is None or (values[i] > old if largest else values[i] < old):
            self.values[name], self.at[name] = float(values[i]), float(seconds[i])


#: Summary extremes: (name in summary, per-second column, largest?).
_EXTREMES = (
    ("min_stroke_m", "stroke_m", False),
    ("max_pressure_kpa", "pressure_kpa", True),
    ("max_g_level", "g_level", True),
    ("max_suspension_strain", "suspension_strain", True),
    ("max_tire_strain", "tire_strain", True),
    ("max_total_strain", "total_strain", True),
)
_OILSAND_EXTREMES = (
    ("max_sinkage_m", "sinkage_m", True),
    ("max_ground_stress_kpa", "ground_stress_kpa", True),
    ("max_ground_strain_permanent", "ground_strain_permanent", True),
    ("max_rut_depth_m", "rut_depth_m", True),
)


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
    """

    def __init__(self, truck: Truck, options: Options, time_kind: str, has_speed: bool):
        self.truck, self.options = truck, options
        self.time_kind = time_kind
        self.oilsand = options.ground == "oilsand"
        if self.oilsand and not has_speed and options.ground_mode is None:
            raise UsageError(
                "the log has no ground-speed channel, so standing and moving seconds cannot "
                "be told apart: pass --ground-mode standing or --ground-mode moving"
            )
        self.has_speed = has_speed
        self.schema = schema(
            options.ground, TIME_TYPE if time_kind == "timestamp" else pa.float64()
        )
        self.columns = columns(options.ground)
        self.extremes = {p: _Extremes() for p in POSITIONS}
        self.events: list[_Event] = []
        self.cycles = CycleStats()
        self._open: dict[str, _Event | None] = dict.fromkeys(POSITIONS)
        self._stand = {p: _Stand() for p in POSITIONS}
        self._standing_before = False
        self._stop_start = np.nan
        self._stops = 0
        self.standing_seconds = 0
        self.restarts = 0
        self.first_seconds = np.nan
        self.last_seconds = np.nan

    # -- per chunk ---------------------------------------------------------------

    def process(self, chunk: Chunk, screened: Screened) -> pa.Table:
        """The per-second rows of one chunk (only valid samples), in contract order."""
        n = len(chunk)
        seconds = chunk.seconds
        kept = screened.keep
        if kept.any():
            first = seconds[kept][0]
            self.first_seconds = first if np.isnan(self.first_seconds) else self.first_seconds
            self.last_seconds = seconds[kept][-1]
        self.restarts += int(screened.restart.sum())
        per_position = {}
        standing = self._standing(chunk, screened) if self.oilsand else None
        for position in POSITIONS:
            valid = screened.valid[position]
            pressure = np.where(valid, chunk.pressure[position], np.nan)
            strut = self.truck.strut(position)
            values = rigid_ground(pressure, strut, self.truck)
            composite = values["suspension_strain"] + values["tire_strain"]
            if self.oilsand:
                values.update(
                    self._ground(position, values["tire_force_kn"], valid, seconds, standing)
                )
                composite = (
                    values["suspension_strain"]
                    + values["tire_deflection_oilsand_m"] / self.truck.tire.diameter_m
                    + values["ground_strain_total"]
                )
            values["total_strain"] = composite
            per_position[position] = values
            self._summarise(position, values, valid, seconds, chunk)
        self.cycles.update(chunk, kept, per_position, screened.valid)
        return self._table(chunk, screened, per_position, n)

    def _table(self, chunk, screened, per_position, n) -> pa.Table:
        valid = np.stack([screened.valid[p] for p in POSITIONS], axis=1).ravel()
        rows = np.repeat(np.arange(n), len(POSITIONS))[valid]
        arrays = [chunk.time.take(pa.array(rows)), pa.array(np.tile(np.array(POSITIONS), n)[valid])]
        for name in self.columns[2:]:
            stacked = np.stack([per_position[p][name] for p in POSITIONS], axis=1).ravel()[valid]
            arrays.append(pa.array(stacked))
        return pa.Table.from_arrays(arrays, schema=self.schema)

    # -- oil sand ----------------------------------------------------------------

    def _standing(self, chunk: Chunk, screened: Screened) -> dict:
        """Which rows stand still, which stop they belong to, and the loading cycle n."""
        n = len(chunk)
        if self.has_speed:
            speed = chunk.optional["speed"]
            fallback = self.options.ground_mode == "standing"
            standing = np.where(np.isnan(speed), fallback, speed < STANDING_SPEED)
        else:
            standing = np.full(n, self.options.ground_mode == "standing")
        standing &= screened.keep
        kept = np.flatnonzero(screened.keep)
        before = (
            np.r_[self._standing_before, standing[kept][:-1]] if kept.size else np.array([], bool)
        )
        starts = np.zeros(n, bool)
        starts[kept] = standing[kept] & (~before | screened.restart[kept])
        stop = self._stops + np.cumsum(starts)
        start_seconds = np.where(starts, chunk.seconds, np.nan)
        start_seconds = _ffill(start_seconds, self._stop_start)
        if kept.size:
            self._standing_before = bool(standing[kept][-1])
        self._stops = int(stop[-1]) if n else self._stops
        self._stop_start = float(start_seconds[-1]) if n else self._stop_start
        cycle = np.where(standing, chunk.seconds - start_seconds + 1.0, float(self.options.passes))
        self.standing_seconds += int(standing.sum())
        return {"standing": standing, "stop": stop, "start": start_seconds, "cycle": cycle}

    def _ground(self, position, tire_force, valid, seconds, standing) -> dict:
        values = oilsand_ground(tire_force, standing["cycle"], self.truck)
        stress = values["ground_stress_kpa"]
        # Moving: each second meets fresh ground for one second (thesis §6.3.2).
        strain = oilsand.burgers_creep(stress, 1.0)
        elastic, delayed, permanent = (np.array(s, dtype=float) for s in strain)
        rows = np.flatnonzero(standing["standing"] & valid)
        if rows.size:
            self._stand_recursion(position, rows, seconds, stress, standing, delayed, permanent)
        values.update(
            {
                "ground_strain_elastic": elastic,
                "ground_strain_delayed": delayed,
                "ground_strain_permanent": permanent,
                "ground_strain_total": elastic + delayed + permanent,
                "rut_depth_m": permanent * oilsand.depth_of_influence(values["contact_area_m2"]),
            }
        )
        return values

    def _stand_recursion(self, position, rows, seconds, stress, standing, delayed, permanent):
        """Burgers recursion over each stop's samples; one call per stop, none per sample."""
        state = self._stand[position]
        stops = standing["stop"][rows]
        for segment in np.split(rows, np.flatnonzero(np.diff(stops)) + 1):
            stop = int(standing["stop"][segment[0]])
            if stop != state.stop:
                state = _Stand(stop=stop, last_seconds=standing["start"][segment[0]] - 1.0)
            times = seconds[segment]
            steps = np.diff(np.r_[state.last_seconds, times])
            strain = oilsand.burgers_strain(stress[segment], steps, state.delayed, state.permanent)
            delayed[segment], permanent[segment] = strain.delayed, strain.permanent
            state = _Stand(
                stop, float(strain.delayed[-1]), float(strain.permanent[-1]), float(times[-1])
            )
        self._stand[position] = state

    # -- summary and events --------------------------------------------------------

    def _summarise(self, position, values, valid, seconds, chunk):
        ext = self.extremes[position]
        ext.samples += int(valid.sum())
        table = _EXTREMES + (_OILSAND_EXTREMES if self.oilsand else ())
        for name, column, largest in table:
            ext.update(name, np.asarray(values[column], dtype=float), seconds, largest)
        bottoming = np.asarray(values["bottoming_out"]) & valid
        ext.bottoming_seconds += int(bottoming.sum())
        limit = self.truck.strut(position).full_extension_stroke_m
        if limit is not None:
            ext.topping_seconds += int(
                (suspension.topping_out(values["stroke_m"], limit) & valid).sum()
            )
        self._events(
            position,
            bottoming[valid],
            seconds[valid],
            values["stroke_m"][valid],
            values["pressure_kpa"][valid],
            {name: channel[valid] for name, channel in chunk.optional.items()},
        )

    def _events(self, position, bottoming, seconds, stroke, pressure, channels):
        """Runs of consecutive bottoming seconds, continued across chunks."""
        open_event = self._open[position]
        if not bottoming.size:
            return
        step = np.diff(seconds)
        follows = np.r_[False, bottoming[:-1] & bottoming[1:] & (step <= EVENT_STEP)]
        starts = np.flatnonzero(bottoming & ~follows)
        ends = np.flatnonzero(bottoming & ~np.r_[follows[1:], False])
        continues = (
            open_event is not None and bottoming[0] and seconds[0] - open_event.end <= EVENT_STEP
        )
        if open_event is not None and not continues:
            self.events.append(open_event)
            open_event = None
        for first, last in zip(starts, ends, strict=True):
            part = slice(first, last + 1)
            event = _Event(
                position,
                float(seconds[first]),
                float(seconds[last]),
                int(last - first + 1),
                float(np.min(stroke[part])),
                float(np.max(pressure[part])),
                {name: float(channel[first]) for name, channel in channels.items()},
            )
            if first == 0 and open_event is not None:
                event = _Event(
                    position,
                    open_event.start,
                    event.end,
                    open_event.samples + event.samples,
                    min(open_event.min_stroke, event.min_stroke),
                    max(open_event.peak_pressure, event.peak_pressure),
                    open_event.context,
                )
                open_event = None
            if last == len(bottoming) - 1:
                open_event = event
            else:
                self.events.append(event)
        self._open[position] = open_event

    def finish(self) -> None:
        """Close the events still open at the end of the log."""
        for position in POSITIONS:
            if self._open[position] is not None:
                self.events.append(self._open[position])
                self._open[position] = None
        order = {p: i for i, p in enumerate(POSITIONS)}
        self.events.sort(key=lambda e: (e.start, order[e.position]))

    def format_time(self, seconds: float):
        """A time for the events and summary: ISO 8601 UTC, or seconds as read."""
        if seconds != seconds:
            return None
        if self.time_kind == "timestamp":
            return (
                np.datetime64(int(round(seconds * 1000)), "ms")
                .astype(str)[:23]
                .rstrip("0")
                .rstrip(".")
                + "Z"
            )
        return float(seconds)

    def event_rows(self) -> list[dict]:
        """Bottoming-out events as rows (start, end, duration, minimum stroke, peak pressure)."""
        return [
            {
                "position": e.position,
                "start": self.format_time(e.start),
                "end": self.format_time(e.end),
                "duration_s": e.end - e.start + 1.0,
                "seconds": e.samples,
                "min_stroke_m": e.min_stroke,
                "peak_pressure_kpa": e.peak_pressure,
                "cycle": _whole(e.context.get("cycle")),
                "payload_t": _finite(e.context.get("payload")),
                "speed_kmh": _finite(e.context.get("speed")),
            }
            for e in self.events
        ]

    def position_summary(self) -> dict:
        """Per-position extremes (with when they happened) and bottoming counts."""
        out = {}
        for position in POSITIONS:
            ext = self.extremes[position]
            entry = {"samples": ext.samples}
            table = _EXTREMES + (_OILSAND_EXTREMES if self.oilsand else ())
            for name, _, _ in table:
                entry[name] = ext.values.get(name)
                entry[f"{name}_at"] = self.format_time(ext.at.get(name, np.nan))
            entry["bottoming_events"] = sum(e.position == position for e in self.events)
            entry["bottoming_seconds"] = ext.bottoming_seconds
            if self.truck.strut(position).full_extension_stroke_m is not None:
                entry["topping_out_seconds"] = ext.topping_seconds
            out[position] = entry
        return out

    def parameters(self) -> dict:
        """What the analysis used, so any output can be traced back to how it was made."""
        o, t = self.options, self.truck
        return {
            "haulcli_version": __version__,
            "truck": t.name,
            "truck_source": t.source,
            "ground": o.ground,
            "ground_mode": o.ground_mode,
            "pass": o.passes,
            "max_gap_s": o.max_gap,
            "bottoming_threshold_m": t.bottoming_threshold_m,
            "damping_frequency_hz": t.damping_frequency_hz,
            "standing_speed_kmh": STANDING_SPEED if o.ground == "oilsand" else None,
        }


def _finite(value):
    return None if value is None or value != value else value


def _whole(value):
    value = _finite(value)
    return None if value is None else int(value)


def _ffill(values: np.ndarray, initial: float) -> np.ndarray:
    """Forward-fill NaNs, starting from ``initial``."""
    filled = np.r_[initial, values]
    index = np.where(np.isnan(filled), 0, np.arange(filled.size))
    np.maximum.accumulate(index, out=index)
    return filled[index][1:]
