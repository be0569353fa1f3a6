"""haulcli: what a haul truck's struts, tires and the ground under them went through.

A library first, with a command line on top (docs/api.md)::

    import haulcli
    result = haulcli.analyze("sample_logs/cycle.csv")   # a path, or a DataFrame; in memory
    result.seconds, result.events, result.cycles, result.summary
    result.write("out/")                                  # the files haulcli analyze writes
    haulcli.analyze("sample_logs/cycle.csv", "out/")      # or streamed into out/
    table = haulcli.read_log("sample_logs/cycle.csv")     # the canonical per-second form
    found = haulcli.check("sample_logs/cycle.csv")        # every problem, nothing computed
    fleet = haulcli.batch("logs/", "out/")                # a fleet's logs, as haulcli batch
    files = haulcli.report("out/").files                  # the reports, as haulcli report
    same = haulcli.compare("golden/", "out/").same        # as haulcli compare
    truck = haulcli.profiles.truck("cat-797b")
    run = haulcli.simulate(position="LR", bump_m=0.02)    # run.table, run.peaks

The physics lives in :mod:`haulcli.models` (pure functions of arrays), truck and tire
parameters in :mod:`haulcli.profiles`, the per-second pipeline in
:mod:`haulcli.pipeline`, readers and writers in :mod:`haulcli.io`, fleets of logs in
:mod:`haulcli.fleet`, the library's calls in :mod:`haulcli.api`, and the command line
in :mod:`haulcli.cli`.
"""

from typing import TYPE_CHECKING, Any

from haulcli._version import __version__

__all__ = [
    "AnalysisError",
    "BatchResult",
    "CheckResult",
    "Reports",
    "Result",
    "Simulation",
    "__version__",
    "analyze",
    "batch",
    "check",
    "compare",
    "read_log",
    "report",
    "simulate",
]

#: The library's calls and their results, from :mod:`haulcli.api` on first use.
_API = tuple(name for name in __all__ if name != "__version__")

if TYPE_CHECKING:  # what __getattr__ gives, as a type checker is to see it
    from haulcli import profiles as profiles
    from haulcli.api import (
        AnalysisError,
        BatchResult,
        CheckResult,
        Reports,
        Result,
        Simulation,
        analyze,
        batch,
        check,
        compare,
        read_log,
        report,
        simulate,
    )


def __getattr__(name: str) -> Any:
    # The API loads on first use, so ``haulcli --version`` and the command line's start
    # pay nothing for it.
    if name in _API:
        from haulcli import api

        return getattr(api, name)
    if name == "profiles":
        import importlib

        return importlib.import_module("haulcli.profiles")
    raise AttributeError(f"module 'haulcli' has no attribute {name!r}")
