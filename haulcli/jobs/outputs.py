"""A finished analysis's outputs: its summary (nothing written), its tables in memory,
and the same tables written into a set of outputs (the events, envelopes, cycles, road,
damage and rainflow files)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from haulcli import contract
from haulcli._version import __version__
from haulcli.contract import LogOutputs
from haulcli.io.writers import OutputSet, rounded, table_csv, write_cycles
from haulcli.jobs.reading import problem_dicts
from haulcli.pipeline import Analysis


def analyzed_summary(analysis, info, quality, problems) -> contract.Summary:
    """The summary of an analyzed log (``info`` and ``quality`` completed), without its
    ``outputs`` record: what its files are is known once they are written."""
    info["first"] = contract.format_time(analysis.first_seconds, analysis.time_kind)
    info["last"] = contract.format_time(analysis.last_seconds, analysis.time_kind)
    quality["restarts"] = analysis.restarts
    if analysis.oilsand:
        quality["standing_seconds"] = analysis.standing_seconds
    events = analysis.event_table().to_pylist()
    cycles = analysis.cycles.summary(analysis.time_kind)
    if cycles["count"]:  # the rows go to the cycles files only, never into the summary
        quality["cycles"] = cycles["count"]
    if analysis.road is not None and analysis.locator is not None:  # the screen warned
        quality["unplaced_seconds"] = analysis.locator.unplaced
    table = analysis.cycles.table
    fatigue = analysis.fatigue.summary(table.hauled_t())
    return contract.summary(
        info,
        quality,
        problem_dicts(problems),
        analysis.parameters(),
        analysis.position_summary(),
        events,
        cycles,
        fatigue,
    )


def memory_tables(analysis: Analysis, info: contract.InputInfo) -> dict[str, Any]:
    """The tables of an analysis in memory, by their outputs' suffixes: the events, the
    cycles (where there are any) and the road (a log with a road tally), each as its
    file holds it (every digit)."""
    import pyarrow as pa

    found: dict[str, Any] = {LogOutputs.EVENTS: analysis.event_table()}
    if analysis.cycles.summary(analysis.time_kind)["count"]:
        found[LogOutputs.CYCLES_PARQUET] = _cycles(analysis, info)
    if analysis.road is not None:
        frame = analysis.road.table()
        found[LogOutputs.ROAD] = pa.Table.from_pandas(frame, preserve_index=False)
    return found


def write_tables(
    analysis: Analysis, info: contract.InputInfo, paths: LogOutputs, outputs: OutputSet
) -> None:
    """The tables of an analyzed log into its set of outputs (the per-second table
    aside): events, envelopes, cycles, road, damage and rainflow; a table the log has
    nothing for removed with the commit."""
    outputs.path(paths.events).write_bytes(table_csv(rounded(analysis.event_table())))
    _envelopes(analysis, info, outputs.path(paths.envelopes))
    if analysis.cycles.summary(analysis.time_kind)["count"]:
        meta = {
            "haulcli.schema_version": str(contract.SCHEMA_VERSION),
            "haulcli.damage_label": analysis.truck.fatigue.label,
        }
        cycles_csv, cycles_parquet = outputs.path(paths.cycles), outputs.path(paths.cycles_parquet)
        write_cycles(_cycles(analysis, info), cycles_csv, cycles_parquet, meta)
    else:
        outputs.remove(paths.cycles)
        outputs.remove(paths.cycles_parquet)
    if analysis.road is not None:
        _road(analysis, outputs.path(paths.road))
    else:
        outputs.remove(paths.road)
    _fatigue(analysis, outputs.path(paths.damage), outputs.path(paths.rainflow))


def _cycles(analysis: Analysis, info: contract.InputInfo):
    """The cycles table, with local times beside the UTC ones where a zone was given."""
    table = analysis.cycles.table.arrow(analysis.time_kind)
    zone = info["read"].get("timezone")
    if zone and analysis.time_kind == "timestamp":
        table = contract.with_local_times(table, zone)
    return table


def _fatigue(analysis: Analysis, damage: Path, rainflow: Path) -> None:
    """The log's fatigue files (``<stem>.damage.parquet``, ``<stem>.rainflow.parquet``)."""
    import pyarrow.parquet as pq

    from haulcli.pipeline import fatigue as tally_of

    tally, table = analysis.fatigue, analysis.cycles.table
    block = tally.summary(table.hauled_t())
    meta = {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.version": __version__,
        "haulcli.fatigue": contract.dumps_compact(
            {
                "label": block["label"],
                "curve": block["curve"],
                "equivalent_cycles": block["equivalent_cycles"],
                "range_bin_kn": tally_of.RANGE_BIN_KN,
                "mean_bin_kn": tally_of.MEAN_BIN_KN,
            }
        ),
    }
    rows = tally.damage_table(table.column("cycle"), table.column("start"), analysis.time_kind)
    pq.write_table(rows.replace_schema_metadata(meta), damage, compression="snappy")
    matrix = tally.matrix_table().replace_schema_metadata(meta)
    pq.write_table(matrix, rainflow, compression="snappy")


def _road(analysis: Analysis, target: Path) -> None:
    """The log's road table (``<stem>.road.parquet``)."""
    from haulcli.io.writers import write_road

    road = analysis.road
    assert road is not None  # written for a log with a road tally
    meta = {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.version": __version__,
        "haulcli.location": analysis.location or "distance",
        "haulcli.crs": (analysis.locator.crs if analysis.locator else None) or "",
        "haulcli.segment_m": repr(analysis.options.segment_m),
    }
    write_road(road.table(), target, meta)


def _envelopes(analysis: Analysis, info: contract.InputInfo, target: Path) -> None:
    """The envelopes the figures are drawn from, so reports never re-run the model."""
    from haulcli.pipeline import envelope_file

    log = "stdin" if info["file"] == "-" else Path(info["file"]).name
    data = analysis.envelopes.result().with_meta(log=log, haulcli_version=__version__)
    envelope_file.write(data, target)


def seconds_metadata(analysis: Analysis, info: contract.InputInfo) -> dict[str, str]:
    """The per-second table's provenance, for its Parquet key-value metadata."""
    params = analysis.parameters()
    return {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.parameters": contract.dumps_compact(params),
        "haulcli.input": contract.dumps_compact(
            {"file": info["file"], "content_hash": info.get("content_hash")}
        ),
    }
