"""haulcli: what a haul truck's struts, tires and the ground under them went through.

A library first, with a command line on top (docs/api.md)::

    import haulcli
    result = haulcli.analyze("sample_logs/cycle.csv")   # a path, or a DataFrame
    result.seconds, result.events, result.cycles, result.summary
    table = haulcli.read_log("sample_logs/cycle.csv")     # the canonical per-second form
    found = haulcli.check("sample_logs/cycle.csv")        # every problem, nothing computed
    fleet = haulcli.batch("logs/", "out/")                # a fleet's logs, as haulcli batch
    files = haulcli.report("out/")                        # the reports, as haulcli report
    same = haulcli.compare("golden/", "out/").same        # as haulcli compare
    truck = haulcli.profiles.truck("cat-797b")
    response = haulcli.simulate(position="LR", bump_m=0.02)

``haulcli.batch`` and ``haulcli.compare`` are also the package :mod:`haulcli.batch` and
the module :mod:`haulcli.compare` (``from haulcli import batch`` is that package, as
before): calling one calls :func:`haulcli.api.batch` or :func:`haulcli.api.compare`. A
type checker sees the package and the module there; it sees the calls typed imported
from :mod:`haulcli.api`.

The physics lives in :mod:`haulcli.models` (pure functions of arrays), truck and tire
parameters in :mod:`haulcli.profiles`, the per-second pipeline in
:mod:`haulcli.pipeline`, readers and writers in :mod:`haulcli.io`, the library's calls
in :mod:`haulcli.api`, and the command line in :mod:`haulcli.cli`.
"""

import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = [
    "AnalysisError",
    "BatchResult",
    "CheckResult",
    "Result",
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
        Result,
        analyze,
        check,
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


class _CallableModule(types.ModuleType):
    """A module of haulcli's that is also the library's call of the same name:
    ``haulcli.batch(...)`` is :func:`haulcli.api.batch`, ``haulcli.compare(...)``
    :func:`haulcli.api.compare`; everything else is the module's own."""

    def _call(self) -> Any:
        from haulcli import api

        return getattr(api, self.__name__.rpartition(".")[2])

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        """The call of :mod:`haulcli.api` of this module's name (its docstring says how)."""
        return self._call()(*args, **kwargs)

    @property
    def __signature__(self) -> Any:  # the call's, for help() and a notebook's hints
        import inspect

        return inspect.signature(self._call())


def _module_and_call(name: str) -> property:
    """``haulcli.<name>``: the submodule (imported on first use, as Python would), which
    is also callable (:class:`_CallableModule`). The import system sets the attribute
    when the submodule is imported; it is kept, and its class made callable when read."""

    def get(package: types.ModuleType) -> types.ModuleType:
        module = package.__dict__.get(name)
        if module is None:
            import importlib

            module = importlib.import_module(f"{package.__name__}.{name}")
        if type(module) is types.ModuleType:
            module.__class__ = _CallableModule
        return module

    def put(package: types.ModuleType, module: types.ModuleType) -> None:
        package.__dict__[name] = module

    def drop(package: types.ModuleType) -> None:
        package.__dict__.pop(name, None)

    return property(get, put, drop)


class _Package(types.ModuleType):
    """The ``haulcli`` package, where two names are a submodule and a call."""

    batch = _module_and_call("batch")
    compare = _module_and_call("compare")


sys.modules[__name__].__class__ = _Package
