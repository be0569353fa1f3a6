"""Calls of one object's methods made in order on a thread of their own, so a tally that
only needs its inputs (the fatigue count) runs beside the rest of a chunk's work.

numpy lets go of the interpreter in its loops over arrays, so on a machine with a
second core the two overlap; on one core they take turns, as they would one after the
other. The calls are made in the order given, one at a time, so the object's results
are the same as if they had been made in place; at most ``depth`` calls wait, so what is
held stays a few chunks' inputs. An exception in a call is raised by the next
:meth:`InOrder.call` or by :meth:`InOrder.result`; the calls after it are not made.
"""

from __future__ import annotations

import queue
import threading
import weakref
from typing import Any, Generic, TypeVar

T = TypeVar("T")

#: How long the thread waits for a call before it checks whether its owner is gone. [s]
_POLL_S = 0.5


class InOrder(Generic[T]):
    """``target``'s methods called in order on one daemon thread.

    Parameters
    ----------
    target : object
        The object whose methods are called; it is not to be used otherwise until
        :meth:`result` has returned it.
    depth : int
        Calls that may wait before :meth:`call` waits for the thread.
    name : str
        The thread's name.
    """

    def __init__(self, target: T, depth: int = 2, name: str = "haulcli-tally"):
        self._target = target
        self._calls: queue.Queue[tuple[str, tuple, dict] | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._done = threading.Event()
        self._closed = False
        stop = threading.Event()
        work = (target, self._calls, weakref.ref(self), stop)
        self._thread = threading.Thread(target=_work, args=work, name=name, daemon=True)
        self._thread.start()
        # An owner dropped half way (an error, a stop) lets its thread end.
        weakref.finalize(self, stop.set)

    def call(self, method: str, *args: Any, **kwargs: Any) -> None:
        """Have ``target.<method>(*args, **kwargs)`` called after the calls before it."""
        if self._closed:
            raise RuntimeError("InOrder: a call after the result was taken")
        self._raise()
        self._calls.put((method, args, kwargs))

    def result(self) -> T:
        """Wait for every call to be made and return the target (raising the first
        exception a call raised)."""
        if not self._closed:
            self._closed = True
            self._calls.put(None)
            self._done.wait()
        self._raise()
        return self._target

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error


def _work(
    target: Any, calls: queue.Queue, owner: weakref.ref[InOrder], stop: threading.Event
) -> None:
    # The owner is held weakly, so dropping it ends the thread (at the next poll).
    failed = False
    while True:
        try:
            item = calls.get(timeout=_POLL_S)
        except queue.Empty:
            if stop.is_set() or owner() is None:
                return
            continue
        me = owner()
        if item is None:
            if me is not None:
                me._done.set()
            return
        if failed:
            continue
        method, args, kwargs = item
        try:
            getattr(target, method)(*args, **kwargs)
        except BaseException as error:  # raised to the owner, on its next call
            failed = True
            if me is not None:
                me._error = error
        del me
