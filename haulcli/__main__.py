"""``python -m haulcli`` and the ``haulcli`` console script.

Ctrl-C or SIGTERM while the command line is still loading says one line, not a
traceback: the signal handlers go in before anything heavy is imported.
"""

import signal
import sys


def main() -> None:
    """Start the command line."""
    try:
        from haulcli.cli import _guard

        _guard.install_signal_handlers()
        from haulcli.cli import app
    except KeyboardInterrupt:
        sys.stderr.write("haulcli: interrupted (Ctrl-C)\n")
        sys.exit(128 + signal.SIGINT)
    except BaseException as exc:  # a signal while loading (Stopped)
        signum = getattr(exc, "signum", None)
        if signum is None:
            raise
        sys.stderr.write(f"haulcli: stopped by {signal.Signals(signum).name}\n")
        sys.exit(128 + signum)
    _guard.main(app)


if __name__ == "__main__":
    main()
