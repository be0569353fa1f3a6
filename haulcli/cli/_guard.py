"""No traceback, anywhere: signals, interruptions and unexpected errors as one line.

Every command runs inside :func:`guarded`. SIGTERM and SIGHUP become :class:`Stopped`
(SIGINT is Python's ``KeyboardInterrupt``), so the ``with`` blocks of the writers unwind
and remove their temporary files; the command then says one line and exits 128 + the
signal number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP). Each signal is also
remembered, and raised again at the next chunk, in case a library swallowed the exception
it raised (:func:`raise_if_signalled`). Anything unexpected
becomes one line naming the log being worked on and asking for a bug report; the
traceback is shown only with ``--debug``. Once the command has finished (:func:`main`),
a signal while the interpreter shuts down ends the process at once, quietly, with the
command's own exit code (:func:`finished`): its outputs are whole and its line said.
"""

from __future__ import annotations

import functools
import gc
import inspect
import os
import signal
import sys
import threading
from typing import Any

import typer

#: The log being worked on, for the message of an unexpected error.
current: dict[str, Any] = {"file": None, "debug": False}


class Stopped(BaseException):
    """The process was told to stop by a signal (not an error of the data)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


#: The last signal received, remembered: a library that swallows the exception a signal
#: raises in its callbacks (pyarrow does, turning a timestamp into Python) cannot lose it;
#: the analysis checks it at every chunk (:func:`raise_if_signalled`).
received: dict = {"signum": None}


def _in_import_machinery(frame) -> bool:
    """Whether the signal came while Python's import machinery runs its own code, or a
    ``weakref.finalize`` callback runs: an exception raised there surfaces in a callback
    that prints it with a traceback and carries on (``Exception ignored in ...
    _get_module_lock``, ``Exception ignored in: <finalize object ...>``)."""
    depth = 0
    while frame is not None and depth < 8:
        code = frame.f_code
        if code.co_filename.startswith("<frozen importlib"):
            return True
        if code.co_name == "__call__" and code.co_filename.endswith("weakref.py"):
            return True
        frame, depth = frame.f_back, depth + 1
    return False


def _again(signum: int) -> None:
    """Send the signal again in a moment, once the import machinery is past that point."""
    timer = threading.Timer(0.01, os.kill, (os.getpid(), signum))
    timer.daemon = True
    timer.start()


def _stop(signum, frame):
    received["signum"] = signum
    if _in_import_machinery(frame):
        _again(signum)
        return
    raise Stopped(signum)


def _interrupt(signum, frame):
    received["signum"] = signum
    if _in_import_machinery(frame):
        _again(signum)
        return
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


def _handlers() -> dict:
    """The handlers of SIGINT, SIGTERM and SIGHUP now (main thread only: none elsewhere)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    names = ("SIGINT", "SIGTERM", "SIGHUP")
    return {s: signal.getsignal(s) for s in (getattr(signal, n, None) for n in names) if s}


def _restore(saved: dict) -> None:
    for signum, handler in saved.items():
        if handler is not None:  # one not set from Python: left as it is
            signal.signal(signum, handler)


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
        saved = _handlers()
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
            _restore(saved)  # a library caller, a test runner, keeps its own handlers

    run.__doc__ = reflowed(command.__doc__)
    return run


def _exit_code(code) -> int:
    """The process's exit code for ``SystemExit(code)``."""
    if code is None:
        return 0
    return code if isinstance(code, int) else 1


def finished(code: int) -> None:
    """The command has finished with exit ``code``: from now on SIGINT, SIGTERM and
    SIGHUP (those of :func:`install_signal_handlers`) end the process at once with that
    code, saying nothing. Python would otherwise raise the interruption wherever the
    shutdown is (waiting for a thread in ``threading._shutdown``, an ``atexit`` hook)
    and print its traceback."""
    if threading.current_thread() is not threading.main_thread():
        return
    # What is left is freed with the process: the collector's last full pass over every
    # object the loaded modules hold (a few tenths of a second at exit) is skipped.
    gc.freeze()

    def quietly(_signum, _frame):
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # a closed pipe: nothing more can be said anyway
                pass
        os._exit(code)

    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None and signal.getsignal(signum) in (_interrupt, _stop):
            signal.signal(signum, quietly)


def main(app) -> None:
    """Console-script entry: signals first, then the app, with Ctrl-C at any point
    (start-up included) one line and exit 130, and none after the command has finished
    (:func:`finished`)."""
    code = 1
    try:
        try:
            install_signal_handlers()
            if "--debug" in sys.argv[1:]:
                current["debug"] = True
            app()
            code = 0
        except SystemExit as done:
            code = _exit_code(done.code)
            raise
        except KeyboardInterrupt:
            code = 130
            _say("haulcli: interrupted (Ctrl-C)")
            sys.exit(code)
        except Stopped as stop:
            code = 128 + stop.signum
            _say(f"haulcli: stopped by {signal.Signals(stop.signum).name}")
            sys.exit(code)
    finally:
        finished(code)


def on_log(path: str) -> None:
    """Called before each log of a command over many: named by the guard should something
    unexpected happen."""
    current["file"] = path


def on_chunk(_rows: int) -> None:
    """Called at every chunk of a log: a signal a library swallowed is raised again."""
    raise_if_signalled()
