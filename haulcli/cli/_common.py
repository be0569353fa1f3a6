"""What every command shares: the consoles and turning a HaulError into one clear line."""

from __future__ import annotations

import contextlib
import functools
import re
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape as _markup_escape

from haulcli import api
from haulcli.errors import HaulError, UsageError, WriteError, os_reason

console = Console()
err_console = Console(stderr=True)

#: What a terminal would act on in a name or a cell: escape sequences (CSI ``\x1b[2J``,
#: OSC titles ``\x1b]0;...\x07``, two-character ones) and the other control characters
#: (C0 but tab and newline, DEL, C1).
_CONTROLS = re.compile(
    r"\x1b(?:\[[0-?]*[ -/]*[@-~]?|\][^\x07\x1b]*(?:\x07|\x1b\\)?|[ -~]?)"
    r"|\x9b[0-?]*[ -/]*[@-~]?|\x9d[^\x07\x1b]*(?:\x07|\x1b\\)?"
    r"|[\x00-\x08\x0b-\x1f\x7f-\x9f]"
)


def plain(text) -> str:
    """Text as a terminal shows it and never acts on it: escape sequences and control
    characters (but tab and newline) removed."""
    return _CONTROLS.sub("", str(text))


def escape(text) -> str:
    """Text from outside (a file name, a cell, a message quoting them) for rich:
    :func:`plain`, and a ``[`` printed, never read as markup."""
    return _markup_escape(plain(text))


#: The flag of each library keyword whose flag is not the keyword in kebab case
#: (``max_gap`` is ``--max-gap``; these are spelled otherwise).
FLAGS = {
    "passes": "--ground-pass",
    "segment_m": "--segment",
    "column_map": "--map",
    "strut_force_kn": "--strut-force",
    "load_g": "--load",
    "bump_m": "--bump",
    "step_m": "--step",
    "start_s": "--start",
    "length_s": "--length",
    "duration_s": "--duration",
    "thesis_config": "--thesis-config",
}


def flag(field: str) -> str:
    """The command-line flag of a library keyword (``speed`` is ``--speed``)."""
    return FLAGS.get(field) or "--" + field.replace("_", "-")


def error_text(exc: HaulError) -> str:
    """A library error's message as the command line says it: a message about an option
    (``exc.field``) names its flag where the library names its keyword."""
    text = str(exc)
    field = exc.field
    after = text[len(field) : len(field) + 1] if field else ""
    if field and text.startswith(field) and not after.isalnum() and after not in "=_":
        text = flag(field) + text[len(field) :]
    # options the message points to: keyword='value' is --keyword value, keyword=True
    # the switch --keyword; only the keywords of the command line's options (a path or a
    # cell of a log that looks like one is left as it is)
    known = _keywords()

    def valued(m: re.Match[str]) -> str:
        return f"{flag(m[1])} {m[2]}" if m[1] in known else m[0]

    text = re.sub(r"(?<![-\w/\\.])([a-z][a-z_]*)='([^'\s]*)'", valued, text)
    return re.sub(
        r"(?<![-\w/\\.])([a-z][a-z_]*)=True\b",
        lambda m: flag(m[1]) if m[1] in known else m[0],
        text,
    )


@functools.cache
def _keywords() -> frozenset[str]:
    """The keywords of every option of every command (the parameters' names)."""
    import typer.main

    from haulcli.cli import app

    names = set(FLAGS)

    def walk(command) -> None:
        for param in getattr(command, "params", []):
            if getattr(param, "param_type_name", "") == "option" and param.name:
                names.add(param.name)
        for sub in getattr(command, "commands", {}).values():
            walk(sub)

    walk(typer.main.get_command(app))
    return frozenset(names)


def say(message: str, *paths, err: bool = False, style: str | None = None) -> None:
    """Print a message whose ``{}`` are filled with ``paths`` (file names, folders, user
    text) escaped for rich, so a ``[`` in a path is printed, never read as markup."""
    text = message.format(*(escape(" ".join(str(p).splitlines())) for p in paths))
    if style:
        text = f"[{style}]{text}[/]"
    (err_console if err else console).print(text, highlight=False)


@contextlib.contextmanager
def user_errors(code: int = 1):
    """Print a :class:`HaulError` as ``Error: ...`` on stderr and exit with ``code`` (1
    for a :class:`~haulcli.errors.WriteError`: outputs that could not be written)."""
    try:
        yield
    except HaulError as exc:
        err_console.print(f"[bold red]Error:[/] {escape(error_text(exc))}", highlight=False)
        raise typer.Exit(code=1 if isinstance(exc, WriteError) else code) from None


@contextlib.contextmanager
def graded_errors():
    """As :func:`user_errors`, but a :class:`~haulcli.errors.UsageError` (a wrong name or
    option, what the data cannot determine) exits 2 and any other :class:`HaulError` (a
    file that cannot be read or is not valid) exits 1."""
    try:
        yield
    except HaulError as exc:
        err_console.print(f"[bold red]Error:[/] {escape(error_text(exc))}", highlight=False)
        raise typer.Exit(code=2 if isinstance(exc, UsageError) else 1) from None


def plural(count: int, noun: str) -> str:
    """``1 error``, ``2 errors``: a count and its noun (plural with an s)."""
    return f"{count} {noun}{'' if count == 1 else 's'}"


def print_json(data) -> None:
    """JSON to stdout, stable key order as given, NaN as null, for machines."""
    sys.stdout.write(api.to_json(data))


def write_workbooks(out, display_units: str, logs=None) -> list[Path]:
    """The ``--xlsx`` workbooks in ``out`` (of ``logs``' summaries, or of every analyzed
    log and the fleet's), the files written; a failed write (a full disk: the outputs
    stand, the workbooks cannot) said on stderr, exit 1."""
    try:
        return api.write_workbooks(out, display_units=display_units, logs=logs)
    except OSError as exc:
        say(
            "[bold red]Error:[/] cannot write the workbooks in {} ({})",
            out,
            os_reason(exc),
            err=True,
        )
        raise typer.Exit(code=1) from None
