"""Which files of folders, patterns and paths are a batch's logs, and where each one's
outputs go below ``--out`` (mirroring the folders the logs were found in). A long export
holding several machines is one log per machine (its truck id the machine's name), unless
``--machine`` picks one."""

from __future__ import annotations

import functools
import glob
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from haulcli.contract import FLEET_FOLDER, FleetOutputs, LogOutputs
from haulcli.errors import HaulError, UsageError

_GLOB_CHARS = re.compile(r"[*?\[]")


# -- discovery ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Found:
    """One log found: where it is, its name in the fleet tables, where its outputs go."""

    path: str
    """The file as found (the argument's folder joined with the path below it)."""
    log: str
    """The path below the folder it was found in (``/``-separated): the fleet key."""
    folder: str
    """Its output folder: ``--out`` joined with the log's folder below the argument's."""
    machine: str | None = None
    """The machine read of a long export of several (one log each), else None."""


def _is_log(path: Path) -> bool:
    from haulcli.jobs import is_log_file

    return is_log_file(path) and not _is_fleet_table(path)


def _is_fleet_table(path: Path) -> bool:
    """Whether a file is a fleet table of a batch (another run's ``--out`` below a folder),
    a partition of its cycles (``fleet/cycles/truck=*/month=*/*.parquet``) or a file of
    its cache (``fleet/cache/...``)."""
    parts = path.parents
    for cache, fleet in zip(parts, parts[1:], strict=False):
        if cache.name == FleetOutputs.CACHE and fleet.name == FLEET_FOLDER:
            if FleetOutputs(fleet).summary.is_file():
                return True
    if len(parts) > 3 and parts[2].name == FleetOutputs.CYCLES:
        truck, month, fleet = parts[1].name, parts[0].name, parts[3]
        if truck.startswith("truck=") and month.startswith("month="):
            return fleet.name == FLEET_FOLDER and FleetOutputs(fleet).summary.is_file()
    return (
        path.parent.name == FLEET_FOLDER
        and path.name in FleetOutputs.TABLES
        and FleetOutputs(path.parent).summary.is_file()
    )


def _walk(folder: Path, prune: set[Path], notes: list[str]) -> list[Path]:
    """Every log below ``folder`` (hidden folders and ``prune`` left out), sorted."""

    def unreadable(exc: OSError) -> None:
        notes.append(f"{exc.filename}: cannot list this folder ({exc.strerror}); skipped")

    files = []
    for top, folders, names in os.walk(folder, onerror=unreadable):
        here = Path(top)
        folders[:] = sorted(
            d for d in folders if not d.startswith(".") and (here / d).resolve() not in prune
        )
        files += [here / n for n in sorted(names) if _is_log(here / n)]
    return files


def _glob_root(pattern: str) -> Path:
    """The folder of a pattern before its first wildcard (the root its matches mirror)."""
    parts = []
    for part in Path(pattern).parts:
        if _GLOB_CHARS.search(part):
            break
        parts.append(part)
    return Path(*parts) if parts else Path(".")


