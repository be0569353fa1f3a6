"""The road segments of an output folder's logs, ranked for the fleet."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from haulcli.contract import FleetOutputs
from haulcli.errors import HaulError


def check_roads(roads: str | os.PathLike[str]) -> None:
    """A ``roads`` file that is there and a GeoJSON or GeoPackage, before any work."""
    from haulcli.errors import UsageError

    path = Path(roads)
    if not path.is_file():
        raise UsageError(f"roads {path}: no such file", field="roads")
    if path.suffix.lower() not in (".geojson", ".json", ".gpkg"):
        raise UsageError(
            f"roads {path}: expected GeoJSON (.geojson, .json) or a GeoPackage (.gpkg) of "
            "named road lines",
            field="roads",
        )


def road(
    folder: str | os.PathLike[str],
    *,
    truck_id_from: str | None = None,
    roads: str | os.PathLike[str] | None = None,
) -> dict[str, Any] | None:
    """Rank the road segments of an output folder's logs (their ``<stem>.road.parquet``
    below it, not in ``fleet/``) as ``haulcli road`` does, and write the fleet's road
    files into its ``fleet/`` folder.

    Parameters
    ----------
    folder : str or os.PathLike
        An output folder of :func:`analyze` or :func:`batch`.
    truck_id_from : str or None
        A pattern whose first group is the truck id in a log's name (default: the
        batch's ``fleet/logs.csv`` where there is one, else the log's name).
    roads : str or os.PathLike or None
        A road network (GeoJSON or GeoPackage lines with a name): each place within
        30 m of a road is named by the road and chainage (``road``).

    Returns
    -------
    dict or None
        The ranked segments (``places``, a pandas DataFrame), the ``grid``, the tables
        ``skipped`` and the files ``written``; None where the folder holds no road table.

    Raises
    ------
    haulcli.errors.UsageError
        ``folder`` is not a folder.
    haulcli.errors.HaulError
        The road files cannot be written.
    """
    from haulcli.errors import UsageError
    from haulcli.fleet.road import road_tables, write_road

    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"{folder}: not a folder (give an output folder of analyze or batch)")
    if roads is not None:
        check_roads(roads)
    tables = road_tables(folder, truck_id_from)
    if not tables:
        return None
    fleet = FleetOutputs.below(folder).folder
    try:
        return write_road(fleet, tables, None if roads is None else os.fspath(roads))
    except OSError as exc:
        raise HaulError(f"cannot write {fleet} ({exc.strerror or exc})") from None


def road_summary(result: Mapping[str, Any]) -> dict[str, Any]:
    """What the fleet summary records of a :func:`road` result (or of ``BatchResult.road``):
    the grid, the places, how many are ranked and the top ten."""
    from haulcli.fleet.road import summary

    return summary(dict(result))
