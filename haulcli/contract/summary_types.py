"""The output contract's summary: ``<stem>.summary.json``'s typed shape (the TypedDicts),
its schema version and the one place a summary is assembled (:func:`summary`)."""

from __future__ import annotations

from typing import Any, Required, TypedDict

from haulcli.contract.columns import worst_events
from haulcli.contract.text import rounded

#: Bumped whenever a key of the summary is added, renamed or changes meaning (7: the
#: cycle rows left the summary for ``<stem>.cycles.parquet`` and ``.csv``; the counts
#: ``badly_placed_cycles`` and ``tkph.over_rated_cycles`` and the ``worst`` cycles came;
#: 8: the ``fatigue`` block, and the cycles' ``damage_<series>`` and ``eq_range_`` columns;
#: 9: the trend export's ``resolution`` block and ``<stem>.intervals.parquet``, and the
#: problem kinds ``trend-row`` and ``trend-missing`` counted in every summary; 10: the
#: summary's ``outputs``, each file's size and sha256; 11: the events' on-board payload
#: named ``onboard_payload_t``, the ``glitch`` problems counted, ``keep_glitches`` among
#: the read options).
SCHEMA_VERSION = 11


# -- the summary ------------------------------------------------------------------------


class InputInfo(TypedDict, total=False):
    """What was read: the file, its layout, which column is each channel, its times."""

    file: str
    content_hash: str | None
    format: str
    layout: str
    columns: dict[str, str]
    units: dict[str, str | None]
    ignored_columns: list[str]
    time: str | None
    """``timestamp`` or ``seconds``; None: no time in the log is usable."""
    channels: list[str]
    rows_read: int
    rate_hz: float | None
    first: Any
    last: Any
    read: dict[str, Any]
    """The read options the log was read with, every one (``--units`` ... ``--sheet``)."""
    interval_s: float
    """A trend export's: the length of its intervals. [s]"""
    intervals: int
    """A trend export's: how many intervals it holds."""
    parameters: dict[str, str | None]
    """A trend export's: each parameter it names, to the channel read from it (None: not
    read)."""
    date_order: str | None
    """A trend export's: how day-month dates were read where nothing told their order."""


#: How the outputs were made, so any of them can be traced back (``pass``: which pass
#: over the road; a keyword, hence the functional form).
Parameters = TypedDict(
    "Parameters",
    {
        "haulcli_version": str,
        "truck": str,
        "truck_source": str,
        "truck_hash": str,
        "ground": str,
        "ground_profile": str | None,
        "ground_profile_hash": str | None,
        "bands": bool,
        "ground_mode": str | None,
        "pass": int,
        "max_gap_s": float,
        "bottoming_threshold_m": float,
        "damping_frequency_hz": float,
        "standing_speed_kmh": float | None,
        "target_payload_t": float,
        "balance": bool,
        "cycle_columns": bool,
        # Where P_u came from (--reference: "profile" or "log"), and the P_u used per
        # position. [kPa]
        "reference": str,
        "reference_pressure_kpa": dict[str, float | None],
        # The road tally (--road), its grid's cell edge [m], what the log's positions
        # are (None: it has none) and their coordinate system.
        "road": bool,
        "segment_m": float,
        "location": str | None,
        "crs": str | None,
    },
)


class Quality(TypedDict, total=False):
    """Data quality: status, problem counts and what the screen kept and dropped."""

    status: str
    errors: int
    warnings: int
    problems: dict[str, int]
    seconds: int
    gaps: int
    missing_seconds: int
    dropped_samples: dict[str, int]
    restarts: int
    standing_seconds: int
    cycles: int
    unplaced_seconds: int
    intervals: int  # a trend export's intervals
    standing_intervals: int  # a trend export's intervals spent standing (oil sand)


class PositionSummary(TypedDict, total=False):
    """One position's extremes (each with ``<name>_at``, when) and bottoming counts."""

    samples: int
    min_stroke_m: float | None
    max_pressure_kpa: float | None
    max_g_level: float | None
    max_suspension_strain: float | None
    max_tire_strain: float | None
    max_total_strain: float | None
    max_sinkage_m: float | None
    max_ground_stress_kpa: float | None
    max_ground_strain_total: float | None
    max_ground_strain_permanent: float | None
    max_rut_depth_m: float | None
    # When each extreme happened (a time as format_time writes it; None: no extreme).
    min_stroke_m_at: str | float | None
    max_pressure_kpa_at: str | float | None
    max_g_level_at: str | float | None
    max_suspension_strain_at: str | float | None
    max_tire_strain_at: str | float | None
    max_total_strain_at: str | float | None
    max_sinkage_m_at: str | float | None
    max_ground_stress_kpa_at: str | float | None
    max_ground_strain_total_at: str | float | None
    max_ground_strain_permanent_at: str | float | None
    max_rut_depth_m_at: str | float | None
    # With bands: the largest value of each band end.
    max_ground_strain_total_low: float | None
    max_ground_strain_total_high: float | None
    max_ground_strain_permanent_low: float | None
    max_ground_strain_permanent_high: float | None
    max_rut_depth_m_low: float | None
    max_rut_depth_m_high: float | None
    bottoming_events: int
    bottoming_seconds: int
    topping_out_seconds: int


