"""What is checked before any work is done: the outputs' folder or file can be
written, ``reference='log'`` is not asked of stdin, a positions file serves a log."""

from __future__ import annotations

import os
from pathlib import Path

from haulcli.errors import UsageError
from haulcli.io.options import ReadOptions
from haulcli.io.writers import check_out_folder as check_out_folder
from haulcli.pipeline import Options


def check_reference_input(path: str, options: Options) -> None:
    """Refuse ``--reference log`` on stdin: the log is read twice (its reference first).

    Raises
    ------
    UsageError
        ``path`` is ``-`` and ``options.reference`` is ``log``.
    """
    if path == "-" and options.reference == "log":
        raise UsageError(
            "reference='log' reads the log twice (its standing-empty pressures first) and "
            "stdin can be read once: save the log to a file and analyze that",
            field="reference",
        )


def check_positions_input(read: ReadOptions) -> None:
    """Read the ``positions`` file of the read options, if any, before any log is
    analyzed: a file that is missing, unreadable or holds no usable fix is refused up
    front (whether its times fit a log's is known only with the log).

    Raises
    ------
    UsageError
        The file cannot serve any log (the message names it and what it holds).
    """
    if read.positions is None:
        return
    from haulcli.io.positions import read_feed
    from haulcli.io.time_forms import TimeOptions

    times = TimeOptions(read.timezone, read.time_format, read.dayfirst)
    read_feed(read.positions, times, read.positions_sheet)


def check_out_path(path, field: str = "out", folder: bool = True) -> Path:
    """Make sure ``path`` (a folder, or with ``folder=False`` a file) could be written,
    before any work is done and without creating anything.

    Raises
    ------
    UsageError
        A file where a folder goes (or a folder where a file goes), a file on the way to
        it, or a nearest existing folder that cannot be written; ``field`` names the
        option in the message.
    """
    path = Path(path)
    if path.exists() and path.is_dir() != folder:
        what = "a file, not a folder" if folder else "a folder, not a file"
        raise UsageError(f"{field} {path}: is {what}", field=field)
    above = path if folder else path.parent
    while not above.exists() and above != above.parent:
        above = above.parent
    reason = None
    if not above.is_dir():
        reason = f"Not a directory: {above.name}"
    elif not os.access(above, os.W_OK | os.X_OK):
        reason = f"Permission denied: {above}"
    if reason is not None:
        there = "there" if folder else "it"
        raise UsageError(f"{field} {path}: cannot write {there} ({reason})", field=field)
    return path
