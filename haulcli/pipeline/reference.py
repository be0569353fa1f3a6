"""The strut's reference gas state: the truck profile's, or the log's own (``--reference``).

Every per-second figure of a strut hangs on its reference state ``(P_u, S_u)``: the
available stroke ``S_a = S_u (P_u/P_s)^(1/γ)`` [3.3], [5.9], and through it the travel
``S_u − S_a`` (Table 8.1), the suspension strain ``1 − S_a/S_u`` [5.10], bottoming out
(§5.4.1), the secant stiffness (Table 7.1) and the damping [5.20]–[5.24].

- ``profile`` (the default): ``P_u`` and ``S_u`` as the truck profile gives them.
- ``log``: ``P_u`` of each strut is this log's own pressure of the empty truck standing
  (the median over the standing empty seconds of the first seconds the truck's levels
  are learned from, :mod:`haulcli.pipeline.cycles.levels`), and ``S_u`` stays the
  profile's. This is the thesis's field setup (its Fig. 3.7): ``P_u`` and ``S_u`` were
  the field truck's own unloaded condition, the stroke measured on that truck standing
  empty. As ``S_a`` depends on ``P_s/P_u`` only, a factor on every pressure of a log
  (another sensor's gain, another charge) then changes no stroke.

The log's ``P_u`` must be known before the first second is computed, so it is learned
in a pre-pass over the log's first seconds (:class:`LogReference`; usually the first
4 h, :data:`~haulcli.pipeline.cycles.levels.LEARN_S`) by the same learning the haul
cycles use, so the summary's ``cycles.levels.standing_empty_pressure_kpa`` are the
pressures taken. A log that shows no empty truck standing has no reference of its own:
it is refused (:class:`~haulcli.errors.HaulError`: the data stop the analysis, a
``no-reference`` problem), never given the profile's silently.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from haulcli.errors import HaulError
from haulcli.models import suspension
from haulcli.pipeline.cycles import LevelsTracker
from haulcli.pipeline.cycles.levels import MIN_SIDE_S
from haulcli.profiles import POSITIONS, Truck

#: Where the strut's reference pressure ``P_u`` comes from.
REFERENCES = ("profile", "log")


class NoReference(HaulError):
    """The log shows no unloaded reference pressure of its own (``why`` says what it
    lacks); :attr:`problem` is the log's problem as its summary words it."""

    def __init__(self, why: str):
        super().__init__(
            f"reference='log': the log shows {why}, so it has no unloaded reference "
            "pressure of its own; analyze it with reference='profile'",
            field="reference",
        )
        self.why = why

    def __reduce__(self):  # pickled as what it was made of (a worker's error, say)
        return (NoReference, (self.why,))

    @property
    def problem(self) -> str:
        return (
            f"--reference log: the log shows {self.why}, so it has no unloaded reference "
            "pressure of its own; analyze it with --reference profile"
        )


class LogReference:
    """A log's own reference pressures ``P_u``, learned from its first screened chunks.

    Feed it the chunks as the analysis would see them (:meth:`update`) until it says it
    has learned them, or the log ends (:meth:`finish`); then :meth:`pressures`.

    Parameters
    ----------
    truck : Truck
        The truck profile (its cylinder areas turn pressures into the forces the levels
        are learned from, as the analysis computes them [3.1]).
    has_speed : bool
        Whether the log has a ground-speed channel.
    """

    def __init__(self, truck: Truck, has_speed: bool):
        self.truck = truck
        self._levels = LevelsTracker(truck, has_speed)

    def update(self, chunk, screened) -> bool:
        """Add one screened chunk; whether ``P_u`` is learned (read no further)."""
        force = {
            p: suspension.strut_force(
                np.where(screened.valid[p], chunk.pressure[p], np.nan),
                self.truck.strut(p).cylinder_area_m2,
            )
            for p in POSITIONS
        }
        return self._levels.update(force, chunk.optional.get("speed"), screened.keep)

    def finish(self) -> None:
        """The log has ended before ``P_u`` was learned: learn it from all of it."""
        self._levels.finish()

    def pressures(self) -> dict[str, float | None]:
        """``P_u`` per position: the log's pressure of the empty truck standing; None for
        a position without a sample in the seconds learned from (it has no row in the
        per-second table). [kPa]

        Raises
        ------
        NoReference
            The log shows no empty truck standing: no empty and loaded levels in the
            seconds learned from, or fewer than :data:`MIN_SIDE_S` standing empty ones.
        """
        levels = self._levels.finish()
        standing, sampled = levels.standing_empty_kpa, self._levels.sampled
        if levels.source != "log":
            why = "no empty and loaded truck to learn its levels from"
        elif not (sampled.any() and np.isfinite(standing[sampled]).all()):
            why = f"fewer than {MIN_SIDE_S} s of the empty truck standing in its first "
            why += f"{levels.seconds} s"
        else:
            why = None
        if why is not None:
            raise NoReference(why)
        return {
            p: float(v) if s else None for p, v, s in zip(POSITIONS, standing, sampled, strict=True)
        }


def with_reference(truck: Truck, pressures: dict[str, float | None]) -> Truck:
    """``truck`` with each strut's reference pressure ``P_u`` replaced by ``pressures``
    (a position given None keeps the profile's); ``S_u`` and everything else stays, the
    empty truck's strut pressures included (they default to ``P_u`` in a profile that
    gives none, and stay the profile's).

    Parameters
    ----------
    truck : Truck
        The truck profile.
    pressures : dict
        Position to the reference pressure ``P_u`` of the gas law [3.3]. [kPa]
    """
    struts = {}
    for position, strut in truck.struts.items():
        pressure = pressures.get(position)
        if pressure is None:
            struts[position] = strut
            continue
        struts[position] = dataclasses.replace(
            strut,
            reference_pressure_kpa=float(pressure),
            empty_pressure_kpa=strut.empty_pressure_kpa or strut.reference_pressure_kpa,
        )
    return dataclasses.replace(truck, struts=struts)