class EventsSummary(TypedDict):
    """How many bottoming-out events, and the worst few (the events file has all)."""

    count: int
    worst: list[dict]


class CyclePayload(TypedDict):
    """The loads of a log's cycles, from the struts, against the on-board channel."""

    loads: int
    mean_t: float | None
    min_t: float | None
    max_t: float | None
    onboard_cycles: int
    onboard_diff_pct: float | None
    """(Σ strut payload − Σ on-board payload) / Σ on-board, over the cycles with both. [%]"""
    profile_note: str | None
    """Where the struts and the on-board payload disagree by more than an uncalibrated
    payload meter does (:data:`haulcli.pipeline.cycles.table.PROFILE_MISMATCH_PCT`): that
    the truck profile may not be this truck's, and what to pass; else None."""


class PayloadPolicy(TypedDict, total=False):
    """The 10/10/20 policy over a set of loads (``pipeline.policy.payload_policy``)."""

    loads: int
    target_t: float
    mean_t: float | None
    mean_percent: float | None
    over_110: int
    over_120: int
    over_110_share: float | None
    verdict: str | None
    failed: list[str]


class StrutHealthSummary(TypedDict):
    """One strut over the cycles: its state and the evidence (``pipeline.policy``)."""

    state: str | None
    cycles: int
    cycles_out_of_band: int
    charge_ratio: float | None
    partner_ratio: float | None
    payload_ratio: float | None
    first_charge_ratio: float | None
    last_charge_ratio: float | None
    first_empty_stroke_m: float | None
    last_empty_stroke_m: float | None
    first_cycle: int | None
    last_cycle: int | None
    recent_charge_ratio: float | None
    recent_payload_ratio: float | None
    short_since: int | None


class CycleTkph(TypedDict):
    """Tire TKPH: the rating, the largest per position, how many cycles went above the
    rating (their ``tkph_over_rated`` in the cycles file names the positions)."""

    rated: float | None
    max: dict[str, float | None]
    over_rated_cycles: int


class HeavyLoad(TypedDict):
    """One of the heaviest loads (a counted load: its loading in the log)."""

    cycle: int
    start: Any
    partial: bool
    payload_t: float
    onboard_payload_t: float | None
    policy: str | None


class SmallStroke(TypedDict):
    """One of the cycles with the smallest stroke, at the position that had it."""

    cycle: int
    start: Any
    partial: bool
    position: str
    min_stroke_m: float
    bottoming_s: int | None


class WorstCycles(TypedDict):
    """The worst few cycles (:data:`WORST_CYCLES` of each; the cycles file has all):
    ``heaviest``, the heaviest loads, heaviest first; ``smallest_stroke``, the cycles
    with the smallest stroke of any position, smallest first; ties by cycle order."""

    heaviest: list[HeavyLoad]
    smallest_stroke: list[SmallStroke]


class LogCounter(TypedDict):
    """The log's own cycle counter against the loading starts found."""

    steps: int
    loading_starts: int
    agreeing: int
    tolerance_s: float


class PayloadFactor(TypedDict):
    """The factor the cycles' payloads carry, and where it came from."""

    requested: str  # --payload-calibration: "profile" | "onboard"
    factor: float
    source: str  # "profile" | "onboard": where the factor used came from
    standard_error: float | None
    cycles: int | None  # loads fitted (onboard)
    rejected: int | None  # outliers left out (onboard)
    note: str | None  # why onboard fell back to the profile's factor


class CycleLevels(TypedDict):
    """The empty and loaded levels the cycles were judged against (``pipeline.cycles.
    levels``): learned from the log (``source`` ``log``) or the profile's."""

    source: str
    seconds: int
    empty_kn: float
    loaded_kn: float
    span_t: float
    quiet_kpa: float | None
    empty_pressure_kpa: dict[str, float | None]
    standing_empty_pressure_kpa: dict[str, float | None]


