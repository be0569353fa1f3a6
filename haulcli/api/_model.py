"""The model against the thesis's tables, and a profile exported as TOML."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    from haulcli.thesis import Check


@dataclass
class ModelValidation:
    """What :func:`validate_model` found.

    Attributes
    ----------
    checks : list of haulcli.thesis.Check
        Each figure of the thesis's tables 3.1–3.3 and its strut values beside this
        model's (``table``, ``case``, ``quantity``, ``unit``, ``thesis``, ``model``,
        ``measured``, ``tolerance``, ``relative``, ``deviation``, ``ok``, ``as_dict()``).
    written : pathlib.Path or None
        The figure drawn (``plot``).
    """

    checks: list[Check]
    written: Path | None = None

    @property
    def failed(self) -> list[Check]:
        """The checks out of tolerance (``haulcli validate-model`` exits 1)."""
        return [c for c in self.checks if not c.ok]

    @property
    def ok(self) -> bool:
        """Whether every check is within its tolerance."""
        return not self.failed


#: Figure formats :func:`validate_model` draws, by the file's suffix.
PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def validate_model(*, plot: str | os.PathLike[str] | None = None) -> ModelValidation:
    """Reproduce the thesis's tables 3.1–3.3 and its strut values with this model, as
    ``haulcli validate-model`` does; with ``plot`` also draw them into that file (.png,
    .svg or .pdf, written atomically).

    Raises
    ------
    haulcli.errors.UsageError
        A ``plot`` file of another suffix, or where it cannot be written (``field``
        ``plot``), before any work is done.
    haulcli.errors.HaulError
        The figure could not be written (``field`` ``plot``).
    """
    from haulcli.errors import UsageError
    from haulcli.thesis import validation_checks

    target = None if plot is None else Path(plot)
    fmt = None
    if target is not None:
        fmt = PLOT_FORMATS.get(target.suffix.lower())
        if fmt is None:
            raise UsageError(
                f"plot {target}: writes {', '.join(PLOT_FORMATS)} figures; name the file so",
                field="plot",
            )
        from haulcli.jobs import check_out_path

        check_out_path(target, "plot", folder=False)
    checks = validation_checks()
    if target is not None:
        assert fmt is not None  # a plot's format, checked above
        from haulcli.errors import os_reason
        from haulcli.reports.figures import model_validation, save

        try:
            save(model_validation(checks), target, fmt)
        except OSError as exc:
            raise HaulError(
                f"plot {target}: cannot write it ({os_reason(exc)})", field="plot"
            ) from None
    return ModelValidation(checks, target)


def export_profile(name: str, *, out: str | os.PathLike[str] | None = None) -> str:
    """A truck, tire or ground profile as TOML, as ``haulcli profiles export`` writes it
    (a packaged profile as its packaged file, comments and all; a profile file with
    every field); with ``out`` also written into that file, atomically.

    Raises
    ------
    haulcli.errors.UsageError
        A name that is neither a profile nor a file; an ``out`` that cannot be written
        (checked first).
    haulcli.errors.HaulError
        A profile file that is not valid; the write into ``out`` failed (nothing is
        left there).
    """
    from haulcli.profiles.export import profile_toml

    target = None
    if out is not None:
        from haulcli.jobs import check_out_path

        target = check_out_path(out, folder=False)
    _kind, text = profile_toml(name)
    if target is not None:
        from haulcli.errors import os_reason
        from haulcli.io.writers import write_text

        try:
            write_text(target, text)
        except OSError as exc:
            raise HaulError(
                f"cannot write {target} ({os_reason(exc)}); nothing was written"
            ) from None
    return text
