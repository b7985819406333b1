"""For the tests of written files: a file's permission bits, and a reader
of a FIFO in a thread (a FIFO's writer waits for one)."""

import os
import stat
import threading


def mode(path) -> int:
    """The permission bits of ``path`` (its link followed)."""
    return stat.S_IMODE(os.stat(path).st_mode)


def read_fifo(path, into: list) -> threading.Thread:
    """A reader of the FIFO ``path`` in a thread, its bytes appended to ``into``."""
    def read():
        with open(path, "rb") as handle:
            into.append(handle.read())

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return reader
