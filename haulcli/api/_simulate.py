"""The two-mass model of one strut over a road: one run, or a sweep."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from haulcli.api._options import to_json
from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pandas as pd

    from haulcli.pipeline.simulation import Outcome, Road, Setup
    from haulcli.profiles import Truck


def road_input(
    *,
    bump_m: float | None = None,
    pothole_m: float | None = None,
    step_m: float | None = None,
    road: str | os.PathLike[str] | None = None,
    speed: float = 20.0,
    start_s: float = 0.5,
    length_s: float = 0.25,
    duration_s: float | None = None,
) -> Road:
    """The road :func:`simulate` and :func:`sweep` run a strut over, given one way:
    the thesis's bump [7.4]–[7.5] (``bump_m`` high, from ``start_s`` for ``length_s``),
    a pothole (``pothole_m`` deep), a step (``step_m`` high at ``start_s``), or a road
    profile CSV (``road``: distance m, elevation m) driven at ``speed`` km/h; none of
    them, a flat road. ``duration_s`` is the simulated time (default 3 s, or the
    profile's length).

    Raises
    ------
    haulcli.errors.UsageError
        Two road inputs given (``field`` ``bump_m``).
    haulcli.errors.HaulError
        A road profile that cannot be read.
    """
    from haulcli.errors import UsageError
    from haulcli.pipeline import simulation

    given = [x is not None for x in (bump_m, pothole_m, step_m, road)]
    if sum(given) > 1:
        raise UsageError(
            "bump_m: give one road input of bump_m, pothole_m, step_m and road", field="bump_m"
        )
    if road is not None:
        return simulation.profile_road(Path(road), speed, duration_s)
    if step_m is not None:
        return simulation.step_road(step_m, start_s, duration_s or 3.0)
    height = bump_m if bump_m is not None else -abs(pothole_m) if pothole_m is not None else 0.0
    return simulation.bump_road(height, start_s, length_s, duration_s or 3.0)


def load_from_log(
    log: str | os.PathLike[str], at: str, *, truck: Truck, position: str = "LR"
) -> tuple[float, dict[str, Any]]:
    """The static load of ``position``'s strut taken from a log: its pressure at ``at``
    (ISO 8601, UTC without an offset; or seconds: a log timed in seconds its own, a
    timestamped log's seconds after its first sample) times the strut's area.

    Returns
    -------
    tuple
        The load [kN], and where it came from (``log``, ``at`` the second taken,
        ``pressure_kpa``) for :func:`simulate`'s ``source``.

    Raises
    ------
    haulcli.errors.HaulError
        The log cannot be read, or has no valid pressure at that time.
    """
    from haulcli.pipeline import simulation

    pressure, when = simulation.sample_at(Path(log), at, position)
    source = {"log": str(log), "at": when, "pressure_kpa": pressure}
    return pressure * truck.strut(position).cylinder_area_m2, source


@dataclass
class Simulation:
    """One run of :func:`simulate`.

    Attributes
    ----------
    title : str
        What was run: the strut, its force (and each tire's), the road.
    peaks : dict
        The run's peaks: smallest stroke, peak travel and tire force, whether and when
        it bottoms out, meets its stop (with the force and impulse on it), a tire lifts.
    summary : dict
        What ``simulate.summary.json`` holds: the peaks and the ``parameters`` (with
        the ``source`` of the load).
    table : pandas.DataFrame
        The time series (``simulate.timeseries.csv``).
    position : str
        The strut run.
    source : dict
        Where the load came from (:func:`load_from_log`); empty for a load given.
    written : list of pathlib.Path
        The files written into ``out`` (none without it).
    """

    title: str
    peaks: dict[str, Any]
    summary: dict[str, Any]
    table: pd.DataFrame
    position: str
    source: dict[str, Any]
    written: list[Path]


def _write_set(out: Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``files`` (name to text or bytes) into ``out`` as one set, all or none, as a
    log's outputs are written.

    Raises HaulError (``field`` ``out``) where a write fails."""
    from haulcli.errors import os_reason
    from haulcli.io.writers import OutputSet

    try:
        with OutputSet() as outputs:
            for name, data in files.items():
                if isinstance(data, bytes):
                    outputs.path(out / name).write_bytes(data)
                else:
                    outputs.text(out / name, data)
            written = outputs.targets
            outputs.commit()
    except OSError as exc:
        raise HaulError(f"out {out}: cannot write there ({os_reason(exc)})", field="out") from None
    return written


def simulate(
    *,
    truck: str | Truck = "cat-797b",
    position: str = "LR",
    strut_force_kn: float | None = None,
    load_g: float | None = None,
    road: Road | None = None,
    bump_m: float | None = None,
    step_m: float | None = None,
    start_s: float = 0.5,
    length_s: float = 0.25,
    duration_s: float = 3.0,
    thesis_config: bool = False,
    source: Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
) -> Simulation:
    """Run the thesis's two-mass model ([7.2]–[7.3]) of one strut over a road as
    ``haulcli simulate`` does: its response (``table``: ``time_s``, ``road_m``,
    ``strut_travel_m``, ``stroke_m``, ``tire_deflection_m``, ``tire_force_kn``,
    ``sprung_acceleration_m_s2``, the peaks and parameters also in its ``attrs``) and
    its ``peaks``; with ``out`` its time series, summary and figure written there
    (``simulate.timeseries.csv``, ``simulate.summary.json``, ``simulate.png``), all or
    none.

    Parameters
    ----------
    truck : str or Truck
        A truck profile name, a TOML path or a :class:`~haulcli.profiles.Truck`.
    position : str
        LF, RF, LR or RR.
    strut_force_kn, load_g : float
        The static strut load: a force [kN], or a share of the profile's 1 g force (one
        of the two; default 1 g).
    road : Road or None
        The road input (:func:`road_input`: a bump, pothole, step or road profile);
        or instead, as its shorthand:
    bump_m, step_m : float
        The thesis's bump [7.4]–[7.5] (negative: a pothole), or a step. [m]
    start_s, length_s, duration_s : float
        When the shorthand's input starts, how long a bump lasts, how long the run
        is. [s]
    thesis_config : bool
        m2 = m1 and one tire's k2, as the thesis ran it.
    source : dict or None
        Where the load came from (:func:`load_from_log`), for the summary.
    out : str, os.PathLike or None
        The folder to write into (created if missing).

    Returns
    -------
    Simulation

    Raises
    ------
    haulcli.errors.UsageError
        Two loads or two road inputs given; a position the truck has not.
    haulcli.errors.HaulError
        A load the model cannot take; ``out`` cannot be written (``field`` ``out``).
    """
    from haulcli.errors import UsageError
    from haulcli.pipeline import simulation
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    strut_force_kn = _load(profile, position, strut_force_kn, load_g)
    if road is None:
        road = _shorthand(bump_m, step_m, start_s, length_s, duration_s)
    elif bump_m is not None or step_m is not None:
        raise UsageError("road and bump_m: give one road input, not both", field="bump_m")
    where = dict(source or {})
    setup = simulation.setup(profile, position, strut_force_kn, thesis_config)
    outcome = simulation.run(setup, road)
    parameters = simulation.parameters(setup, road)
    summary = {**outcome.peaks, "parameters": parameters | where}
    outcome.table.attrs.update(peaks=outcome.peaks, parameters=parameters)
    force, tires = setup.model.force, setup.tires
    each = "1 tire" if tires == 1 else f"{tires} tires at {force / tires:.0f} kN each"
    config = ", thesis configuration" if setup.thesis_config else ""
    title = f"{setup.position} strut carrying {force:.0f} kN ({each}){config}; {road.description}"
    written = [] if out is None else _write_run(Path(out), setup, outcome, summary, title, where)
    return Simulation(title, outcome.peaks, summary, outcome.table, setup.position, where, written)


def _load(
    profile: Truck, position: str, strut_force_kn: float | None, load_g: float | None
) -> float:
    """The static load of :func:`simulate`: a force, or a share of the 1 g force."""
    from haulcli.errors import UsageError

    if strut_force_kn is not None and load_g is not None:
        raise UsageError(
            "strut_force_kn and load_g: give one static load, not both", field="strut_force_kn"
        )
    if position not in profile.struts:
        raise UsageError(
            f"position {position!r}: expected one of {', '.join(profile.struts)}",
            field="position",
        )
    if strut_force_kn is not None:
        return float(strut_force_kn)
    return (1.0 if load_g is None else load_g) * profile.strut(position).force_1g_kn


def _write_run(
    out: Path, setup: Setup, outcome: Outcome, summary: dict[str, Any], title: str,
    where: dict[str, Any],
) -> list[Path]:  # fmt: skip
    """A run's time series, summary and figure written into ``out``, all or none."""
    from haulcli.contract import SimulateOutputs
    from haulcli.reports.figures import save, two_mass_run

    loaded = f"load from {where['log']} at {where['at']}; " if where else ""
    note = (
        f"{loaded}tire forces per tire; the strut's stop is rigid, at "
        f"{setup.reference_stroke:g} m of travel (no stroke left)"
    )
    figure = two_mass_run(outcome.table, setup.threshold, title, note, outcome.stop_force)
    made = SimulateOutputs()
    return _write_set(
        out,
        {
            made.table: outcome.table.to_csv(index=False),
            made.summary: to_json(summary),
            made.figure: save(figure),
        },
    )


def _shorthand(
    bump_m: float | None, step_m: float | None, start_s: float, length_s: float, duration_s: float
) -> Road:
    """The road of :func:`simulate`'s shorthand: a bump (or pothole) or a step."""
    from haulcli.errors import UsageError
    from haulcli.pipeline import simulation

    if bump_m is not None and step_m is not None:
        raise UsageError("bump_m and step_m: give one road input, not both", field="bump_m")
    if step_m is not None:
        return simulation.step_road(step_m, start_s, duration_s)
    height = 0.0 if bump_m is None else bump_m
    return simulation.bump_road(height, start_s, length_s, duration_s)


@dataclass
class SweepResult:
    """What :func:`sweep` found.

    Attributes
    ----------
    name, unit : str
        What was swept (``bump`` in m, ``load`` in g).
    rows : list of dict
        The peaks per value (as :attr:`Simulation.peaks`, with the value).
    threshold : dict or None
        The smallest value that bottoms the strut (``value``, ``exact``,
        ``tolerance``; ``exact`` False where the first value already does); None where
        none does.
    title : str
        What was swept and what was held.
    written : list of pathlib.Path
        The files written into ``out`` (none without it).
    """

    name: str
    unit: str
    rows: list[dict[str, Any]]
    threshold: dict[str, Any] | None
    title: str
    written: list[Path]

    def as_dict(self) -> dict[str, Any]:
        """What ``sweep_<name>.json`` holds: the sweep, unit, rows and threshold."""
        return {
            "sweep": self.name,
            "unit": self.unit,
            "rows": self.rows,
            "threshold": self.threshold,
        }


def sweep(
    name: str,
    values: Iterable[float],
    *,
    truck: str | Truck = "cat-797b",
    position: str = "LR",
    road: Road,
    strut_force_kn: float | None = None,
    thesis_config: bool = False,
    start_s: float = 0.5,
    length_s: float = 0.25,
    out: str | os.PathLike[str] | None = None,
) -> SweepResult:
    """Run one strut over each value of a sweep as ``haulcli simulate --sweep`` does, and
    find the smallest value that bottoms it out; with ``out`` write the table as CSV and
    JSON and its figure there (``sweep_<name>.csv``, ``.json``, ``.png``), all or none.

    Parameters
    ----------
    name : str
        ``bump``: bump heights [m] over the thesis bump (from ``start_s`` for
        ``length_s``, for the road's duration), carrying ``strut_force_kn``; ``load``:
        static loads [g] of the strut's 1 g force, over ``road`` (:data:`SWEEPS`).
    values : iterable of float
        The values swept.
    truck, position, thesis_config
        As :func:`simulate` takes them.
    road : Road
        The road input (:func:`road_input`): its duration for a bump sweep.

    Raises
    ------
    haulcli.errors.UsageError
        An unknown sweep; a bump sweep without its force.
    haulcli.errors.HaulError
        A load the model cannot take; ``out`` cannot be written (``field`` ``out``).
    """
    from haulcli.contract import SimulateOutputs
    from haulcli.pipeline import simulation
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    found = simulation.sweep(
        profile,
        position,
        name,
        list(values),
        road,
        strut_force_kn,
        thesis_config,
        start_s,
        length_s,
    )
    strut = profile.strut(position)
    tires = strut.tires
    if found.name == "bump":
        assert strut_force_kn is not None  # a bump sweep refuses to run without it
        each = f"{tires} tires at {strut_force_kn / tires:.0f} kN each" if tires > 1 else "1 tire"
        title = f"{position} strut carrying {strut_force_kn:.0f} kN ({each}): sweep of bump height"
    else:
        one_g = strut.force_1g_kn
        title = (
            f"{position} strut: sweep of load in g of its {one_g:.0f} kN at 1 g "
            f"({tires} tires at {one_g / tires:.0f} kN each at 1 g); {road.description}"
        )
    result = SweepResult(found.name, found.unit, found.rows, found.threshold, title, [])
    if out is not None:
        import pandas as pd

        from haulcli.reports.figures import save, two_mass_sweep

        figure = two_mass_sweep(
            found.rows,
            found.name,
            found.unit,
            profile.bottoming_threshold_m,
            found.threshold,
            title,
            "tire forces per tire; the strut's stop is rigid (no stroke left at 0)",
        )
        made = SimulateOutputs(found.name)
        result.written = _write_set(
            Path(out),
            {
                made.table: pd.DataFrame(found.rows).to_csv(index=False),
                made.summary: to_json(found.as_dict()),
                made.figure: save(figure),
            },
        )
    return result
