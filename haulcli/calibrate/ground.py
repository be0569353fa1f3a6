"""A user's own ground: fit the Burgers parameters to surveyed rut depths or strains.

Measurements are seconds of logs the user has, each with a position and a measured
``rut_depth_m`` (the permanent part: it determines η2 alone) or ``ground_strain_total``
(elastic + delayed + permanent: it can also determine E2 and η1). The logs are read and
screened once; each trial set of parameters then runs the oil-sand model over the same
seconds (:class:`~haulcli.pipeline.Analysis`, the same code ``analyze`` runs), and
:func:`scipy.optimize.least_squares` fits the parameters, bounded to physical values,
in log space on relative residuals. Standard errors come from the Jacobian at the
solution. A set of measurements that cannot determine a parameter is refused; a fit
that leaves a large residual (:data:`WARN_RMS_RELATIVE`) or a standard error comparable
to its value (:data:`WARN_RELATIVE_ERROR`) is kept, with a warning that says so.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from haulcli.errors import HaulError, UsageError
from haulcli.io.times import parse_time
from haulcli.pipeline import Analysis, Options
from haulcli.profiles import POSITIONS, Ground, Truck

if TYPE_CHECKING:  # the readers load when a log is read
    from haulcli.io.options import ReadOptions

#: What a measurement may give, and which parameters it can determine.
MEASURED = {
    "rut_depth_m": ("maxwell_viscosity",),
    "ground_strain_total": ("maxwell_viscosity", "maxwell_modulus", "kelvin_viscosity"),
}
#: Parameters that can be fitted: (ground field, unit, physical bounds in that unit).
FITTABLE = {
    "maxwell_viscosity": ("mpa_s", (10.0, 1.0e6)),
    "maxwell_modulus": ("mpa", (0.1, 1.0e4)),
    "kelvin_viscosity": ("mpa_s", (1.0, 1.0e6)),
}
#: A Jacobian whose columns are this close to dependent cannot tell the parameters apart.
MAX_CONDITION = 1.0e8
#: A fit whose rms relative residual is above this does not describe the measurements:
#: the model and they disagree by more than a survey's scatter (a rut depth to ~10-20 %).
WARN_RMS_RELATIVE = 0.25
#: A fitted parameter whose standard error is above this share of its value is not
#: determined by the measurements (its ±2 standard error band spans its own size).
WARN_RELATIVE_ERROR = 0.5


@dataclass(frozen=True)
class Measurement:
    """One surveyed value: which log, when, where, what and how much."""

    log: str
    time: str
    position: str
    kind: str
    value: float
    line: int


@dataclass(frozen=True)
class Fit:
    """The fitted ground and how well it fits."""

    ground: Ground
    parameters: dict
    """Fitted parameter name to (value, standard error) in the profile's unit."""
    residuals: list[dict]
    """Per measurement: log, time, position, kind, measured, modelled, relative residual."""
    rms_relative: float
    warnings: list[str] = dataclasses.field(default_factory=list)
    """What makes the fit doubtful (:func:`fit_warnings`); empty for a good fit."""

    def as_dict(self) -> dict:
        return {
            "ground": self.ground.name,
            "measurements": len(self.residuals),
            "parameters": {
                name: {"value": v, "standard_error": se}
                for name, (v, se) in self.parameters.items()
            },
            "rms_relative_residual": self.rms_relative,
            "warnings": self.warnings,
            "residuals": self.residuals,
        }


