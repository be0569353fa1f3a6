"""Where on the road: each second placed on a metric grid and binned to a road segment,
and what each segment did to the truck, pass by pass.

Placing (:class:`Locator`). Latitude and longitude are projected with pyproj to a
metric grid: the ``--crs`` given, else the UTM zone of the log's first fix (so every log
of one mine shares the grid, and a cell is a place whichever truck crosses it). Local
coordinates (``x``/``y`` columns) are taken as metres on the grid ``--crs`` names, or on
a local grid of their own without one (then nothing can be drawn on a map of the earth).
A second without a position is unplaced: counted, never placed by interpolation.

Segments. A second's segment is the grid cell of ``segment_m`` metres holding it
(``ix:iy``, the cell ``[ix s, (ix+1) s) × [iy s, (iy+1) s)``), kept apart by the
direction of travel (N, E, S, W: the quadrant of the heading) and by the leg (loaded or
empty, from the haul cycle's state). Without any position, the road is one-dimensional:
the distance travelled since the cycle's loading (ground speed integrated), in bins of
``segment_m`` with the legs apart.

The figures (:class:`RoadTally`), over the seconds on the road: the haul-cycle states
``travel_loaded`` and ``travel_empty``, and the stops between two seconds of travel on
one leg (a truck bogged, or waiting at a crossing). The loading face and the dump, and
the queues before them, are not road:

- a *pass* is a run of seconds of one truck in one segment (a new one where the segment,
  the leg or the day changes, or after a gap longer than ``max_gap``) holding at least
  one moving second (``MOVING_KMH``);
- the roughness index, :func:`roughness`, over the moving seconds but the jolts
  (:data:`JOLT_INDEX`), which are counted apart;
- bottoming seconds, peak |rack| and |pitch| and the largest g-level, over the moving
  seconds;
- on oil sand, each pass's deepest rut and largest permanent ground strain, summed over
  the passes: the permanent part of the Burgers strain accumulates pass after pass
  (each pass meets the ground the last one left).

Everything is vectorised over the seconds of a chunk; the passes straddling chunks are
joined at the end, so the figures do not depend on the chunk size.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from haulcli.contract import DEFAULT_MAX_GAP
from haulcli.pipeline.fatigue import PassDamage
from haulcli.profiles import POSITIONS

if TYPE_CHECKING:  # pyproj loads with the first geographic position
    from pyproj import Transformer

#: Default edge of a road segment's grid cell: about a truck and a half long, so a
#: pothole is one segment and a ramp or a bend a few. [m]
SEGMENT_M = 25.0
#: Seconds at or above this ground speed are moving: counted for roughness. [km/h]
MOVING_KMH = 5.0
#: The ground speed the roughness index is normalised to. [km/h]
SPEED_REF_KMH = 20.0
#: A second whose roughness index (:func:`roughness`) reaches this is a jolt: a discrete
#: defect (a pothole, a rock, spillage) rather than the road's spread unevenness. Jolts
#: are counted apart and left out of the segment's roughness, so one pothole does not
#: make its segment read as a rough road (and a rough road is not taken for potholes).
#: About six times the sample road's median second at 1 Hz, three times its worst
#: rough-stretch seconds.
JOLT_INDEX = 0.3
#: Direction-of-travel quadrants, by heading from north: N [315°, 45°), E, S, W.
HEADINGS = ("N", "E", "S", "W")
#: Legs of a haul cycle, by code.
LEGS = ("empty", "loaded")
#: States of the loaded leg.
LOADED_STATES = ("loading", "travel_loaded", "stopped_loaded", "dumping")
#: Below this displacement a second (over the window) the heading is the last one. [m]
_STILL_M = 0.5
#: Fixes over which speed and heading are taken (the displacement from the fix this
#: many places before).
_LAG = 5
#: The position kinds a log may carry: degrees, or metres on a grid.
LOCATION_KINDS = ("geo", "grid")


def roughness(pressure: np.ndarray, previous: np.ndarray, speed_kmh: np.ndarray) -> np.ndarray:
    """The road roughness index of each second: the struts' relative pressure change
    over the second, root-mean-square over the struts, normalised to the speed.

    ``r = sqrt(mean_P((ΔP / P̄)²)) / sqrt(v / v_ref)``, ``ΔP`` the change of a strut's
    pressure since the second before, ``P̄`` the mean of the two (so the index does not
    grow with the load the truck carries: the gas spring's dynamic pressure scales with
    its static one), ``v_ref`` :data:`SPEED_REF_KMH`. The speed term follows from a road
    whose displacement spectrum falls as the wavenumber squared (ISO 8608's waviness 2):
    the vertical velocity it puts into the wheel has a flat spectrum whose level grows
    in proportion to the speed, so the response's root-mean-square grows as its square
    root. Dimensionless: 0 on a perfectly smooth road; about 0.02–0.05 on the sample's
    graded road at 1 Hz.

    Parameters
    ----------
    pressure, previous : ndarray
        Strut pressures of the second and of the second before, shape ``(n, 4)``
        (NaN where a strut has no sample). [kPa]
    speed_kmh : ndarray
        Ground speed of the second. [km/h]

    Returns
    -------
    ndarray
        The index, NaN where no strut has both samples or the speed is not positive.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        change = 2.0 * (pressure - previous) / (pressure + previous)
        both = np.isfinite(change)
        square = np.where(both, change, 0.0) ** 2
        mean = square.sum(axis=1) / both.sum(axis=1)
        speed = np.asarray(speed_kmh, dtype=float)
        index = np.sqrt(mean / (speed / SPEED_REF_KMH))
        return np.where(speed > 0, index, np.nan)


def utm_crs(lat: float, lon: float) -> str:
    """The UTM zone (WGS 84) holding a point, as ``EPSG:326zz`` or ``EPSG:327zz``."""
    from pyproj.aoi import AreaOfInterest
    from pyproj.database import query_utm_crs_info

    found = query_utm_crs_info(
        datum_name="WGS 84", area_of_interest=AreaOfInterest(lon, lat, lon, lat)
    )
    return f"{found[0].auth_name}:{found[0].code}"


def check_crs(crs: str | None) -> str | None:
    """A ``--crs`` checked: a projected CRS in metres pyproj knows (``EPSG:32612``).

    Raises
    ------
    ValueError
        With the reason, for an unknown, geographic or non-metric CRS.
    """
    if crs is None:
        return None
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        parsed = CRS.from_user_input(crs)
    except CRSError:
        raise ValueError(f"{crs!r} is not a coordinate reference system pyproj knows") from None
    if not parsed.is_projected:
        raise ValueError(f"{crs!r} is not projected: give a metric grid such as a UTM zone")
    unit = parsed.axis_info[0].unit_name if parsed.axis_info else ""
    if unit not in ("metre", "meter"):
        raise ValueError(f"{crs!r} is in {unit or 'unknown units'}, not metres")
    return crs


@dataclass
class Placed:
    """A chunk's seconds on the grid (NaN and -1 where unplaced)."""

    x: np.ndarray
    y: np.ndarray
    ix: np.ndarray
    iy: np.ndarray
    heading: np.ndarray
    """Quadrant code of :data:`HEADINGS`, -1 where not known yet."""
    speed_kmh: np.ndarray
    """Ground speed from the positions: the distance to the second before over the time."""

    @property
    def placed(self) -> np.ndarray:
        return self.ix != _UNPLACED


_UNPLACED = np.iinfo(np.int64).min


class Locator:
    """Each second's grid position, segment cell and heading, chunk by chunk.

    Parameters
    ----------
    kind : str
        ``geo`` (latitude and longitude in degrees) or ``grid`` (x and y in metres).
    crs : str or None
        The metric grid: geo positions are projected to it (None: the UTM zone of the
        first fix); grid positions are on it (None: a local grid, on no map).
    segment_m : float
        Edge of a segment's cell. [m]
    max_gap : float
        Over a longer step the heading and the speed start again. [s]
    """

    def __init__(self, kind: str, crs: str | None = None, segment_m: float = SEGMENT_M,
                 max_gap: float = DEFAULT_MAX_GAP):  # fmt: skip
        if kind not in LOCATION_KINDS:
            raise ValueError(f"location kind {kind!r}: expected geo or grid")
        self.kind, self.crs, self.segment_m, self.max_gap = kind, check_crs(crs), segment_m, max_gap
        self._transformer: Transformer | None = None
        # x, y and seconds of the last LAG placed seconds
        self._last = (np.empty(0), np.empty(0), np.empty(0))
        self._heading = -1
        self.unplaced = 0

    @property
    def mapped(self) -> bool:
        """Whether the grid is a known CRS, so segments can be drawn on the earth."""
        return self.crs is not None

    def _project(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.kind == "grid":
            return np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        lat, lon = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if self._transformer is None:
            fix = np.flatnonzero(np.isfinite(lat) & np.isfinite(lon))
            if not len(fix):
                return np.full(len(lat), np.nan), np.full(len(lat), np.nan)
            from pyproj import Transformer

            if self.crs is None:
                self.crs = utm_crs(float(lat[fix[0]]), float(lon[fix[0]]))
            self._transformer = Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        x, y = self._transformer.transform(lon, lat)
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)

    def place(self, seconds: np.ndarray, a: np.ndarray, b: np.ndarray, kept: np.ndarray) -> Placed:
        """Place a chunk's seconds; ``a, b`` are latitude and longitude (geo) or x and y
        (grid), ``kept`` the seconds the screen keeps (the others are unplaced)."""
        x, y = self._project(a, b)
        ok = kept & np.isfinite(x) & np.isfinite(y)
        self.unplaced += int(np.count_nonzero(kept & ~ok))
        x, y = np.where(ok, x, np.nan), np.where(ok, y, np.nan)
        s = self.segment_m
        with np.errstate(invalid="ignore"):
            ix = np.where(ok, np.floor(x / s), 0).astype(np.int64)
            iy = np.where(ok, np.floor(y / s), 0).astype(np.int64)
        ix[~ok], iy[~ok] = _UNPLACED, _UNPLACED
        # Each placed second against the placed fix LAG fixes before it (across chunks):
        # over several seconds the GPS noise (a metre or two a fix) is small against the
        # distance driven, where from one second to the next it is a few km/h.
        at = np.flatnonzero(ok)
        heading = np.full(len(x), -1, np.int8)
        speed = np.full(len(x), np.nan)
        if len(at):
            kx, ky, kt = self._last
            cx, cy, ct = np.r_[kx, x[at]], np.r_[ky, y[at]], np.r_[kt, seconds[at]]
            lag = len(kx)
            here = lag + np.arange(len(at))  # each placed second among the fixes
            back = np.maximum(here - _LAG, 0)
            have = here - _LAG >= 0
            dx, dy, dt = cx[here] - cx[back], cy[here] - cy[back], ct[here] - ct[back]
            step = np.hypot(dx, dy)
            # Fixes apart by a gap longer than max_gap are of different runs: no speed
            # or heading across one.
            run = np.cumsum(np.r_[0, np.diff(ct) > self.max_gap])
            fresh = have & (run[here] == run[back]) & (dt > 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                speed[at] = np.where(fresh, step / dt * 3.6, np.nan)
            bearing = np.degrees(np.arctan2(dx, dy)) % 360.0
            moved = fresh & (step >= _STILL_M * _LAG)
            code = np.where(moved, ((bearing + 45.0) // 90.0) % 4, -1).astype(np.int8)
            restart = run[here] != run[np.maximum(here - 1, 0)]
            code = _ffill_codes(code, self._heading, restart=restart)
            heading[at] = code
            self._heading = int(code[-1])
            self._last = (cx[-_LAG:], cy[-_LAG:], ct[-_LAG:])
        return Placed(x, y, ix, iy, heading, speed)


def _ffill_codes(code: np.ndarray, initial: int, restart: np.ndarray) -> np.ndarray:
    """``-1`` codes take the last known code before them (``initial`` before the first);
    a ``restart`` (after a gap) forgets it."""
    known = code >= 0
    index = np.where(known | restart, np.arange(len(code)), -1)
    np.maximum.accumulate(index, out=index)
    filled = np.where(index >= 0, code[np.maximum(index, 0)], initial)
    return filled.astype(np.int8)


def cell_label(ix, iy) -> np.ndarray:
    """Segment labels ``ix:iy`` of grid cells (arrays of cell indices)."""
    return np.char.add(np.char.add(np.asarray(ix).astype(str), ":"), np.asarray(iy).astype(str))


#: Per-log road table: what identifies a row, the sums and maxima that add over logs
#: and trucks, and the figures derived from them (in that order, as the file has them).
ROAD_KEYS = ("segment", "heading", "leg", "day")
ROAD_SUMS = (
    "passes",
    "seconds",
    "moving_s",
    "speed_sum_kmh",
    "roughness_sq_sum",
    "roughness_n",
    "jolts",
    "bottoming_s",
    "rut_depth_m",
    "ground_strain_permanent",
    "distance_km",
    *PassDamage.COLUMNS,
)
ROAD_MAXIMA = ("peak_rack_kn", "peak_pitch_kn", "max_g_level")


@dataclass
class _Block:
    """The road inputs of one chunk's kept seconds, waiting for their states."""

    seconds: np.ndarray
    count: int
    values: dict


class RoadTally:
    """What each road segment did to the truck, over the log's passes.

    Fed chunk by chunk (:meth:`add`, the kept seconds) and, as the haul cycles close,
    the state of each of those seconds (:meth:`take`); :meth:`finish` joins the passes
    and :meth:`table` gives the rows of ``<stem>.road.parquet``. Each second is placed
    on the road and in its pass here; the finished passes are added up by segment in a
    :class:`SegmentTotals`.

    Parameters
    ----------
    located : bool
        Whether the seconds are placed on a grid (else the road is the distance along
        the cycle, from the speed channel).
    segment_m : float
        Cell edge or distance bin. [m]
    max_gap : float
        A longer step between seconds ends a pass. [s]
    oilsand : bool
        Whether rut depth and permanent ground strain are tallied.
    timestamp : bool
        Whether the seconds are epoch seconds (a ``day`` per UTC date) or relative.
    """

    def __init__(self, located: bool, segment_m: float, max_gap: float, oilsand: bool,
                 timestamp: bool, curve=None):  # fmt: skip
        self.located, self.segment_m, self.max_gap = located, segment_m, max_gap
        self.oilsand, self.timestamp = oilsand, timestamp
        self._damage = PassDamage(curve)  # each pass's fatigue, counted once it is over
        self._blocks: list[_Block] = []
        self._codes = np.empty(0, np.int8)
        self._open: dict | None = None  # the pass the last block ended in, as far as it went
        self._totals = SegmentTotals(self._damage)  # the finished passes added up
        self._pass = 0  # the number of the last pass begun
        self._key: tuple | None = None  # the last second's (ix, iy, leg, day) and its time
        self._previous = np.full(len(POSITIONS), np.nan)  # pressures of the last second
        self._previous_s = np.nan
        self._going = -1  # the last state not a stop, before the block
        self._distance = 0.0  # metres travelled since the log began (1-D road) ...
        self._since = 0.0  # ... and at the cycle's loading
        self.seconds = 0
        self.unplaced = 0

    # -- feeding ---------------------------------------------------------------------

    def add(self, seconds, values: dict) -> None:
        """The kept seconds of a chunk and their inputs: ``pressure`` and ``force``
        ``(n, 4)``, ``bottoming`` ``(n,)``, ``g_level``, ``speed`` (km/h, NaN where
        unknown), with ``located`` ``x``, ``y``, ``ix``, ``iy``, ``heading``; on oil
        sand ``rut_depth_m`` and ``ground_strain_permanent``."""
        if len(seconds):
            self._blocks.append(_Block(np.asarray(seconds, dtype=float), len(seconds), values))

    def take(self, codes: np.ndarray | None, state_names, final: bool = False) -> None:
        """The states of the next seconds added (in order); the blocks now complete are
        tallied. A block ending in a stop waits until the stop's end is known (the stop
        is on the road only between two seconds of travel on one leg); ``final``: the
        log's last states, every block is tallied."""
        if codes is not None and len(codes):
            self._codes = np.concatenate([self._codes, codes]) if len(self._codes) else codes
        index = {name: i for i, name in enumerate(state_names)}
        stopped = [index["stopped_loaded"], index["stopped_empty"]]
        while self._blocks and len(self._codes) >= self._blocks[0].count:
            n = self._blocks[0].count
            ends_stopped = np.isin(self._codes[n - 1], stopped)
            if ends_stopped and not final and np.isin(self._codes[n:], stopped).all():
                break  # the stop goes on past the block: what follows it is not known
            block = self._blocks.pop(0)
            state = self._codes[:n]
            after = _next_going(self._codes, stopped)[:n]
            self._codes = self._codes[n:]
            self._tally(block, state, after, index)

    def _tally(self, block: _Block, state: np.ndarray, after: np.ndarray, codes: dict) -> None:
        """One block's seconds, their states known: each placed on the road and in its
        pass, the passes finished in it added to the totals."""
        seconds, v = block.seconds, block.values
        n = len(seconds)
        if not n:
            return
        self.seconds += n
        on_road, leg = self._on_road(state, after, codes)
        speed = np.asarray(v["speed"], dtype=float)
        step = np.diff(np.r_[self._previous_s, seconds])
        fresh = np.isfinite(step) & (step > 0) & (step <= self.max_gap)
        ix, iy, heading, placed = self._place(v, state, codes, speed, step, fresh)
        day = (
            np.floor(seconds / 86400.0).astype(np.int64)
            if self.timestamp
            else np.zeros(n, np.int64)
        )
        pressure = np.asarray(v["pressure"], dtype=float)
        previous = np.vstack([self._previous[None, :], pressure[:-1]])
        moving = np.nan_to_num(speed, nan=0.0) >= MOVING_KMH
        index = roughness(pressure, previous, speed)
        index = np.where(fresh & moving & on_road, index, np.nan)
        jolt = np.nan_to_num(index) >= JOLT_INDEX
        index = np.where(jolt, np.nan, index)
        number = self._number(np.stack([ix, iy, leg.astype(np.int64), day], axis=1), fresh, state)
        self._previous = pressure[-1]
        self._previous_s = float(seconds[-1])
        road = on_road & placed
        moving &= road
        force = np.asarray(v["force"], dtype=float)
        lf, rf, lr, rr = force.T
        frame = {
            "pass": number[road],
            "ix": ix[road],
            "iy": iy[road],
            "heading": heading[road],
            "leg": leg[road],
            "day": day[road],
            "seconds": np.ones(int(road.sum()), np.int64),
            "moving_s": moving[road].astype(np.int64),
            "speed_sum_kmh": np.where(moving, speed, 0.0)[road],
            "roughness_sq_sum": np.nan_to_num(index**2)[road],
            "roughness_n": np.isfinite(index)[road].astype(np.int64),
            "jolts": jolt[road].astype(np.int64),
            "bottoming_s": (np.asarray(v["bottoming"]) & moving)[road].astype(np.int64),
            "peak_rack_kn": np.where(moving, np.abs((lf + rr) - (rf + lr)), np.nan)[road],
            "peak_pitch_kn": np.where(moving, np.abs((lf + rf) - (lr + rr)), np.nan)[road],
            "max_g_level": np.where(moving, v["g_level"], np.nan)[road],
            "distance_km": np.where(fresh & np.isfinite(speed), speed / 3.6 * step, 0.0)[road]
            / 1000.0,
        }
        self._damage.add(number[road], force[road])
        if self.oilsand:
            frame["rut_depth_m"] = np.asarray(v["rut_depth_m"], dtype=float)[road]
            frame["ground_strain_permanent"] = np.asarray(v["ground_strain_permanent"], float)[road]
        if len(frame["pass"]):
            self._close(_per_pass(frame))

    def _on_road(self, state: np.ndarray, after: np.ndarray, codes: dict):
        """Which seconds are on the road (travelling, or stopped between two seconds of
        travel on one leg) and each second's leg (1 loaded, 0 empty)."""
        n = len(state)
        stopped = [codes["stopped_loaded"], codes["stopped_empty"]]
        going = np.where(np.isin(state, stopped), -1, state)
        before = _ffill_codes(going.astype(np.int8), self._going, np.zeros(n, bool))
        self._going = int(before[-1])
        on_road = np.isin(state, [codes["travel_loaded"], codes["travel_empty"]])
        for stop, travel in (
            ("stopped_loaded", "travel_loaded"),
            ("stopped_empty", "travel_empty"),
        ):
            on_road |= (state == codes[stop]) & (before == codes[travel]) & (after == codes[travel])
        leg = np.isin(state, [codes[s] for s in LOADED_STATES]).astype(np.int8)
        return on_road, leg

    def _place(self, v: dict, state: np.ndarray, codes: dict, speed, step, fresh):
        """Each second's cell ``ix``, ``iy``, its heading and whether it is placed: on
        the grid (located), else by the distance since the cycle's loading."""
        import pandas as pd

        n = len(state)
        if self.located:
            ix, iy = v["ix"], v["iy"]
            placed = ix != _UNPLACED
            self.unplaced += int(np.count_nonzero(~placed))
            return ix, iy, v["heading"], placed
        # Distance since the cycle's loading: the speed integrated, reset where a
        # loading begins; a gap adds nothing.
        travelled = np.where(fresh & np.isfinite(speed), speed / 3.6 * np.where(fresh, step, 0), 0)
        total = self._distance + np.cumsum(travelled)
        start = np.r_[self._key is None or state[0] != self._key[4], state[1:] != state[:-1]]
        loading = (state == codes["loading"]) & start
        mark = np.where(loading, total, np.nan)
        if not loading[0]:
            mark[0] = self._since
        since = pd.Series(mark).ffill().to_numpy()
        distance = total - since
        ix = np.floor(distance / self.segment_m).astype(np.int64)
        iy = np.zeros(n, np.int64)
        heading = np.full(n, -1, np.int8)
        self._distance, self._since = float(total[-1]), float(since[-1])
        return ix, iy, heading, np.isfinite(speed)

    def _number(self, key: np.ndarray, fresh: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Each second's pass: a new one where the cell, the leg or the day (``key``)
        changes, or after a gap."""
        n = len(key)
        changed = np.ones(n, bool)
        changed[1:] = np.any(key[1:] != key[:-1], axis=1)
        if self._key is not None:
            changed[0] = bool(np.any(key[0] != np.array(self._key[:4], np.int64)))
        changed |= ~fresh
        number = self._pass + np.cumsum(changed)
        self._pass = int(number[-1])
        self._key = (*key[-1], int(state[-1]))
        return number

    def _close(self, passes: dict) -> None:
        """A block's passes: the first joined to the pass the block before ended in, the
        last kept open if it goes on, the others added to the totals."""
        if self._open is not None:
            if passes["pass"][0] == self._open["pass"][0]:  # the pass goes on here
                passes = _join_first(self._open, passes)
            else:
                self._totals.fold(self._open)
        going = passes["pass"] == self._pass  # the block's last second's pass, if on road
        self._open = {k: a[going] for k, a in passes.items()} if going.any() else None
        self._totals.fold({k: a[~going] for k, a in passes.items()})

    # -- results ---------------------------------------------------------------------

    def finish(self) -> None:
        """Tally the blocks still waiting (a log whose states all came): a no-op when
        every second was taken; a block left is an error of the caller."""
        if self._blocks:
            raise RuntimeError("road seconds left without their haul-cycle state")

    def table(self):
        """The log's road rows: one per segment, heading, leg and day (columns
        :data:`ROAD_KEYS`, ``x_m``/``y_m`` or ``distance_m``, :data:`ROAD_SUMS`,
        :data:`ROAD_MAXIMA` and the derived figures of :func:`derive`), as a pandas
        DataFrame ordered by segment."""
        if self._open is not None:
            self._totals.fold(self._open)
            self._open = None
        return self._totals.table(self.located, self.segment_m, self.oilsand, self.timestamp)


class SegmentTotals:
    """The finished passes of a log added up by segment, direction, leg and day (so
    the memory is the road's, not the log's): a small table a block, folded into one
    every few blocks.

    Parameters
    ----------
    damage : PassDamage
        Where each pass's fatigue is counted (taken as its pass is folded).
    """

    def __init__(self, damage: PassDamage):
        self._damage = damage
        self._totals: list = []

    def fold(self, passes: dict) -> None:
        """Add finished passes to the totals: the block's passes grouped by segment,
        direction, leg and day with numpy (one int64 key a group), kept as a small
        table, folded into one now and then."""
        import pandas as pd

        if not len(passes["pass"]):
            return
        passes = {**passes, **self._damage.take(passes["pass"])}  # their fatigue, each alone
        columns = {c: passes[c] for c in _GROUPS}
        columns["heading"] = columns["heading"].astype(np.int64) + 1  # -1 (none) as 0
        key = np.zeros(len(passes["pass"]), np.int64)
        for c in _GROUPS:  # a mixed-radix number of the group's columns
            low = columns[c].min()
            key = key * (int(columns[c].max() - low) + 1) + (columns[c] - low)
        unique, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
        rows = {c: passes[c][first] for c in _GROUPS}
        count = (passes["moving_s"] > 0).astype(np.int64)
        rows["passes"] = np.bincount(inverse, count, len(unique)).astype(np.int64)
        for c in ROAD_SUMS:
            if c == "passes":
                continue
            values = passes.get(c, np.zeros(len(key)))
            total = np.bincount(inverse, values, len(unique))
            rows[c] = total.astype(np.int64) if values.dtype.kind == "i" else total
        for c in ROAD_MAXIMA:
            largest = np.full(len(unique), np.nan)
            np.fmax.at(largest, inverse, passes[c])
            rows[c] = largest
        self._totals.append(pd.DataFrame(rows).set_index(_GROUPS))
        if len(self._totals) >= _FOLD_EVERY:  # the blocks' totals into one, now and then
            rows = pd.concat(self._totals)
            self._totals = [rows.groupby(level=_GROUPS, sort=False).agg(_TOTALS)]

    def table(self, located: bool, segment_m: float, oilsand: bool, timestamp: bool):
        """The road rows of the totals (see :meth:`RoadTally.table`)."""
        import pandas as pd

        rows = self.rows()
        if rows is None:
            return _empty_rows(located)
        s = segment_m
        out = pd.DataFrame()
        if located:
            out["segment"] = cell_label(rows["ix"], rows["iy"])
            out["x_m"] = (rows["ix"] + 0.5) * s
            out["y_m"] = (rows["iy"] + 0.5) * s
        else:
            out["segment"] = np.char.add("d", (rows["ix"] * int(s)).astype(str).to_numpy())
            out["distance_m"] = rows["ix"] * s
        out["heading"] = [HEADINGS[h] if h >= 0 else "" for h in rows["heading"]]
        out["leg"] = [LEGS[g] for g in rows["leg"]]
        out["day"] = _days(rows["day"], timestamp)
        for c in ROAD_SUMS:
            out[c] = rows[c]
        if not oilsand:
            out["rut_depth_m"] = out["ground_strain_permanent"] = np.nan
        for c in ROAD_MAXIMA:
            out[c] = rows[c]
        return derive(out)

    def rows(self):
        """The totals, one row per segment, direction, leg and day (the group's columns
        :data:`_GROUPS` beside the sums and maxima), in order; None without a pass."""
        import pandas as pd

        if not self._totals:
            return None
        rows = pd.concat(self._totals).groupby(level=_GROUPS, sort=True).agg(_TOTALS)
        return rows.reset_index()


#: What a road row is kept by, and how its columns add up over passes.
_GROUPS = ["ix", "iy", "heading", "leg", "day"]
#: Blocks whose totals are kept apart before they are folded into one table.
_FOLD_EVERY = 16
_TOTALS = {**dict.fromkeys(ROAD_SUMS, "sum"), **dict.fromkeys(ROAD_MAXIMA, "max")}


def _next_going(codes: np.ndarray, stopped) -> np.ndarray:
    """Each second's next state that is not a stop (itself where it is not one); -1
    where none follows in ``codes``."""
    going = np.where(np.isin(codes, stopped), -1, codes).astype(np.int64)
    index = np.where(going >= 0, np.arange(len(codes)), len(codes))
    index = np.minimum.accumulate(index[::-1])[::-1]
    return np.where(index < len(codes), going[np.minimum(index, len(codes) - 1)], -1)


#: Columns of a pass summed over its seconds, and those of which it keeps the largest.
_PASS_SUMS = ("seconds", "moving_s", "speed_sum_kmh", "roughness_sq_sum", "roughness_n",
              "jolts", "bottoming_s", "distance_km")  # fmt: skip
_PASS_MAXIMA = (*ROAD_MAXIMA, "rut_depth_m", "ground_strain_permanent")
#: Columns a pass takes from its first second.
_PASS_FIRSTS = ("pass", "ix", "iy", "leg", "day")


def _per_pass(frame: dict) -> dict:
    """A block's road seconds (arrays, in time order, so a pass's seconds are together)
    to one row per pass: sums, maxima (NaN-ignoring), the first second's cell, leg and
    day, the heading of its first second that has one."""
    number = frame["pass"]
    n = len(number)
    starts = np.flatnonzero(np.r_[True, number[1:] != number[:-1]])
    out = {c: frame[c][starts] for c in _PASS_FIRSTS}
    for c in _PASS_SUMS:
        out[c] = np.add.reduceat(frame[c], starts)
    for c in _PASS_MAXIMA:
        if c in frame:
            out[c] = np.fmax.reduceat(frame[c], starts)
    heading = frame["heading"]
    first = np.minimum.reduceat(np.where(heading >= 0, np.arange(n), n), starts)
    out["heading"] = np.where(first < n, heading[np.minimum(first, n - 1)], -1).astype(np.int8)
    return out


def _join_first(earlier: dict, passes: dict) -> dict:
    """``passes`` with its first row joined to ``earlier`` (one row: the same pass, as
    far as the block before went)."""
    out = {k: a.copy() for k, a in passes.items()}
    for c in _PASS_SUMS:
        out[c][0] += earlier[c][0]
    for c in _PASS_MAXIMA:
        if c in out:
            out[c][0] = np.fmax(out[c][0], earlier[c][0])
    for c in _PASS_FIRSTS:
        out[c][0] = earlier[c][0]
    if earlier["heading"][0] >= 0:
        out["heading"][0] = earlier["heading"][0]
    return out


def _days(day, timestamp: bool):
    import pandas as pd

    if not timestamp:
        return pd.array([None] * len(day), dtype="string")
    return pd.to_datetime(np.asarray(day) * 86400, unit="s").strftime("%Y-%m-%d").astype("string")


def derive(rows):
    """The figures made from the sums (and their guards): ``mean_speed_kmh``,
    ``roughness_index`` (root-mean-square of the seconds' :func:`roughness`, jolts
    left out), ``jolts_per_pass``, ``bottoming_per_pass``, and the fatigue damage per
    km of the worst strut (``strut_damage_per_km``) and of the frame's worse of rack
    and pitch (``frame_damage_per_km``; the curve's label says what the damage is).
    Added to (a copy of) a road table and returned."""
    rows = rows.copy()
    with np.errstate(invalid="ignore", divide="ignore"):
        rows["mean_speed_kmh"] = rows["speed_sum_kmh"] / rows["moving_s"].where(
            rows["moving_s"] > 0
        )
        n = rows["roughness_n"].where(rows["roughness_n"] > 0)
        rows["roughness_index"] = np.sqrt(rows["roughness_sq_sum"] / n)
        passes = rows["passes"].where(rows["passes"] > 0)
        rows["jolts_per_pass"] = rows["jolts"] / passes
        rows["bottoming_per_pass"] = rows["bottoming_s"] / passes
        if "distance_km" in rows and all(c in rows for c in PassDamage.COLUMNS):
            km = rows["distance_km"].where(rows["distance_km"] > 0)
            struts = [f"damage_{p}" for p in POSITIONS]
            rows["strut_damage_per_km"] = rows[struts].max(axis=1) / km
            rows["frame_damage_per_km"] = rows[["damage_rack", "damage_pitch"]].max(axis=1) / km
    return rows


def _empty_rows(located: bool):
    import pandas as pd

    place = ["x_m", "y_m"] if located else ["distance_m"]
    columns = ["segment", *place, *ROAD_KEYS[1:], *ROAD_SUMS, *ROAD_MAXIMA]
    return derive(pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in columns}))


def _dtype(column: str) -> str:
    if column in ("segment", "heading", "leg", "day"):
        return "string"
    if column in ("passes", "seconds", "moving_s", "roughness_n", "jolts", "bottoming_s"):
        return "int64"
    return "float64"
