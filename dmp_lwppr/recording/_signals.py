"""SIGTERM and SIGHUP as an exception, so that staged outputs are cleaned up.

Inside :func:`signal_handlers` the two signals raise :class:`Terminated` (the command line
installs it), so ``with`` blocks holding staged files (:class:`~._files.OutputSet`)
remove them; :func:`_signals_blocked` holds SIGTERM, SIGHUP and SIGINT back while a
commit renames its outputs.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

__all__ = ["Terminated", "signal_handlers"]


class Terminated(Exception):
    """SIGTERM or SIGHUP arrived (see :func:`signal_handlers`)."""


def _raise_terminated(signum: int, _frame: object) -> None:
    raise Terminated(f"terminated by {signal.Signals(signum).name}")


@contextlib.contextmanager
def signal_handlers() -> Iterator[None]:
    """Inside the block, SIGTERM and SIGHUP raise :class:`Terminated`, so ``with`` blocks
    clean up their staged files; the previous handlers are restored after it.

    Only in the main thread (elsewhere it changes nothing).
    """
    old = {}
    with contextlib.suppress(ValueError):  # not the main thread
        for sig in (signal.SIGTERM, signal.SIGHUP):
            old[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    sigs = {signal.SIGTERM, signal.SIGHUP, signal.SIGINT}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, OSError, ValueError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
