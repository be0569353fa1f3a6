"""The payload calibration factor fitted to a reference: pure functions over numbers.

The strut payload of a cycle, ``Σ(F − F_empty)/g``, is only as good as the profile's
cylinder areas and empty forces; a factor ``c`` with ``c × strut ≈ reference`` over
many loads (the on-board payload system's reading, or weighbridge tickets) calibrates
it. :func:`fit_factor` fits it robustly: a first estimate from the median ratio, the
loads whose relative residual is further than :data:`OUTLIER_LIMIT` robust standard
deviations (1.4826 × the median absolute deviation) from the others left out (and
returned, to be named), then least squares through the origin on the rest. It also
fits one factor per axle, ``reference ≈ c_f × front + c_r × rear``, and says whether
that model fits significantly better (:class:`PerAxle`).

:class:`~haulcli.pipeline.cycles.table.CycleTable` uses it for ``analyze
--payload-calibration onboard``; :mod:`haulcli.calibrate.payload` for ``haulcli
calibrate-payload``. Nothing here reads files or keeps state; scipy loads only for the
per-axle test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haulcli.errors import UsageError

#: Loads needed for a factor with a standard error (and left after the outliers).
MIN_CYCLES = 3
#: Loads needed for the per-axle test (two parameters, and residual degrees of freedom).
MIN_PER_AXLE_CYCLES = 4
#: A load whose relative residual is further than this many robust standard deviations
#: from the median is an outlier. [-]
OUTLIER_LIMIT = 3.5
#: Median absolute deviation to standard deviation, for normal errors. [-]
MAD_SCALE = 1.4826
#: The robust standard deviation is taken as at least this (a relative residual), so
#: loads that agree to rounding do not make a 0.01 % difference an outlier. [-]
MIN_SPREAD = 1e-4
#: Significance level of the per-axle F-test. [-]
PER_AXLE_ALPHA = 0.01
#: The per-axle factors must also differ by more than this many standard errors. [-]
PER_AXLE_SIGMAS = 2.0


@dataclass(frozen=True)
class PerAxle:
    """The two-factor model ``reference ≈ c_f × front + c_r × rear`` against one factor.

    Attributes
    ----------
    front_factor, rear_factor : float
        ``c_f`` and ``c_r``, least squares on the loads the one-factor fit used. [-]
    front_standard_error, rear_standard_error : float
        Their standard errors. [-]
    difference, difference_standard_error : float
        ``c_f − c_r`` and its standard error (with the covariance of the two). [-]
    f_statistic, p_value : float
        F-test of the two-factor model against the one-factor model (1 and n − 2
        degrees of freedom); ``f_statistic`` equals (difference / its standard error)².
    significant : bool
        ``p_value`` below :data:`PER_AXLE_ALPHA`.
    beyond_sigmas : bool
        ``|c_f − c_r|`` beyond :data:`PER_AXLE_SIGMAS` standard errors.
    warranted : bool
        Both: one factor per axle is warranted.
    """

    front_factor: float
    rear_factor: float
    front_standard_error: float
    rear_standard_error: float
    difference: float
    difference_standard_error: float
    f_statistic: float
    p_value: float
    significant: bool
    beyond_sigmas: bool
    warranted: bool

    @property
    def verdict(self) -> str:
        """One sentence: whether a per-axle factor is warranted, and which test says so."""
        sigmas = (
            abs(self.difference) / self.difference_standard_error
            if self.difference_standard_error > 0
            else math.inf
        )
        tests = (
            f"F = {self.f_statistic:.3g}, p = {self.p_value:.2g} "
            f"({'below' if self.significant else 'not below'} {PER_AXLE_ALPHA:g}); "
            f"|c_f − c_r| = {abs(self.difference):.4f} is {sigmas:.3g} standard errors "
            f"({'beyond' if self.beyond_sigmas else 'within'} {PER_AXLE_SIGMAS:g})"
        )
        if self.warranted:
            return f"a per-axle factor is warranted: {tests}"
        return f"one factor suffices: {tests}"

    def as_dict(self) -> dict:
        return {
            "front_factor": self.front_factor,
            "front_standard_error": self.front_standard_error,
            "rear_factor": self.rear_factor,
            "rear_standard_error": self.rear_standard_error,
            "difference": self.difference,
            "difference_standard_error": self.difference_standard_error,
            "f_statistic": self.f_statistic,
            "p_value": self.p_value,
            "significant": self.significant,
            "beyond_sigmas": self.beyond_sigmas,
            "warranted": self.warranted,
            "verdict": self.verdict,
        }


@dataclass(frozen=True)
class PayloadFit:
    """A fitted payload calibration factor and how well it fits.

    Attributes
    ----------
    factor : float
        ``c``: least squares through the origin of the reference on the strut payload,
        over the loads used. [-]
    standard_error : float
        Its standard error. [-]
    median_ratio : float
        The first estimate, the median of reference / strut over every load. [-]
    robust_spread_pct : float
        1.4826 × the median absolute deviation of the used loads' relative residuals. [%]
    rms_spread_pct : float
        Root mean square of the used loads' relative residuals. [%]
    used : int
        Loads the factor was fitted to.
    rejected : tuple of int
        Indices (into the arrays given) of the loads left out as outliers.
    residual_pct : ndarray
        Per load given, ``100 (c × strut − reference) / reference`` with the fitted
        factor (NaN where a load had no usable pair). [%]
    per_axle : PerAxle or None
        The per-axle model, where front and rear parts were given and enough loads used.
    per_axle_note : str or None
        Why there is no per-axle model (None where there is one).
    """

    factor: float
    standard_error: float
    median_ratio: float
    robust_spread_pct: float
    rms_spread_pct: float
    used: int
    rejected: tuple[int, ...]
    residual_pct: np.ndarray
    per_axle: PerAxle | None = None
    per_axle_note: str | None = None

    def as_dict(self) -> dict:
        """The fit as JSON-ready values (no per-load arrays)."""
        return {
            "factor": self.factor,
            "standard_error": self.standard_error,
            "median_ratio": self.median_ratio,
            "robust_spread_pct": self.robust_spread_pct,
            "rms_spread_pct": self.rms_spread_pct,
            "used": self.used,
            "rejected": len(self.rejected),
            "per_axle": self.per_axle.as_dict() if self.per_axle is not None else None,
            "per_axle_note": self.per_axle_note,
        }


def _robust_sd(values: np.ndarray) -> tuple[float, float]:
    """Median and robust standard deviation (1.4826 × MAD) of ``values``."""
    median = float(np.median(values))
    return median, MAD_SCALE * float(np.median(np.abs(values - median)))


def fit_factor(strut, reference, front=None, rear=None) -> PayloadFit:
    """The factor ``c`` with ``c × strut ≈ reference``, fitted robustly.

    Parameters
    ----------
    strut : array_like
        Strut payload per load, at calibration 1 (``Σ(F − F_empty)/g``). [t]
    reference : array_like
        The reference per load: on-board payload or weighbridge tonnes. [t]
    front, rear : array_like, optional
        The strut payload's parts on the front and on the rear struts, for the
        per-axle model. [t]

    Returns
    -------
    PayloadFit
        Loads with a non-finite or non-positive strut payload or reference take no
        part (their residual is NaN; they are neither used nor rejected).

    Raises
    ------
    UsageError
        Fewer than :data:`MIN_CYCLES` usable loads, or fewer left after the outliers.

    Examples
    --------
    >>> fit = fit_factor([300.0, 320.0, 340.0, 310.0], [240.0, 256.0, 272.0, 248.0])
    >>> round(fit.factor, 6), fit.used, fit.rejected
    (0.8, 4, ())
    """
    x = np.asarray(strut, dtype=float)
    y = np.asarray(reference, dtype=float)
    with np.errstate(invalid="ignore"):
        usable = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    count = int(usable.sum())
    if count < MIN_CYCLES:
        raise UsageError(
            f"{count} load{'' if count == 1 else 's'} with both a strut payload and a "
            f"reference: at least {MIN_CYCLES} are needed to fit a factor with a standard error"
        )
    median_ratio = float(np.median(y[usable] / x[usable]))
    relative = np.full(len(x), np.nan)
    relative[usable] = (median_ratio * x[usable] - y[usable]) / y[usable]
    centre, spread = _robust_sd(relative[usable])
    with np.errstate(invalid="ignore"):
        outlier = usable & (np.abs(relative - centre) > OUTLIER_LIMIT * max(spread, MIN_SPREAD))
    used = usable & ~outlier
    n = int(used.sum())
    if n < MIN_CYCLES:
        raise UsageError(
            f"only {n} of {count} loads agree (the others are outliers beyond "
            f"{OUTLIER_LIMIT:g} robust standard deviations): at least {MIN_CYCLES} are needed"
        )
    xu, yu = x[used], y[used]
    sxx = float(xu @ xu)
    factor = float(xu @ yu) / sxx
    rss1 = float(((yu - factor * xu) ** 2).sum())
    standard_error = math.sqrt(rss1 / (n - 1) / sxx)
    residual = np.full(len(x), np.nan)
    residual[usable] = 100 * (factor * x[usable] - y[usable]) / y[usable]
    _, robust = _robust_sd(residual[used])
    rms = float(np.sqrt(np.mean(residual[used] ** 2)))
    per_axle: PerAxle | None = None
    note: str | None = "no front and rear parts given"
    if front is not None and rear is not None:
        f = np.asarray(front, dtype=float)[used]
        r = np.asarray(rear, dtype=float)[used]
        per_axle, note = _per_axle(f, r, yu, rss1)
    return PayloadFit(
        factor=factor,
        standard_error=standard_error,
        median_ratio=median_ratio,
        robust_spread_pct=robust,
        rms_spread_pct=rms,
        used=n,
        rejected=tuple(int(i) for i in np.flatnonzero(outlier)),
        residual_pct=residual,
        per_axle=per_axle,
        per_axle_note=None if per_axle is not None else note,
    )


def _per_axle(front, rear, y, rss1: float) -> tuple[PerAxle | None, str | None]:
    """The two-factor least squares on the used loads and its F-test against the
    one-factor model (residual sum of squares ``rss1``)."""
    n = len(y)
    if n < MIN_PER_AXLE_CYCLES:
        return None, f"the per-axle model needs at least {MIN_PER_AXLE_CYCLES} loads"
    if not (np.isfinite(front).all() and np.isfinite(rear).all()):
        return None, "a load used has no front or rear part"
    design = np.column_stack([front, rear])
    gram = design.T @ design
    if np.linalg.matrix_rank(design) < 2 or np.linalg.cond(gram) > 1e12:
        return None, (
            "the front and rear parts kept one proportion in every load: "
            "their factors cannot be told apart"
        )
    (cf, cr), *_ = np.linalg.lstsq(design, y, rcond=None)
    rss2 = float(((y - design @ np.array([cf, cr])) ** 2).sum())
    dof = n - 2
    covariance = rss2 / dof * np.linalg.inv(gram)
    diff = float(cf - cr)
    diff_se = math.sqrt(max(covariance[0, 0] + covariance[1, 1] - 2 * covariance[0, 1], 0.0))
    from scipy import stats

    gain = max(rss1 - rss2, 0.0)
    f_stat = gain / (rss2 / dof) if rss2 > 0 else (math.inf if gain > 0 else 0.0)
    p_value = float(stats.f.sf(f_stat, 1, dof)) if math.isfinite(f_stat) else 0.0
    significant = p_value < PER_AXLE_ALPHA
    beyond = abs(diff) > PER_AXLE_SIGMAS * diff_se
    return (
        PerAxle(
            front_factor=float(cf),
            rear_factor=float(cr),
            front_standard_error=math.sqrt(covariance[0, 0]),
            rear_standard_error=math.sqrt(covariance[1, 1]),
            difference=diff,
            difference_standard_error=diff_se,
            f_statistic=float(f_stat),
            p_value=p_value,
            significant=significant,
            beyond_sigmas=beyond,
            warranted=significant and beyond,
        ),
        None,
    )
