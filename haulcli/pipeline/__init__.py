"""The per-second pipeline and the pieces that remember across chunks.

- :mod:`~haulcli.pipeline.analysis`: :class:`Analysis`, the orchestrator, and :class:`Options`.
- :mod:`~haulcli.pipeline.ground`: oil-sand standing and moving seconds, Burgers memory.
- :mod:`~haulcli.pipeline.events`: bottoming-out events across chunks.
- :mod:`~haulcli.pipeline.summary`: per-position extremes and per-cycle statistics.
"""

from haulcli.pipeline.analysis import Analysis, Options

__all__ = ["Analysis", "Options"]
