"""A request overtaken by a newer one is dropped, not queued.

The page numbers its requests of each kind (a run, the sweep, the optima,
...) in the order it sends them, ``seq``, under an id of its own,
``client``; it aborts the fetch of an older one when it sends a newer one.
The server computes one request of a kind (for a client) at a time; a
request whose number is no longer the newest seen for its kind when its
turn comes is answered "overtaken" without being computed. A request
without a number is always computed (a script's).
"""

from __future__ import annotations

import contextlib
import threading
from collections import defaultdict


class LatestOnly:
    """The newest request number seen for each ``(client, kind)``, and one
    lock a kind, so that a kind's requests are computed one after another."""

    def __init__(self):
        self._newest: dict = {}
        self._guard = threading.Lock()
        self._locks: defaultdict = defaultdict(threading.Lock)

    def arrive(self, client: str, kind: str, seq: int | None) -> None:
        """Note a request's arrival (before it waits for its turn)."""
        if seq is None:
            return
        with self._guard:
            key = (client, kind)
            self._newest[key] = max(self._newest.get(key, seq), seq)

    def lock(self, kind: str) -> threading.Lock:
        """The lock that ``kind``'s requests take in turn."""
        with self._guard:
            return self._locks[kind]

    def is_newest(self, client: str, kind: str, seq: int | None) -> bool:
        """Whether the request is still the newest of its kind."""
        if seq is None:
            return True
        with self._guard:
            return self._newest.get((client, kind), seq) <= seq

    @contextlib.contextmanager
    def turn(self, client: str, kind: str, seq: int | None):
        """Wait for ``kind``'s turn; yield whether the request is still the
        newest (compute it) or has been overtaken (do not)."""
        self.arrive(client, kind, seq)
        with self.lock(kind):
            yield self.is_newest(client, kind, seq)
