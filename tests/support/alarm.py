"""A guard against hangs for the property tests: a call that must return
within so many seconds (SIGALRM), else :class:`Hang`."""

import signal


class Hang(Exception):
    pass


def with_guard(fn, seconds: int):
    """``fn()``, or :class:`Hang` if it has not returned within ``seconds``."""
    def alarm(signum, frame):
        raise Hang(f"no result within {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        return fn()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