def read_measurements(path, logs: list[str]) -> list[Measurement]:
    """Read ``MEASURED.csv``: columns ``log`` (optional with one log), ``time``,
    ``position`` and one of :data:`MEASURED`; one line per measurement.

    Raises
    ------
    HaulError
        The file cannot be read, a column is missing, or a value is not usable.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise HaulError(f"{path}: cannot read the measurements: {exc}") from None
    names = {Path(log).name: log for log in logs} | {Path(log).stem: log for log in logs}
    out = []
    for line, row in enumerate(rows, start=2):
        kinds = [k for k in MEASURED if (row.get(k) or "").strip()]
        if len(kinds) != 1 or not row.get("time") or not row.get("position"):
            raise HaulError(f"{path}:{line}: give time, position and one of {', '.join(MEASURED)}")
        log = (row.get("log") or "").strip()
        if not log and len(logs) == 1:
            log = logs[0]
        if log not in names.values():
            log = names.get(log, "")
        if not log:
            raise HaulError(f"{path}:{line}: log {row.get('log')!r} is not one of the logs given")
        position = row["position"].strip().upper()
        if position not in POSITIONS:
            raise HaulError(
                f"{path}:{line}: position {row['position']!r} is not one of LF RF LR RR"
            )
        try:
            value = float(row[kinds[0]])
        except ValueError:
            raise HaulError(
                f"{path}:{line}: {kinds[0]} {row[kinds[0]]!r} is not a number"
            ) from None
        if not value > 0 or not math.isfinite(value):
            raise HaulError(f"{path}:{line}: {kinds[0]} must be > 0")
        out.append(Measurement(log, row["time"].strip(), position, kinds[0], value, line))
    if not out:
        raise HaulError(f"{path}: no measurements")
    return out


class _LogCache:
    """One log read and screened once; replayed through the model for each trial."""

    def __init__(self, path: str, truck: Truck, options: Options, read: ReadOptions):
        from haulcli.io.readers import LogReader
        from haulcli.io.validation import Problems, Screen

        self.path, self.truck, self.options = path, truck, options
        problems = Problems(path, strict=read.strict)
        try:
            reader = LogReader(
                path,
                problems,
                read.units,
                read.column_map,
                read.machine,
                **read.reader_options(),
            )
        except UsageError:
            raise
        except HaulError as exc:
            raise HaulError(f"{path}: cannot read the log: {_without(exc, path)}") from None
        try:
            time_kind, self.has_speed = reader.time_kind, "speed" in reader.channels
            screen = Screen(
                problems,
                options.max_gap,
                reader.columns,
                read.max_bad_fraction,
                read.keep_glitches,
            )
            try:
                self.chunks = [(chunk, screen(chunk)) for chunk in reader.chunks()]
                screen.finish(reader.units)
            except HaulError:
                pass  # the reader recorded the problem before it stopped
        finally:
            reader.close()
        if problems.errors:
            errors = [p for p in problems.listed if p.severity == "error"]
            first = errors[0].message if errors else "haulcli check lists them"
            raise HaulError(f"{path}: the data stopped the analysis ({first})")
        if time_kind is None:  # no usable time in the whole log: no chunk came
            raise HaulError(f"{path}: the data stopped the analysis (no usable time)")
        self.time_kind: str = time_kind

    def values(self, ground: Ground, wanted: list[tuple[float, str]], columns) -> np.ndarray:
        """The model's ``columns`` at each (log seconds, position) in ``wanted``."""
        # Without the cycle columns every chunk gives its own rows at once.
        options = dataclasses.replace(self.options, ground_profile=ground, cycle_columns=False)
        analysis = Analysis(self.truck, options, self.time_kind, self.has_speed)
        found = np.full((len(wanted), len(columns)), np.nan)
        index: dict[tuple, list[int]] = {}
        for i, (s, p) in enumerate(wanted):
            index.setdefault((round(s), p), []).append(i)
        for chunk, screened in self.chunks:
            table = analysis.process(chunk, screened)
            assert table is not None  # no cycle columns: no row is held back
            seconds = _seconds(table.column("time"))
            positions = table.column("position").to_numpy(zero_copy_only=False)
            for row in np.flatnonzero(np.isin(np.round(seconds), [s for s, _ in index])):
                key = (round(seconds[row]), positions[row])
                for i in index.get(key, ()):
                    for k, name in enumerate(columns):
                        found[i, k] = table.column(name)[row].as_py()
        return found


def _without(exc: HaulError, path: str) -> str:
    """A reader's message without the file name it starts with."""
    return str(exc).removeprefix(f"{path}: ")


