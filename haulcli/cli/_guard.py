"""No traceback, anywhere: signals, interruptions and unexpected errors as one line.

Every command runs inside :func:`guarded`. SIGTERM and SIGHUP become :class:`Stopped`
(SIGINT is Python's ``KeyboardInterrupt``), so the ``with`` blocks of the writers unwind
and remove their temporary files; the command then says one line and exits 128 + the
signal number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP). Each signal is also
remembered, and raised again at the next chunk, in case a library swallowed the exception
it raised (:func:`raise_if_signalled`). Anything unexpected
becomes one line naming the log being worked on and asking for a bug report; the
traceback is shown only with ``--debug``.
"""

from __future__ import annotations

import functools
import inspect
import signal
import sys
import threading

import typer

#: The log being worked on, for the message of an unexpected error.
current = {"file": None, "debug": False}


class Stopped(BaseException):
    """The process was told to stop by a signal (not an error of the data)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


#: The last signal received, remembered: a library that swallows the exception a signal
#: raises in its callbacks (pyarrow does, turning a timestamp into Python) cannot lose it;
#: the analysis checks it at every chunk (:func:`raise_if_signalled`).
received: dict = {"signum": None}


def _stop(signum, _frame):
    received["signum"] = signum
    raise Stopped(signum)


def _interrupt(signum, _frame):
    received["signum"] = signum
    raise KeyboardInterrupt


def raise_if_signalled() -> None:
    """Raise again the interruption of a signal received during this command."""
    signum = received["signum"]
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    if signum is not None:
        raise Stopped(signum)


def install_signal_handlers() -> None:
    """SIGTERM and SIGHUP unwind like Ctrl-C does, and every one is remembered (only
    possible in the main thread; a Ctrl-C the process ignores stays ignored)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _stop)
    if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, _interrupt):
        signal.signal(signal.SIGINT, _interrupt)


def _say(text: str) -> None:
    from haulcli.cli._common import err_console

    err_console.print(text, highlight=False, markup=False)


def interrupted(signum: int) -> typer.Exit:
    """The one line said on a signal, and the exit to raise."""
    where = f" while working on {current['file']}" if current["file"] else ""
    name = (
        "interrupted (Ctrl-C)"
        if signum == signal.SIGINT
        else f"stopped by {signal.Signals(signum).name}"
    )
    _say(f"haulcli: {name}{where}; finished logs' outputs are kept, no partial file is left")
    return typer.Exit(code=128 + signum)


def reflowed(doc: str | None) -> str | None:
    """A command's docstring with each paragraph on one line, for ``--help`` to wrap at the
    terminal's width (typer keeps a docstring's own line breaks after its first
    paragraph, which breaks sentences mid-line on a wide terminal)."""
    if doc is None:
        return None
    paragraphs = inspect.cleandoc(doc).split("\n\n")
    return "\n\n".join(" ".join(line.strip() for line in p.splitlines()) for p in paragraphs)


def guarded(command):
    """Run a command so that nothing but a clear line and an exit code comes out (its
    docstring reflowed for ``--help``)."""

    @functools.wraps(command)
    def run(*args, **kwargs):
        install_signal_handlers()
        received["signum"] = None
        try:
            return command(*args, **kwargs)
        except (typer.Exit, typer.Abort, SystemExit):
            raise
        except KeyboardInterrupt:
            raise interrupted(signal.SIGINT) from None
        except Stopped as stop:
            raise interrupted(stop.signum) from None
        except BrokenPipeError:
            raise typer.Exit(code=1) from None
        except Exception as exc:
            if current["debug"]:
                raise
            where = f" on {current['file']}" if current["file"] else ""
            _say(
                f"haulcli: internal error{where}: {type(exc).__name__}: {exc}. This is a bug: "
                "please report it with the command and the log (--debug shows the traceback)"
            )
            raise typer.Exit(code=1) from None
        finally:
            current["file"] = None

    run.__doc__ = reflowed(command.__doc__)
    return run


def main(app) -> None:
    """Console-script entry: signals first, then the app, with Ctrl-C at any point
    (start-up included) one line and exit 130."""
    install_signal_handlers()
    if "--debug" in sys.argv[1:]:
        current["debug"] = True
    try:
        app()
    except KeyboardInterrupt:
        _say("haulcli: interrupted (Ctrl-C)")
        sys.exit(130)
    except Stopped as stop:
        _say(f"haulcli: stopped by {signal.Signals(stop.signum).name}")
        sys.exit(128 + stop.signum)
