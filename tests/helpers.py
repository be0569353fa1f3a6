"""Small log files for tests, written on the fly."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

SAMPLES = Path(__file__).resolve().parents[1] / "sample_logs"

#: Hypothesis examples of a property in the suite (make test), at most.
SUITE_EXAMPLES = 20
#: Set by make fuzz: the fuzz profile's examples, 100 the unit of :func:`cases`.
FUZZ_EXAMPLES = os.environ.get("HAULCLI_FUZZ_EXAMPLES")


def cases(fuzz: float) -> int:
    """A property's hypothesis examples: at most :data:`SUITE_EXAMPLES` in the suite;
    ``fuzz`` for each 100 of HAULCLI_FUZZ_EXAMPLES under make fuzz (so 2000 gives 20
    times ``fuzz``)."""
    if FUZZ_EXAMPLES:
        return max(1, round(fuzz * int(FUZZ_EXAMPLES) / 100))
    return max(1, min(round(fuzz), SUITE_EXAMPLES))


def wide_log(
    path: Path,
    pressures=None,
    n=20,
    headers=("time", "LF", "RF", "LR", "RR"),
    time=None,
    extra=None,
) -> Path:
    """A wide CSV with seconds-from-start times and constant or given pressures [kPa]."""
    pressures = pressures if pressures is not None else [9000.0, 9100.0, 15000.0, 14800.0]
    frame = pd.DataFrame({headers[0]: np.arange(n, dtype=float) if time is None else time})
    for header, value in zip(headers[1:], pressures, strict=True):
        frame[header] = value if np.ndim(value) else np.full(n, value)
    for name, values in (extra or {}).items():
        frame[name] = values
    frame.to_csv(path, index=False)
    return path


def default_signals() -> None:
    """For a child process (``preexec_fn``): Ctrl-C, SIGTERM and SIGHUP as a terminal
    gives them, whatever this test run inherited (a run started in the background of a
    non-interactive shell ignores SIGINT, and its children would too: haulcli keeps an
    ignored Ctrl-C ignored, as it should)."""
    import signal

    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None:
            signal.signal(
                signum, signal.SIG_DFL if name != "SIGINT" else signal.default_int_handler
            )