class CyclesSummary(TypedDict, total=False):
    """The haul cycles found in the log, summed up: its size does not grow with the log's
    length. Every cycle's row is in ``<stem>.cycles.parquet`` and ``<stem>.cycles.csv``
    (:func:`cycle_rows` reads them). A trend export whose intervals are too long for
    cycles has ``count`` 0 and the ``note`` saying so, nothing else."""

    count: Required[int]
    note: str
    whole: int
    partial: int
    seconds: dict[str, int] | None
    """Seconds in each state; None for a trend export (an interval mixes states)."""
    levels: CycleLevels
    payload: CyclePayload
    payload_calibration: PayloadFactor
    policy: PayloadPolicy
    badly_placed_cycles: int
    struts: dict[str, StrutHealthSummary]
    tkph: CycleTkph
    log_counter: LogCounter | None
    worst: WorstCycles


class FatigueCurve(TypedDict):
    """The S-N curve damage is counted on (the truck profile's ``[fatigue]`` table)."""

    exponent: float
    reference_range_kn: float
    reference_cycles: float
    endurance_limit_kn: float | None
    calibrated: bool


class FatigueSeries(TypedDict):
    """One load series over the log (:mod:`haulcli.pipeline.fatigue`)."""

    seconds: int
    """Seconds counted: those with a valid sample of the series (``N_eq``)."""
    cycles: float
    """Rainflow cycles counted, a half cycle as 0.5."""
    largest_range_kn: float | None
    damage: float | None
    """Miner's sum on the curve: a *relative damage index* where it is not calibrated."""
    moment: float
    """``Σ n S^m`` over every cycle counted (no endurance limit). [kN^m]"""
    equivalent_range_kn: float | None
    """``(moment / seconds)^(1/m)``: the range that, once a second, does the damage."""
    damage_per_t: float | None
    """Damage per tonne hauled (the log's counted loads). [1/t]"""
    damage_per_km: float | None
    """Damage per kilometre driven. [1/km]"""


class FatigueSummary(TypedDict):
    """What the log cost the truck: rainflow cycles and damage per load series; every
    haul cycle's are in the cycles files and ``<stem>.damage.parquet``."""

    label: str
    """What a damage here is: ``relative damage index`` (the curve is not calibrated)
    or ``Miner damage``."""
    curve: FatigueCurve
    equivalent_cycles: str
    """``N_eq`` of the equivalent ranges: ``seconds``, each series' seconds counted."""
    tonnes: float | None
    """Payload hauled: the log's counted loads summed (None: no load). [t]"""
    km: float | None
    """Distance driven, the ground speed integrated (None: no speed). [km]"""
    series: dict[str, FatigueSeries]


class OutputRecord(TypedDict):
    """One output file as it was written: what an up-to-date check verifies it by."""

    bytes: int
    sha256: str
    """``sha256:<hex>`` of its bytes (:func:`file_hash`)."""


class Summary(TypedDict, total=False):
    """``<stem>.summary.json``, in key order."""

    schema_version: int
    input: InputInfo
    parameters: Parameters | None
    quality: Quality
    resolution: dict
    """A trend export's: its interval, and what can and cannot be said at it
    (:mod:`haulcli.pipeline.intervals`)."""
    positions: dict[str, PositionSummary]
    events: EventsSummary
    cycles: CyclesSummary
    fatigue: FatigueSummary
    problems: list[dict]
    outputs: dict[str, OutputRecord]
    """Every other file of the set written with it, by name: its size and hash when
    written (schema 10 on), so a file changed, truncated or copied over since is found
    (:func:`haulcli.fleet.worker.up_to_date`)."""


def summary(
    input_info: InputInfo,
    quality: Quality,
    problems: list[dict],
    parameters: Parameters | None = None,
    positions: dict[str, PositionSummary] | None = None,
    events: list[dict] | None = None,
    cycles: CyclesSummary | None = None,
    fatigue: FatigueSummary | None = None,
) -> Summary:
    """The one place a summary is assembled (a failed log has no parameters or positions),
    its results' numbers rounded by the precision rule (:func:`rounded`; the parameters
    as given)."""
    out: Summary = {"schema_version": SCHEMA_VERSION, "input": input_info}
    out["parameters"] = parameters  # the inputs as given: what a re-run is checked against
    out["quality"] = rounded(quality)
    if positions is not None:
        out["positions"] = rounded(positions)
    if events is not None:
        out["events"] = {"count": len(events), "worst": rounded(worst_events(events))}
    if cycles is not None:
        out["cycles"] = rounded(cycles)
    if fatigue is not None:
        out["fatigue"] = rounded(fatigue)
    out["problems"] = problems
    return out