def _seconds(column) -> np.ndarray:
    import pyarrow as pa

    if pa.types.is_timestamp(column.type):
        return column.cast(pa.int64()).to_numpy() / 1000.0
    return column.to_numpy()


def _check_identifiable(measurements: list[Measurement], fit: tuple[str, ...]) -> None:
    kinds = {m.kind for m in measurements}
    for name in fit:
        if name not in FITTABLE:
            raise UsageError(f"fit {name!r}: expected some of {', '.join(FITTABLE)}", field="fit")
        if not any(name in MEASURED[k] for k in kinds):
            raise UsageError(
                f"fit {name}: rut depths (the permanent strain) depend on maxwell_viscosity "
                "alone; measure ground_strain_total to fit the moduli and kelvin_viscosity",
                field="fit",
            )
    if len(measurements) < len(fit) + 1:
        raise UsageError(
            f"{len(measurements)} measurements cannot determine {len(fit)} parameters with a "
            f"standard error: give at least {len(fit) + 1}"
        )


def fit_ground(
    measurements: list[Measurement],
    truck: Truck,
    base: Ground,
    options: Options,
    fit: tuple[str, ...] = ("maxwell_viscosity",),
    name: str = "calibrated-ground",
    read: ReadOptions | None = None,
) -> Fit:
    """Fit the ``fit`` parameters of ``base`` to the measurements on their logs, read
    with ``read`` (units, column map, time options ... as ``analyze`` reads them).

    Raises
    ------
    UsageError
        The measurements cannot determine a parameter: too few of them, the wrong kind
        (rut depths for a modulus), or all at one stress and time so that two parameters
        cannot be told apart.
    HaulError
        A log cannot be read, or a measured second is not in its log.
    """
    from scipy.optimize import least_squares

    from haulcli.io.options import ReadOptions

    read = read if read is not None else ReadOptions()
    _check_identifiable(measurements, fit)
    logs = dict.fromkeys(m.log for m in measurements)
    caches = {log: _LogCache(log, truck, options, read) for log in logs}
    wanted = {
        log: [
            (parse_time(m.time, caches[log].time_kind, f"line {m.line}: time"), m.position)
            for m in measurements
            if m.log == log
        ]
        for log in caches
    }
    measured = np.array([m.value for m in measurements])
    columns = [m.kind for m in measurements]

    def model(ground: Ground) -> np.ndarray:
        out = np.empty(len(measurements))
        for log, cache in caches.items():
            picks = [i for i, m in enumerate(measurements) if m.log == log]
            values = cache.values(ground, wanted[log], sorted(set(columns)))
            names = sorted(set(columns))
            for row, i in enumerate(picks):
                out[i] = values[row, names.index(columns[i])]
        return out

    def trial(x) -> Ground:
        changes: dict[str, Any] = {
            f"{p}_{FITTABLE[p][0]}": float(np.exp(v)) for p, v in zip(fit, x, strict=True)
        }
        return dataclasses.replace(base, **changes)

    start = model(base)
    missing = [measurements[i] for i in np.flatnonzero(~np.isfinite(start))]
    if missing:
        m = missing[0]
        raise HaulError(
            f"{m.log}: no usable {m.position} second at {m.time} (measurement line {m.line})"
        )
    _check_stress_spread(caches, wanted, fit, base)
    guess = [math.log(getattr(base, f"{p}_{FITTABLE[p][0]}")) for p in fit]
    low = [math.log(FITTABLE[p][1][0]) for p in fit]
    high = [math.log(FITTABLE[p][1][1]) for p in fit]
    x0 = np.clip(guess, np.array(low) + 1e-9, np.array(high) - 1e-9)
    result = least_squares(lambda x: model(trial(x)) / measured - 1.0, x0, bounds=(low, high))
    return _report(result, fit, trial, model, measurements, measured, name)


