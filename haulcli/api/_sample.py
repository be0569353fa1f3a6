"""Sample logs: synthetic haul cycles, and a haul route's logs with GPS."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from haulcli.errors import HaulError


def sample_format(path: str | os.PathLike[str]) -> str:
    """``csv``, ``parquet`` or ``xlsx``: the format :func:`sample` writes of ``path``, by
    its suffix.

    Raises
    ------
    haulcli.errors.UsageError
        A suffix it does not write.
    """
    from haulcli.synth.cycles import log_format

    return log_format(path)


def sample(
    out: str | os.PathLike[str],
    *,
    cycles: int | None = None,
    seed: int = 0,
    layout: str = "wide",
    interval: int = 60,
    duration: int | None = None,
    fault: Iterable[str] = (),
    scenario: str = "field",
    speed_channel: bool = True,
    truth: str | os.PathLike[str] | None = None,
) -> int:
    """Write a synthetic log of CAT 797B haul cycles as ``haulcli sample`` does: CSV,
    Parquet or an Excel workbook by the suffix of ``out``; return its number of rows.

    Parameters
    ----------
    out : str or os.PathLike
        The log file to write (.csv, .parquet or .pq, .xlsx).
    cycles, duration : int or None
        Whole haul cycles (default 1), or instead as many as fill ``duration`` seconds.
    seed : int
        The random seed: the same seed gives the same log.
    layout : str
        ``wide`` (VIMS columns), ``long`` (Timestamp, Name, Field, Value) or ``trend``
        (one row per parameter per ``interval`` seconds).
    fault : iterable of str
        Faults to inject (of :data:`FAULTS`, or ``all``), into a wide CSV log only.
    scenario : str
        One of :data:`SCENARIOS` (``field``, ``haul``, ``off-centre``, ``overload``,
        ``leak``, ``mixed``).
    speed_channel : bool
        Write the ground-speed channel.
    truth : str, os.PathLike or None
        Also write what each cycle held into this CSV file.

    Raises
    ------
    haulcli.errors.UsageError
        Options that do not go together (its ``field`` names one of them).
    haulcli.errors.HaulError
        The log could not be written.
    """
    from haulcli.errors import UsageError, os_reason
    from haulcli.synth import cycles as synth

    path = Path(out)
    chosen = list(fault)
    faults = list(synth.FAULTS) if "all" in chosen else chosen
    if cycles is not None and duration is not None:
        raise UsageError(
            "cycles and duration: give one (cycles N whole cycles, or as many as fill "
            "duration seconds)",
            field="cycles",
        )
    if synth.log_format(path) != "csv" and faults:
        raise UsageError(
            f"fault: faults are injected into CSV logs only, not {path}", field="fault"
        )
    if layout != "wide" and faults:
        raise UsageError(
            f"fault: faults are injected into wide logs only, not {layout}", field="fault"
        )
    if interval != 60 and layout != "trend":
        raise UsageError(
            "interval: the trend layout's; give it with layout='trend'", field="interval"
        )
    try:
        return synth.write(
            path,
            cycles or 1,
            seed,
            layout,
            faults,
            duration,
            scenario,
            speed_channel,
            None if truth is None else Path(truth),
            interval,
        )
    except OSError as exc:
        raise HaulError(f"cannot write the sample ({os_reason(exc)})") from None


@dataclass
class RouteSample:
    """What :func:`sample_route` wrote.

    Attributes
    ----------
    files : list of pathlib.Path
        The logs, a truck a day.
    grading_day : int
        The day (0-based) from which the rough stretch is graded.
    features : dict
        The planted features' centres (``pothole``, ``rough``, ``soft``) as (lat, lon).
    dispatch_crs : str or None
        The grid of the dispatch export's x/y (None: no export written).
    """

    files: list[Path]
    grading_day: int
    features: dict[str, tuple[float, float]]
    dispatch_crs: str | None = None


def sample_route(
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    trucks: int = 3,
    days: int = 4,
    hours: float = 2.0,
    grading_day: int | None = None,
    dispatch: str | os.PathLike[str] | None = None,
    fix_interval: float = 25.0,
    dispatch_clock: float = 180.0,
) -> RouteSample:
    """Write a haul route as ``haulcli sample --route`` does: ``trucks`` × ``days`` logs
    with GPS into the folder ``out``, over a loop with a ramp, a pothole, a rough
    stretch graded from ``grading_day`` (default half-way, ``days // 2``) and a soft
    patch at known places.

    With ``dispatch`` (a ``.xlsx``, ``.csv`` or ``.parquet`` path) the logs have no GPS
    columns: their positions are written there as a mine's dispatch system exports them
    (every truck and day in one file, a fix about every ``fix_interval`` seconds, rows
    shuffled, x/y on ``synth_route.DISPATCH_CRS``, speed in cm/s, a workbook's second
    sheet of duplicate rows, a clock ``dispatch_clock`` seconds ahead of the logs').

    Raises
    ------
    haulcli.errors.UsageError
        ``out`` is a file; ``grading_day`` is not one of the days.
    haulcli.errors.HaulError
        The logs could not be written.
    """
    from haulcli.errors import UsageError, os_reason
    from haulcli.synth import route as synth_route

    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise UsageError(
            f"out {folder}: a folder for the route's logs (a file is there)", field="out"
        )
    if grading_day is not None and grading_day >= days:
        raise UsageError(
            f"grading_day {grading_day}: the days are 0 to {days - 1}", field="grading_day"
        )
    export = None
    if dispatch is not None:
        if Path(dispatch).suffix.lower() not in (".xlsx", ".csv", ".parquet", ".pq"):
            raise UsageError(
                f"dispatch {dispatch}: a .xlsx, .csv or .parquet file", field="dispatch"
            )
        if not 1 <= fix_interval <= 600:
            raise UsageError(
                f"fix_interval {fix_interval:g}: seconds from 1 to 600", field="fix_interval"
            )
        export = synth_route.Dispatch(Path(dispatch), fix_interval, dispatch_clock)
    try:
        written = synth_route.write_route(
            folder, trucks, days, hours, seed, grading_day, dispatch=export
        )
    except OSError as exc:
        raise HaulError(f"cannot write the route ({os_reason(exc)})") from None
    features = {name: synth_route.feature_centre(name) for name in ("pothole", "rough", "soft")}
    grading = days // 2 if grading_day is None else grading_day
    crs = synth_route.DISPATCH_CRS if export is not None else None
    return RouteSample([Path(p) for p in written], grading, features, crs)
