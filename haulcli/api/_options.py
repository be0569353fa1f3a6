"""The options every call checks alike: the reading options and the analysis options
by their keywords (one declaration: the fields of :class:`haulcli.io.options.ReadOptions` and
:class:`haulcli.pipeline.Options`), a unit, an output path, the logs of a command."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pandas as pd
    import polars as pl
    import pyarrow as pa

    from haulcli.io.options import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck

    #: What :func:`analyze` and :func:`read_log` read: a log's path, or its table.
    LogSource: TypeAlias = str | Path | pd.DataFrame | pl.DataFrame | pa.Table


def read_keywords() -> tuple[str, ...]:
    """The reading options' keywords: the fields of :class:`haulcli.io.options.ReadOptions`,
    where they are declared once."""
    from haulcli.io.options import ReadOptions

    return tuple(f.name for f in dataclasses.fields(ReadOptions))


def call_options(
    truck: str | Truck,
    ground: str,
    ground_profile: str | Ground | None,
    options: dict[str, Any],
    call: Callable[..., Any],
) -> tuple[Truck, Options, ReadOptions]:
    """The truck profile, analysis options and read options of a call (``call``, the
    function whose keywords they are)."""
    from haulcli.errors import UsageError
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck, load_ground, load_truck

    known = {f.name for f in dataclasses.fields(Options)} - {"ground", "ground_profile"}
    refuse_unknown(options, known | set(read_keywords()), call)
    given = {k: options.pop(k) for k in read_keywords() if k in options}
    # checked in the command line's order: the truck, the analysis, then the reading
    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    if isinstance(ground_profile, str):
        ground_profile = load_ground(ground_profile)
    elif ground_profile is not None and not isinstance(ground_profile, Ground):
        raise UsageError(
            "ground_profile: expected a ground profile name, path or Ground",
            field="ground_profile",
        )
    analysis = Options(ground=ground, ground_profile=ground_profile, **options)
    read = checked_read(given)
    return profile, analysis, read


def refuse_unknown(options: dict[str, Any], known: set[str], call: Callable[..., Any]) -> None:
    """A TypeError for a keyword option not in ``known``, naming every keyword ``call``
    takes (``known`` and its own keyword-only parameters)."""
    unknown = sorted(set(options) - known)
    if unknown:
        every = known | set(call.__kwdefaults__ or {})
        raise TypeError(
            f"unexpected keyword option {unknown[0]!r}: expected one of {', '.join(sorted(every))}"
        )


def checked_read(options: dict[str, Any]) -> ReadOptions:
    """The read options among ``options`` (taken out of it), validated
    (:class:`haulcli.io.options.ReadOptions`: a wrong value is a UsageError)."""
    from haulcli.io.options import ReadOptions

    read = {k: options.pop(k) for k in read_keywords() if k in options}
    if "column_map" in read:
        read["column_map"] = column_map_of(read["column_map"])
    return ReadOptions(**read)


def column_map_of(given: Any) -> dict[str, str]:
    """A ``column_map`` as a mapping of channel to column: a mapping as given, or
    ``CHANNEL=COLUMN`` strings (as the command line's ``--map`` takes them)."""
    if given is None:
        return {}
    if isinstance(given, str):
        given = [given]
    if isinstance(given, Mapping):
        return dict(given)
    from haulcli.io.plan import parse_column_map

    return parse_column_map(list(given))


def to_json(data: Any) -> str:
    """``data`` as JSON the way haulcli writes its outputs: keys in the order given, NaN
    as null, two-space indent, a final newline (byte-stable), as ``--json`` prints it."""
    from haulcli.io.writers import dumps_json

    return dumps_json(data)


def parse_unit(value: str) -> tuple[str, str]:
    """One ``units`` value as (kind, unit): ``psi`` is ``("pressure", "psi")``,
    ``speed=mph`` ``("speed", "mph")``.

    Raises
    ------
    haulcli.errors.UsageError
        A value that is no unit the readers take (``field`` ``units``).
    """
    from haulcli.io.plan import unit_option

    return unit_option(value)


def read_options(**read: Any) -> ReadOptions:
    """How to read a log, from the read keywords :func:`analyze` takes (``units``,
    ``column_map``: a mapping or ``CHANNEL=COLUMN`` strings, ``machine``, ``strict``,
    ``max_bad_fraction``, ``timezone``, ``time_format``, ``dayfirst``, ``resample``,
    ``delimiter``, ``decimal``, ``sheet``, ``skip_rows``, ``positions``,
    ``positions_tolerance``), checked: what :func:`analyze` and :func:`check`
    take.

    Raises
    ------
    TypeError
        A keyword that is not a read option.
    haulcli.errors.UsageError
        A value that is wrong whatever the log (its ``field`` names the keyword).
    """
    refuse_unknown(read, set(read_keywords()), read_options)
    return checked_read(dict(read))


def analysis_options(
    *, ground: str = "rigid", ground_profile: str | Ground | None = None, **options: Any
) -> Options:
    """How to analyze a log, from the analysis keywords :func:`analyze` takes
    (``ground``, ``ground_profile`` a name, TOML path or ``Ground``, ``ground_mode``,
    ``passes``, ``max_gap``, ``target_payload``, ``balance``, ``bands``,
    ``payload_calibration``, ``cycle_columns``, ``reference``, ``road``, ``segment_m``,
    ``crs``), checked: what :func:`analyze` takes.

    Raises
    ------
    TypeError
        A keyword that is not an analysis option.
    haulcli.errors.UsageError
        A wrong value or combination (its ``field`` names the keyword).
    """
    from haulcli.pipeline import Options
    from haulcli.profiles import load_ground

    known = {f.name for f in dataclasses.fields(Options)} - {"ground", "ground_profile"}
    refuse_unknown(options, known, analysis_options)
    if isinstance(ground_profile, str):
        ground_profile = load_ground(ground_profile)
    return Options(ground=ground, ground_profile=ground_profile, **options)


def find_logs(logs: Iterable[str], *, machine: str | None = None) -> list[str]:
    """The log files of ``logs`` (files as given, ``-`` for stdin; a folder the logs in
    it, sorted, never an output of haulcli's own), as ``analyze`` finds them.

    Raises
    ------
    haulcli.errors.UsageError
        A file or folder that is missing or cannot be read.
    haulcli.errors.HaulError
        A folder without logs; two logs that would write the same outputs (of
        ``machine``'s rows, in a long export).
    """
    from haulcli.jobs import find_logs as found

    return found(list(logs), machine)


def check_out(path: str | os.PathLike[str], *, field: str = "out", folder: bool = True) -> Path:
    """Make sure ``path`` (a folder, or with ``folder=False`` a file) could be written,
    before any work is done and without creating anything; return it as a Path.

    Raises
    ------
    haulcli.errors.UsageError
        A file where a folder goes (or a folder where a file goes), a file on the way to
        it, or a nearest existing folder that cannot be written (``field`` names the
        keyword).
    """
    from haulcli.jobs import check_out_path

    return check_out_path(path, field, folder)


def source_path(source: LogSource, folder: Path, name: str) -> tuple[str, str]:
    """A path the readers take for ``source``, and the name the summary gives it."""
    if isinstance(source, str | Path):
        return str(source), str(source)
    table = as_arrow(source)
    import pyarrow.parquet as pq

    path = folder / f"{name}.parquet"
    pq.write_table(table, path)
    return str(path), path.name


def as_arrow(source: object) -> pa.Table:
    """A pandas or polars DataFrame, or a pyarrow Table, as a pyarrow Table."""
    import pyarrow as pa

    if isinstance(source, pa.Table):
        return source
    if hasattr(source, "to_arrow"):  # polars
        return source.to_arrow()
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        pass
    else:
        if isinstance(source, pd.DataFrame):
            return pa.Table.from_pandas(source, preserve_index=False)
    raise HaulError(
        f"source: expected a path, a pandas or polars DataFrame or a pyarrow Table, "
        f"not {type(source).__name__}",
        field="source",
    )


def relabel(summary: dict[str, Any], path: str, label: str) -> None:
    """A table source's summary names it (``label``), not its temporary file (``path``):
    the input's file and every problem's."""
    if label == path:
        return
    summary["input"]["file"] = label
    for problem in summary.get("problems") or ():
        if problem.get("file") == path:
            problem["file"] = label
