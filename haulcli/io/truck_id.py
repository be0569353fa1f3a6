"""Which truck a log is of: the machine a long export's name column names, else the
truck its file name gives (``--truck-id-from``, else the file's stem). A batch names its
logs' trucks by it, and so does a payload calibration over the same logs."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from haulcli.errors import HaulError


def log_truck_id(
    path: str, info: Mapping[str, Any], machine: str | None = None, pattern: str | None = None
) -> str:
    """The truck of the log at ``path``, whose summary's ``input`` is ``info``: the
    machine a long export names (``machine``, the ``--machine`` read, else its first),
    else :func:`file_truck_id`."""
    column = (info.get("columns") or {}).get("name")
    if info.get("layout") == "long" and column:
        name = machine or _first_machine(path, column)
        if name:
            return name
    return file_truck_id(path, pattern)


def file_truck_id(path: str, pattern: str | None = None) -> str:
    """The truck of a log from its file name: the first group of ``pattern``
    (``--truck-id-from``) where it matches, else the file's stem."""
    name = Path(path).name
    if pattern:
        match = re.search(pattern, name)
        if match and match.group(1):
            return match.group(1)
    return Path(path).stem


def _first_machine(path: str, column: str) -> str | None:
    """The first machine name in a long export's name column."""
    import pyarrow as pa

    from haulcli.io.source import Source

    try:
        source = Source(path)
    except HaulError:
        return None
    try:
        for batch in source.batches([column], 4096, 1 << 16):
            for value in batch.column(0).to_pylist():
                if value is not None and str(value).strip():
                    return str(value).strip()
    except (HaulError, pa.ArrowException, OSError):
        return None
    finally:
        source.close()
    return None
