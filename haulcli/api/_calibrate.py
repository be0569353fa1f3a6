"""A ground profile fitted to measured ruts or strains; a truck's payload calibration
and its struts fitted to its own logs."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from haulcli.contract import DEFAULT_MAX_GAP
from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    from haulcli.io.options import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck


def calibrate_ground(
    measured: str | os.PathLike[str],
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    ground: Ground,
    options: Options,
    read: ReadOptions,
    fit: Iterable[str] = ("maxwell_viscosity",),
    name: str = "calibrated-ground",
) -> GroundCalibration:
    """Fit the Burgers parameters ``fit`` of ``ground`` to the rut depths or ground
    strains surveyed on ``logs`` (``measured``, a CSV: log, time, position and
    ``rut_depth_m`` or ``ground_strain_total``) as ``haulcli calibrate-ground`` does,
    and write the fitted ground profile (TOML, atomically) into ``out``.

    Parameters
    ----------
    measured : str or os.PathLike
        The measurements.
    logs : iterable of str
        The logs they were made on, read with ``read`` as :func:`analyze` reads them.
    out : str or os.PathLike
        The ground profile file to write.
    truck, ground : Truck, Ground
        The truck, and the ground profile whose other values the fit keeps.
    options : Options
        How the logs are analyzed (oil sand: :func:`analysis_options`).
    fit : iterable of str
        ``maxwell_viscosity``, ``maxwell_modulus``, ``kelvin_viscosity``.
    name : str
        The fitted profile's name.

    Returns
    -------
    GroundCalibration
        The fit (``ground``, ``parameters``, ``residuals``, ``rms_relative``,
        ``warnings``, ``as_dict()``; a fit the measurements determine poorly is written
        with a warning) and the file ``written``.

    Raises
    ------
    haulcli.errors.UsageError
        The measurements cannot determine the parameters asked for.
    haulcli.errors.HaulError
        A log or the measurements cannot be read; ``out`` cannot be written (``field``
        ``out``).
    """
    from haulcli.calibrate.ground import fit_ground, read_measurements
    from haulcli.errors import os_reason
    from haulcli.io.writers import write_text
    from haulcli.profiles.ground import ground_toml

    measurements = read_measurements(measured, list(logs))
    result = fit_ground(measurements, truck, ground, options, tuple(fit), name, read)
    comment = f"{result.ground.description}; written by haulcli calibrate-ground"
    target = Path(out)
    try:
        write_text(target, ground_toml(result.ground, comment))
    except OSError as exc:
        raise HaulError(f"out {target}: cannot write it ({os_reason(exc)})", field="out") from None
    return GroundCalibration(result, target)


@dataclass
class GroundCalibration:
    """What :func:`calibrate_ground` fitted and wrote.

    Attributes
    ----------
    fit : haulcli.calibrate.ground.Fit
        The fitted ``ground``, its ``parameters`` (name to value and standard error),
        ``residuals``, ``rms_relative`` and ``warnings``.
    written : pathlib.Path
        The ground profile written.
    """

    fit: Any
    written: Path


@dataclass
class PayloadCalibration:
    """What :func:`calibrate_payload` fitted and wrote.

    Attributes
    ----------
    calibration : haulcli.calibrate.payload.Calibration
        The calibrated ``truck``, the ``fit`` (factor, standard error, spreads, loads
        used and rejected, the per-axle model), what it was fitted ``against``, the
        ``outliers`` and the ``tickets_not_used``.
    written : pathlib.Path
        The truck profile written.
    """

    calibration: Any
    written: Path


def calibrate_payload(
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    read: ReadOptions,
    weighbridge: str | os.PathLike[str] | None = None,
    name: str | None = None,
    truck_id_from: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    on_log: Callable[[str], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> PayloadCalibration:
    """Fit the truck profile's ``payload_calibration`` to the logs' whole cycles as
    ``haulcli calibrate-payload`` does (against the on-board payload channel, or with
    ``weighbridge`` the tickets of that CSV), and write the calibrated profile (TOML,
    atomically) into ``out``.

    Parameters
    ----------
    logs : iterable of str
        The log files (:func:`find_logs`), analyzed at calibration 1, nothing written.
    out : str or os.PathLike
        The truck profile file to write.
    truck : Truck
        The profile the calibrated one copies.
    read : ReadOptions
        How the logs are read (:func:`read_options`).
    weighbridge : str, os.PathLike or None
        Weighbridge tickets: time, tonnes, and truck for the logs of several trucks.
    name : str or None
        The calibrated profile's name (default ``<truck>-calibrated``).
    truck_id_from : str or None
        A pattern whose first group is a log's truck id in its file name.
    max_gap : float
        Gaps longer than this restart the models with memory. [s]
    on_log : callable or None
        Called with each log's path before it is analyzed.
    progress : callable or None
        Called with the rows of each chunk done.

    Raises
    ------
    haulcli.errors.UsageError
        A wrong option (``out`` a folder ...); fewer than 3 cycles to fit; a log without
        the on-board channel it is calibrated against.
    haulcli.errors.HaulError
        A log or the tickets cannot be read; the profile cannot be written.
    """
    from haulcli.calibrate.payload import fit_payload, log_cycles, read_tickets
    from haulcli.errors import UsageError, os_reason
    from haulcli.fleet.worker import truck_id_pattern
    from haulcli.io.writers import write_text
    from haulcli.pipeline import Options
    from haulcli.profiles.truck import truck_toml

    pattern = truck_id_pattern(truck_id_from)
    options = Options(max_gap=max_gap)
    target = Path(out)
    if target.is_dir():
        raise UsageError(f"out {target}: is a folder; give the profile file to write", field="out")
    tickets = read_tickets(weighbridge, read.timezone) if weighbridge is not None else None
    cycles = []
    for path in logs:
        if on_log is not None:
            on_log(path)
        cycles.append(log_cycles(path, truck, options, read, pattern, progress))
    against = str(weighbridge) if weighbridge else None
    result = fit_payload(cycles, truck, tickets, against, name)
    try:
        write_text(target, truck_toml(result.truck, result.comment()))
    except OSError as exc:
        raise HaulError(f"cannot write {target} ({os_reason(exc)}); nothing was written") from None
    return PayloadCalibration(result, target)


@dataclass
class TruckFitted:
    """What :func:`fit_truck` fitted and wrote.

    Attributes
    ----------
    fit : haulcli.calibrate.truck.TruckFit
        The fitted ``truck``, each fitted ``values`` (value, standard error, basis), the
        ``logs`` used and ``skipped``, the ``refinement`` against a reference.
    written : pathlib.Path
        The truck profile written.
    """

    fit: Any
    written: Path


def fit_truck(
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    read: ReadOptions,
    weighbridge: str | os.PathLike[str] | None = None,
    name: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    on_log: Callable[[str], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> TruckFitted:
    """Fit a truck's struts to its own logs as ``haulcli fit-truck`` does (the tare per
    strut, the area per axle from the model's published weights, refined against the
    on-board payload channel or ``weighbridge`` tickets where there are any:
    :mod:`haulcli.calibrate.truck`), and write the fitted profile (TOML, atomically) into
    ``out``.

    Raises
    ------
    haulcli.errors.UsageError
        ``out`` a folder; a profile without published weights; no log with a standing
        empty truck.
    haulcli.errors.HaulError
        A log or the tickets cannot be read; the profile cannot be written.
    """
    from haulcli.calibrate.payload import read_tickets
    from haulcli.calibrate.truck import fit_truck as fit
    from haulcli.errors import UsageError, os_reason
    from haulcli.io.writers import write_text
    from haulcli.pipeline import Options
    from haulcli.profiles.truck import truck_toml

    target = Path(out)
    if target.is_dir():
        raise UsageError(f"out {target}: is a folder; give the profile file to write", field="out")
    tickets = read_tickets(weighbridge, read.timezone) if weighbridge is not None else None
    against = str(weighbridge) if weighbridge else None
    result = fit(
        list(logs), truck, Options(max_gap=max_gap), read, tickets, against, name, on_log, progress
    )
    try:
        write_text(target, truck_toml(result.truck, result.comment()))
    except OSError as exc:
        raise HaulError(f"cannot write {target} ({os_reason(exc)}); nothing was written") from None
    return TruckFitted(result, target)
