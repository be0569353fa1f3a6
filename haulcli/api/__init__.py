"""haulcli as a library: analyze a log, check one, run a fleet's batch, write reports,
compare outputs, read a log, run the two-mass model, from Python.

The functions here are what the command line does, for notebooks and scripts::

    >>> import haulcli
    >>> result = haulcli.analyze("sample_logs/cycle.csv")
    >>> result.seconds.num_rows            # one row per second per strut
    4000
    >>> result.summary["cycles"]["policy"]["verdict"]
    'pass'

A source is a path of any format the readers take (CSV, Parquet, Excel; wide or long
layout), or a pandas or polars DataFrame or a pyarrow Table in any layout the readers
take (written to a temporary Parquet file and read as one, so every alias, unit and
time form a file may hold works the same). The keyword options are the command line's
in snake case (``max_gap``, ``ground_mode``, ``target_payload``, ``units``,
``column_map``, …). The log is read in chunks as the command line reads it: with
``seconds=False`` memory stays flat whatever its length; with ``seconds=True`` the
per-second table is memory-mapped from the Parquet file the analysis wrote.

Each command of the command line is one call here too, one tier: :func:`analyze` (in
memory, or with ``out`` streamed into a folder), :func:`check`, :func:`batch`,
:func:`report`, :func:`simulate`, :func:`sweep`, :func:`sample`, :func:`validate_model`,
:func:`calibrate_ground`, :func:`calibrate_payload`, :func:`fit_truck`, :func:`road`,
:func:`export_profile` ...: the command parses its options, makes the call and prints
what it returns. A module per task holds them (``_analyze``, ``_check``, ``_batch``,
``_report``, ``_road``, ``_simulate``, ``_sample``, ``_calibrate``, ``_model``, and
``_options`` the options every call checks alike).

Bad input raises :class:`haulcli.errors.HaulError` (a log the data stopped:
:class:`AnalysisError`, whose ``problems`` lists every problem as ``haulcli check``
does; a wrong option or option combination: :class:`haulcli.errors.UsageError`, whose
``field`` names the keyword). A keyword no call takes is a ``TypeError`` naming those
it takes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what __getattr__ gives, as a type checker is to see it
    from haulcli.api._analyze import AnalysisError, Result, analyze, logs_to_analyze
    from haulcli.api._batch import BatchPlan, BatchResult, batch, check_executor
    from haulcli.api._calibrate import (
        GroundCalibration,
        PayloadCalibration,
        TruckFitted,
        calibrate_ground,
        calibrate_payload,
        fit_truck,
    )
    from haulcli.api._check import CheckResult, check, read_log
    from haulcli.api._model import ModelValidation, export_profile, validate_model
    from haulcli.api._options import (
        analysis_options,
        check_out,
        find_logs,
        parse_unit,
        read_options,
        to_json,
    )
    from haulcli.api._report import Reports, compare, report, write_workbooks
    from haulcli.api._road import road, road_summary
    from haulcli.api._sample import RouteSample, sample, sample_format, sample_route
    from haulcli.api._simulate import (
        Simulation,
        SweepResult,
        load_from_log,
        road_input,
        simulate,
        sweep,
    )
    from haulcli.fleet import LogResult
    from haulcli.io.columns import PRESSURE_UNITS, RESAMPLE_METHODS
    from haulcli.io.cycle_file import cycle_rows
    from haulcli.io.options import ReadOptions
    from haulcli.io.validation import Problems
    from haulcli.pipeline import Options
    from haulcli.pipeline.simulation import SWEEPS, Road
    from haulcli.reports.fields import field_groups as summary_fields
    from haulcli.synth.scenarios import FAULTS, SCENARIOS

__all__ = [
    "FAULTS",
    "PRESSURE_UNITS",
    "RESAMPLE_METHODS",
    "SCENARIOS",
    "SWEEPS",
    "AnalysisError",
    "BatchPlan",
    "BatchResult",
    "CheckResult",
    "GroundCalibration",
    "ModelValidation",
    "Options",
    "PayloadCalibration",
    "Problems",
    "ReadOptions",
    "Reports",
    "LogResult",
    "Result",
    "Road",
    "RouteSample",
    "Simulation",
    "SweepResult",
    "TruckFitted",
    "analysis_options",
    "analyze",
    "batch",
    "calibrate_ground",
    "calibrate_payload",
    "check",
    "check_executor",
    "check_out",
    "compare",
    "cycle_rows",
    "export_profile",
    "find_logs",
    "fit_truck",
    "load_from_log",
    "logs_to_analyze",
    "parse_unit",
    "read_log",
    "read_options",
    "report",
    "road",
    "road_input",
    "road_summary",
    "sample",
    "sample_format",
    "sample_route",
    "simulate",
    "summary_fields",
    "sweep",
    "to_json",
    "validate_model",
    "write_workbooks",
]

#: The library's calls and their results, each from the module of its task, loaded on
#: first use (so ``import haulcli.api``, and the command line's ``--help``, load no
#: pipeline, numpy or pandas).
_CALLS = {
    "AnalysisError": "haulcli.api._analyze",
    "Result": "haulcli.api._analyze",
    "analyze": "haulcli.api._analyze",
    "logs_to_analyze": "haulcli.api._analyze",
    "BatchPlan": "haulcli.api._batch",
    "BatchResult": "haulcli.api._batch",
    "batch": "haulcli.api._batch",
    "check_executor": "haulcli.api._batch",
    "GroundCalibration": "haulcli.api._calibrate",
    "PayloadCalibration": "haulcli.api._calibrate",
    "TruckFitted": "haulcli.api._calibrate",
    "calibrate_ground": "haulcli.api._calibrate",
    "calibrate_payload": "haulcli.api._calibrate",
    "fit_truck": "haulcli.api._calibrate",
    "CheckResult": "haulcli.api._check",
    "check": "haulcli.api._check",
    "read_log": "haulcli.api._check",
    "ModelValidation": "haulcli.api._model",
    "export_profile": "haulcli.api._model",
    "validate_model": "haulcli.api._model",
    "analysis_options": "haulcli.api._options",
    "check_out": "haulcli.api._options",
    "find_logs": "haulcli.api._options",
    "parse_unit": "haulcli.api._options",
    "read_options": "haulcli.api._options",
    "to_json": "haulcli.api._options",
    "Reports": "haulcli.api._report",
    "compare": "haulcli.api._report",
    "report": "haulcli.api._report",
    "write_workbooks": "haulcli.api._report",
    "road": "haulcli.api._road",
    "road_summary": "haulcli.api._road",
    "RouteSample": "haulcli.api._sample",
    "sample": "haulcli.api._sample",
    "sample_format": "haulcli.api._sample",
    "sample_route": "haulcli.api._sample",
    "Simulation": "haulcli.api._simulate",
    "SweepResult": "haulcli.api._simulate",
    "load_from_log": "haulcli.api._simulate",
    "road_input": "haulcli.api._simulate",
    "simulate": "haulcli.api._simulate",
    "sweep": "haulcli.api._simulate",
}

#: Names this module gives from the rooms that hold them, loaded on first use (so
#: ``import haulcli.api`` stays light): the option types, and the values options take.
_LAZY = {
    "ReadOptions": ("haulcli.io.options", "ReadOptions"),
    "Options": ("haulcli.pipeline", "Options"),
    "Problems": ("haulcli.io.validation", "Problems"),
    "LogResult": ("haulcli.fleet", "LogResult"),
    "PRESSURE_UNITS": ("haulcli.io.columns", "PRESSURE_UNITS"),
    "RESAMPLE_METHODS": ("haulcli.io.columns", "RESAMPLE_METHODS"),
    "FAULTS": ("haulcli.synth.scenarios", "FAULTS"),
    "SCENARIOS": ("haulcli.synth.scenarios", "SCENARIOS"),
    "SWEEPS": ("haulcli.pipeline.simulation", "SWEEPS"),
    "Road": ("haulcli.pipeline.simulation", "Road"),
    "summary_fields": ("haulcli.reports.fields", "field_groups"),
    "cycle_rows": ("haulcli.io.cycle_file", "cycle_rows"),
}


def __getattr__(name: str) -> Any:
    """The names of :data:`_LAZY`, imported where they live on first use:

    - ``ReadOptions`` (:class:`haulcli.io.options.ReadOptions`): how a log is read, checked;
      made from keywords by :func:`read_options`.
    - ``Options`` (:class:`haulcli.pipeline.Options`): how a log is analyzed, checked;
      made from keywords by :func:`analysis_options`.
    - ``Problems``: every problem found in one log (``listed``, ``errors``,
      ``warnings``, ``counts``, ``file``).
    - ``PRESSURE_UNITS``, ``RESAMPLE_METHODS``: the pressure units the readers convert
      and the ways a faster log is reduced to 1 Hz (the ``units`` and ``resample``
      options).
    - ``FAULTS``, ``SCENARIOS``: the faults and scenarios :func:`sample` takes.
    - ``SWEEPS``: what :func:`sweep` varies, with its unit and tolerance.
    - ``Road``: a road input (:func:`road_input`): its ``description`` and ``duration``.
    - ``summary_fields(summary)``: the per-position quantities of an analyzed log's
      summary in their groups, each with its label, unit and format, as the reports
      show them.
    - ``cycle_rows(summary, outputs, limit)``: an analyzed log's cycle rows as dicts,
      read back from its cycles file.
    """
    import importlib

    if name in _CALLS:
        value = getattr(importlib.import_module(_CALLS[name]), name)
    elif name in _LAZY:
        module, attribute = _LAZY[name]
        value = getattr(importlib.import_module(module), attribute)
    else:
        raise AttributeError(f"module 'haulcli.api' has no attribute {name!r}")
    globals()[name] = value  # found here from now on, without this call
    return value
