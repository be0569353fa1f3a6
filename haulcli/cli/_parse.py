"""Option values the commands read from text: a force, a g-level, a sweep range."""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

from haulcli import api
from haulcli.errors import UsageError

if TYPE_CHECKING:
    import numpy as np

_FORCE_UNITS = {"n": 1e-3, "kn": 1.0, "mn": 1e3, "": 1.0}


def parse_force(text: str) -> float:
    """``2080kN``, ``2.08MN``, ``2080000N`` or ``2080`` (kN) to kN."""
    match = re.fullmatch(r"\s*([0-9.]+(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*", text)
    if not match or match.group(2).lower() not in _FORCE_UNITS:
        raise UsageError(f"--strut-force {text!r}: expected a force such as 2080kN or 2.08MN")
    value = float(match.group(1)) * _FORCE_UNITS[match.group(2).lower()]
    if not value > 0:
        raise UsageError(f"--strut-force {text!r}: must be > 0")
    return value


def parse_load(text: str) -> float:
    """``1.2g`` or ``1.2`` to a g-level."""
    match = re.fullmatch(r"\s*([0-9.]+)\s*[gG]?\s*", text)
    if not match or not float(match.group(1)) > 0:
        raise UsageError(f"--load {text!r}: expected a g-level such as 1g or 1.2g")
    return float(match.group(1))


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``bump=0.02:0.30:0.02`` or ``load=0.8:1.6:0.1`` to (name, values)."""
    names = "|".join(api.SWEEPS)
    match = re.fullmatch(rf"({names})=([0-9.eE+-]+):([0-9.eE+-]+):([0-9.eE+-]+)", text.strip())
    if not match:
        raise UsageError(f"--sweep {text!r}: expected bump=START:STOP:STEP or load=START:STOP:STEP")
    start, stop, step = (float(g) for g in match.groups()[1:])
    if not (step > 0 and stop >= start):
        raise UsageError(f"--sweep {text!r}: STEP must be > 0 and STOP >= START")
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    import numpy as np  # here: the command line's --help loads no numpy

    return match.group(1), np.round(start + step * np.arange(count), 12)
