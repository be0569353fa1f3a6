"""Haul cycles found in the log itself, chunk by chunk: states, passes, payload, balance.

Every second of a log is put in one of the states a payload system uses (stopped empty,
loading, travelling loaded, stopped loaded, dumping, travelling empty) from the ground
speed and the strut forces, or from the forces alone when the log has no speed channel:
loading shows as steps up while standing, dumping as a fast fall, travel as the road's
fluctuation. A cycle runs from the first pass of one loading to the first pass of the
next; the seconds before the first loading and after the last are partial cycles.

For each cycle :class:`CycleTracker` reports the seconds in each state, the loader
passes, the payload from the struts ``Σ(F − F_empty)/g`` read over the loaded travel, the
load's placement (front and left shares, rack, pitch, bias), per position the smallest
and the empty-truck stroke, bottoming seconds, largest g-level and the tire's TKPH, and
the evidence the strut-health judgement uses (:mod:`haulcli.pipeline.policy`).

The rooms:

- :mod:`~haulcli.pipeline.cycles.states`: the state of each second, the passes;
- :mod:`~haulcli.pipeline.cycles.levels`: the truck's empty and loaded levels, learned
  from the log's first seconds;
- :mod:`~haulcli.pipeline.cycles.tracker`: where cycles begin and end, chunk by chunk
  (and, with ``states``, each second's state and cycle);
- :mod:`~haulcli.pipeline.cycles.measure`: what each cycle measured, with the per-cycle
  reductions of :mod:`~haulcli.pipeline.cycles.grouped`;
- :mod:`~haulcli.pipeline.cycles.table`: the cycles kept, their rows and summary.
"""

from haulcli.models.frame import balance
from haulcli.pipeline.cycles.tracker import (
    COLUMNS,
    MARGIN,
    MAX_CYCLE_S,
    CycleTracker,
    LevelsTracker,
)

__all__ = ["COLUMNS", "MARGIN", "MAX_CYCLE_S", "CycleTracker", "LevelsTracker", "balance"]