def discover(
    inputs: Iterable[str],
    out,
    machine: str | None = None,
    skip: Iterable[str] = (),
    one_machine=None,
) -> tuple[list[Found], list[str]]:
    """The logs of folders (recursively), glob patterns and files, in argument order,
    but the files ``skip`` names (a ``--positions`` export beside the logs).
    ``one_machine(path)``, where given, tells a file known to hold one machine's log
    (unchanged since the last batch found it so), not opened to list its machines.

    A folder gives the CSV, Parquet and Excel (``.xlsx``) files below it, as
    :func:`haulcli.jobs.find_logs` takes them from a folder (never haulcli's own outputs
    or fleet tables, hidden files or anything in ``--out``); each log's outputs go to the
    same folder below ``out`` as the log is below the argument (a file's go to ``out``
    itself). A file reached twice is taken once.

    Returns
    -------
    (list of Found, list of str)
        The logs, and notes on folders that could not be listed.

    Raises
    ------
    UsageError
        An argument is neither a file, a folder nor a pattern matching any; or stdin.
    HaulError
        A folder or pattern holds no log; two logs would write the same outputs.
    """
    from haulcli.jobs import LOG_KINDS

    out = Path(out)
    prune = {out.resolve(), (out / FLEET_FOLDER).resolve()}
    found: list[Found] = []
    seen: set[Path] = {Path(s).resolve() for s in skip}
    notes: list[str] = []
    for arg in inputs:
        path = Path(arg)
        if arg == "-":
            raise UsageError("batch reads log files: - (stdin) is for haulcli analyze")
        if path.is_dir():
            root, files = path, _walk(path, prune, notes)
            if not files:
                raise HaulError(f"{arg}: no {LOG_KINDS} logs in this folder or below it")
        elif path.exists():
            root, files = path.parent, [path]
        elif _GLOB_CHARS.search(arg):
            root, files = _glob_root(arg), []
            for match in sorted(glob.glob(arg, recursive=True)):
                m = Path(match)
                if m.is_dir():
                    files += _walk(m, prune, notes)
                elif _is_log(m) and not any(p in prune for p in m.resolve().parents):
                    files.append(m)
            if not files:
                raise HaulError(f"{arg}: no {LOG_KINDS} logs match this pattern")
        else:
            raise UsageError(f"{arg}: no such file, folder or matching pattern")
        for file in files:
            key = file.resolve()
            if key in seen:
                continue
            seen.add(key)
            below = PurePosixPath(file.relative_to(root).as_posix())
            folder = out.joinpath(*below.parent.parts)
            known = machine is not None or (one_machine is not None and one_machine(file))
            machines = [] if known else machines_of(file)
            if len(machines) > 1:  # one log per machine
                found += [Found(str(file), f"{below}#{m}", str(folder), m) for m in machines]
            else:
                found.append(Found(str(file), str(below), str(folder)))
    _refuse_clashes(found, out, machine)
    return found, notes


def machines_of(path: Path) -> list[str]:
    """The machines a long export names (its name column's values, sorted); empty for a
    wide log, a long one without a name column or a file that cannot be read (its
    analysis says why)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from haulcli.io.source import Source

    try:
        source = Source(str(path))
    except HaulError:
        return []
    try:
        names = _name_columns(tuple(source.headers))
        if len(names) != 1:
            return []
        found: set[str] = set()
        for batch in source.batches(names, 1 << 16, 1 << 22):
            text = pc.utf8_trim_whitespace(pc.cast(batch.column(0), pa.string()))
            found.update(v for v in pc.unique(text).to_pylist() if v)
        return sorted(found)
    except (HaulError, pa.ArrowException, OSError, ValueError):
        return []
    finally:
        source.close()


@functools.lru_cache(maxsize=64)
def _name_columns(headers: tuple[str, ...]) -> list[str]:
    """The name columns of a long export with these headers (none for a wide log): the
    logs of a fleet share a few sets of headers, each read once."""
    from haulcli.io import plan
    from haulcli.io.columns import fold

    if not plan.looks_long(headers):
        return []
    return [h for h in headers if fold(h)[0] == "name"]


def _refuse_clashes(found: list[Found], out: Path, machine: str | None) -> None:
    fleet = out / FLEET_FOLDER
    stems: dict[tuple[str, str], str] = {}
    for f in found:
        if Path(f.folder) == fleet:
            raise HaulError(
                f"{f.path}: its outputs would go to {fleet}, the folder of the fleet tables; "
                "rename its folder or give the folder above it"
            )
        outputs = LogOutputs.of(f.path, f.folder, machine=f.machine or machine)
        key = (f.folder, outputs.stem)
        if key in stems:
            raise HaulError(
                f"{stems[key]} and {f.path} would write the same outputs "
                f"({Path(f.folder) / outputs.stem}.*): rename one, or batch them into "
                "different output folders"
            )
        stems[key] = f.path
