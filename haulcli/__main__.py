"""``python -m haulcli`` and the ``haulcli`` console script.

Ctrl-C or SIGTERM while the command line is still loading says one line, not a
traceback: before anything is imported each signal is only remembered (an exception
raised in the middle of an import can surface where nothing can catch it, in a
callback of the import machinery), and once the command line has loaded, one that came
is said in a line and exits 128 + its number.
"""

import signal
import sys

#: The signals received while the command line loads, in order.
_received: list[int] = []


def _remember(signum, _frame) -> None:
    _received.append(signum)


def _hold_signals() -> dict:
    """Remember SIGINT, SIGTERM and SIGHUP instead of acting on them (a signal the
    process ignores stays ignored); returns the handlers to put back."""
    held = {}
    for name, default in (
        ("SIGINT", signal.default_int_handler),
        ("SIGTERM", signal.SIG_DFL),
        ("SIGHUP", signal.SIG_DFL),
    ):
        signum = getattr(signal, name, None)
        if signum is not None and signal.getsignal(signum) is default:
            held[signum] = signal.signal(signum, _remember)
    return held


def _stop_line(signum: int) -> None:
    """Say the one line of a signal and exit 128 + its number."""
    if signum == signal.SIGINT:
        sys.stderr.write("haulcli: interrupted (Ctrl-C)\n")
    else:
        sys.stderr.write(f"haulcli: stopped by {signal.Signals(signum).name}\n")
    sys.exit(128 + signum)


def main() -> None:
    """Start the command line."""
    held = _hold_signals()
    try:
        from haulcli.cli import _guard, app

        for signum, handler in held.items():
            signal.signal(signum, handler)
        _guard.install_signal_handlers()
        if _received:
            _stop_line(_received[0])
        _guard.main(app)
    except KeyboardInterrupt:
        _stop_line(signal.SIGINT)
    except BaseException as exc:  # a signal between loading and the command (Stopped)
        signum = getattr(exc, "signum", None)
        if signum is None:
            raise
        _stop_line(signum)


if __name__ == "__main__":
    main()
