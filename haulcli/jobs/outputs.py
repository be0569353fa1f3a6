"""A finished analysis's outputs: the events, envelopes, cycles, road, damage and
rainflow tables written into the set, and the summary of them."""

from __future__ import annotations

from pathlib import Path

from haulcli import __version__, contract
from haulcli.io.validation import (
    Problems,
)
from haulcli.io.writers import (
    rounded,
    table_csv,
    write_cycles,
)
from haulcli.jobs.reading import problem_dicts
from haulcli.pipeline import Analysis


def analyzed_summary(analysis, info, quality, problems, paths, outputs) -> contract.Summary:
    """The summary of an analyzed log; events and cycles into the set of outputs."""
    info["first"] = contract.format_time(analysis.first_seconds, analysis.time_kind)
    info["last"] = contract.format_time(analysis.last_seconds, analysis.time_kind)
    quality["restarts"] = analysis.restarts
    if analysis.oilsand:
        quality["standing_seconds"] = analysis.standing_seconds
    table = analysis.event_table()
    outputs.path(paths.events).write_bytes(table_csv(rounded(table)))
    events = table.to_pylist()
    _envelopes(analysis, info, outputs.path(paths.envelopes))
    cycles = analysis.cycles.summary(analysis.time_kind)
    if cycles["count"]:  # the rows go to the cycles files only, never into the summary
        quality["cycles"] = cycles["count"]
        meta = {
            "haulcli.schema_version": str(contract.SCHEMA_VERSION),
            "haulcli.damage_label": analysis.truck.fatigue.label,
        }
        table = analysis.cycles.table.arrow(analysis.time_kind)
        zone = info["read"].get("timezone")
        if zone and analysis.time_kind == "timestamp":  # local times beside the UTC ones
            table = contract.with_local_times(table, zone)
        write_cycles(
            table,
            outputs.path(paths.cycles),
            outputs.path(paths.cycles_parquet),
            meta,
        )
    else:
        outputs.remove(paths.cycles)
        outputs.remove(paths.cycles_parquet)
    if analysis.road is not None:
        _road(analysis, problems, quality, outputs.path(paths.road))
    else:
        outputs.remove(paths.road)
    fatigue = _fatigue(analysis, outputs.path(paths.damage), outputs.path(paths.rainflow))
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


def _fatigue(analysis: Analysis, damage: Path, rainflow: Path) -> contract.FatigueSummary:
    """The log's fatigue files (``<stem>.damage.parquet``, ``<stem>.rainflow.parquet``)
    and the summary's ``fatigue`` block."""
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
    return block


def _road(analysis: Analysis, problems: Problems, quality, target: Path) -> None:
    """The log's road table (``<stem>.road.parquet``) and its unplaced seconds."""
    from haulcli.io.writers import write_road

    road = analysis.road
    assert road is not None  # written for a log with a road tally
    if analysis.locator is not None:  # the warning is the screen's (_run)
        quality["unplaced_seconds"] = analysis.locator.unplaced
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