def _check_stress_spread(caches, wanted, fit, base: Ground) -> None:
    """Two or more parameters need measurements at more than one stress or duration."""
    if len(fit) < 2:
        return
    stresses, times = [], []
    for log, cache in caches.items():
        values = cache.values(base, wanted[log], ["ground_stress_kpa"])
        stresses += list(values[:, 0])
        times += [s for s, _ in wanted[log]]
    spread = np.ptp(stresses) / max(np.mean(np.abs(stresses)), 1e-12)
    if spread < 1e-6 and len(set(times)) < 2:
        raise UsageError(
            "every measurement is at one stress and one time: "
            f"{', '.join(fit)} cannot be told apart; measure at other seconds or positions"
        )


def _report(result, fit, trial, model, measurements, measured, name) -> Fit:
    jacobian = np.atleast_2d(result.jac)
    singular = np.linalg.svd(jacobian, compute_uv=False)
    if singular.min() <= 0 or singular.max() / singular.min() > MAX_CONDITION:
        raise UsageError(
            f"the measurements cannot determine {', '.join(fit)} separately (the fit is flat "
            "along a combination of them): measure at other stresses or durations"
        )
    dof = max(len(measured) - len(fit), 1)
    variance = float(np.sum(result.fun**2)) / dof
    covariance = np.linalg.inv(jacobian.T @ jacobian) * variance
    fitted = trial(result.x)
    parameters = {}
    for k, p in enumerate(fit):
        value = float(np.exp(result.x[k]))
        parameters[f"{p}_{FITTABLE[p][0]}"] = (value, value * math.sqrt(covariance[k, k]))
    ground = _with_bands(fitted, parameters, name, len(measured))
    modelled = model(fitted)
    residuals = [
        {
            "log": m.log,
            "time": m.time,
            "position": m.position,
            "kind": m.kind,
            "measured": m.value,
            "modelled": float(v),
            "relative_residual": float(v / m.value - 1.0),
        }
        for m, v in zip(measurements, modelled, strict=True)
    ]
    rms = float(np.sqrt(np.mean((modelled / measured - 1.0) ** 2)))
    return Fit(ground, parameters, residuals, rms, fit_warnings(parameters, rms))


def fit_warnings(parameters: dict, rms_relative: float) -> list[str]:
    """Why a fit is doubtful, one sentence each: an rms relative residual above
    :data:`WARN_RMS_RELATIVE`, a standard error above :data:`WARN_RELATIVE_ERROR` of its
    parameter's value. Empty for a fit that describes its measurements."""
    warnings = []
    if rms_relative > WARN_RMS_RELATIVE:
        warnings.append(
            f"the fit leaves an rms relative residual of {rms_relative:.0%} (above "
            f"{WARN_RMS_RELATIVE:.0%}): the model does not describe these measurements; "
            "check their times, positions and logs, and look at the residuals (--json)"
        )
    for field, (value, error) in parameters.items():
        if error > WARN_RELATIVE_ERROR * value:
            warnings.append(
                f"{field} {value:.4g} has a standard error of {error:.3g} "
                f"({error / value:.0%} of its value): the measurements do not determine it; "
                "measure more seconds, at other loads and durations"
            )
    return warnings


def _with_bands(ground: Ground, parameters: dict, name: str, count: int) -> Ground:
    """The fitted ground with a band of ±2 standard errors on each fitted parameter."""
    changes: dict[str, Any] = {"name": name, "source": ""}
    for field, (value, error) in parameters.items():
        stem, _, unit = field.rpartition("_mpa")
        unit = "mpa" + unit
        changes[f"{stem}_low_{unit}"] = max(value - 2.0 * error, value * 1e-3)
        changes[f"{stem}_high_{unit}"] = value + 2.0 * error
    fitted = ", ".join(parameters)
    changes["description"] = f"calibrated from {count} measurements ({fitted} fitted)"
    changes["reference"] = (
        f"haulcli calibrate-ground on the user's measurements, from {ground.name}; "
        "ranges are the fit's ±2 standard errors"
    )
    return dataclasses.replace(ground, **changes)
