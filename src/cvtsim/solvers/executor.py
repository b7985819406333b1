"""Where the chunks of a large batch run: in this process (the default), in
local worker processes, or on a ``dask.distributed`` cluster.

An :class:`Executor` has one method, :meth:`Executor.map`: apply a function
to each chunk and return the results in the chunks' order. The function must
be picklable: a top-level function, with its fixed arguments bound by
:func:`functools.partial`::

    >>> import functools, numpy as np
    >>> rows = np.arange(10.0)
    >>> chunks = [rows[s] for s in split(len(rows), 4)]
    >>> SerialExecutor().map(functools.partial(np.multiply, 2.0), chunks)
    [array([0., 2., 4., 6.]), array([ 8., 10., 12., 14.]), array([16., 18.])]

:func:`get_executor` turns what a user gives (nothing, a number of workers,
a scheduler address, an executor) into an executor. Nothing means this
process: a library does not fork its host unasked (a fork copies the host's
locks, its open files and its memory), and on a shared or busy machine
worker processes gain nothing (10,000 designs: 1.20 s in this process
against 1.66 s in two, with the two cores taken by other work). Worker
processes are forked only when asked for, and never from a threaded host
(a Jupyter kernel, a web server): a lock another thread holds at the fork
would never be released in the child. ``dask.distributed`` is an optional extra
(``pip install 'cvtsim[dask]'``), imported only when a scheduler is named.
"""

from __future__ import annotations

import multiprocessing as mp
import operator
import os
import pickle
import socket
import sys
import threading
from concurrent.futures import ProcessPoolExecutor

from cvtsim.errors import ParameterError

#: What to install for :class:`DaskExecutor`.
DASK_EXTRA = "pip install 'cvtsim[dask]'"

#: How long :class:`DaskExecutor` waits to connect to a scheduler [s].
CONNECT_TIMEOUT = 10.0


class Executor:
    """Runs ``fn`` over chunks of a batch; see :meth:`map`.

    Executors are context managers: leaving the ``with`` block releases what
    the executor holds (worker processes, a dask client it opened).
    """

    #: How many chunks it runs at the same time (a guide for the chunk size).
    parallelism: int = 1

    def map(self, fn, chunks) -> list:
        """``[fn(chunk) for chunk in chunks]``, in the chunks' order."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the executor holds; it is not used afterwards."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class SerialExecutor(Executor):
    """Every chunk in this process, one after the other."""

    parallelism = 1

    def map(self, fn, chunks) -> list:
        return [fn(chunk) for chunk in chunks]

    def __repr__(self):
        return "SerialExecutor()"


def available_cpus() -> int:
    """The CPUs this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on every platform
        return max(1, os.cpu_count() or 1)


def one_blas_thread():
    """A context in which numpy's BLAS library runs on one thread (its own
    setting back afterwards). The integrators' matrix products are small
    (a dozen stages by a few thousand rows), and a thread a CPU gains
    nothing on them: in one process the threads spin (twice the instructions
    for 10,000 ratios), and in several they wait on each other (1e5 designs
    took 3.4 s in two processes against 2.3 s in one)."""
    from threadpoolctl import threadpool_limits  # noqa: PLC0415 (only for a large batch)

    return threadpool_limits(limits=1, user_api="blas")


def host_is_threaded() -> bool:
    """Whether this process runs Python threads besides the calling one (a
    Jupyter kernel's, a web server's, a GUI's). The BLAS library's own
    threads do not count: it readies them for a fork itself."""
    return threading.active_count() > 1


def can_fork() -> bool:
    """Whether worker processes can be forked: on Linux, from a host with no
    other Python thread. They then start in milliseconds with everything this
    process has imported."""
    return (sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()
            and not host_is_threaded())


class ProcessExecutor(Executor):
    """Chunks shared out to ``workers`` local processes (default: the CPUs
    this process may use), this process being one of them: it takes every
    ``workers``-th chunk itself while ``workers - 1`` forked processes take
    the others as they come free. Where processes cannot be forked (not on
    Linux, or a host with other threads: see :func:`can_fork`), or for one
    worker or one chunk, the chunks run in this process.
    """

    def __init__(self, workers: int | None = None):
        self.workers = available_cpus() if workers is None else check_workers(workers)

    @property
    def parallelism(self) -> int:
        return self.workers if can_fork() else 1

    def map(self, fn, chunks) -> list:
        chunks = list(chunks)
        workers = min(self.workers, len(chunks))
        if workers <= 1 or not can_fork():
            return [fn(chunk) for chunk in chunks]
        _check_picklable(fn)
        mine = range(0, len(chunks), workers)
        results: list = [None] * len(chunks)
        # (One BLAS thread a process, set before the fork so that the
        # workers inherit it: see one_blas_thread.)
        with one_blas_thread(), ProcessPoolExecutor(
                workers - 1, mp_context=mp.get_context("fork")) as pool:
            jobs = {k: pool.submit(fn, chunk) for k, chunk in enumerate(chunks)
                    if k % workers}
            for k in mine:
                results[k] = fn(chunks[k])
            for k, job in jobs.items():
                results[k] = job.result()
        return results

    def __repr__(self):
        return f"ProcessExecutor(workers={self.workers})"


class DaskExecutor(Executor):
    """Chunks sent to a ``dask.distributed`` cluster.

    ``address_or_client`` is a scheduler's address (``"tcp://host:8786"``),
    for which a client is opened here and closed by :meth:`close`, or a
    ``distributed.Client`` (or a cluster object such as ``LocalCluster``)
    that the caller keeps. The function and the chunks are sent to the
    workers, which need cvtsim installed.
    """

    def __init__(self, address_or_client, *, timeout: float = CONNECT_TIMEOUT,
                 field: str = "scheduler"):
        distributed = _import_distributed(field, address_or_client)
        self._owned = False
        if isinstance(address_or_client, distributed.Client):
            self.client = address_or_client
        elif isinstance(address_or_client, str) or hasattr(address_or_client,
                                                          "scheduler_address"):
            if isinstance(address_or_client, str) and not address_or_client.strip():
                raise ParameterError(field, address_or_client, _SCHEDULER_ALLOWED)
            self.client = _connect(distributed, address_or_client, timeout, field)
            self._owned = True
        else:
            raise ParameterError(field, address_or_client, _SCHEDULER_ALLOWED)

    @property
    def parallelism(self) -> int:
        workers = self.client.scheduler_info().get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))

    def map(self, fn, chunks) -> list:
        chunks = list(chunks)
        if not chunks:
            return []
        futures = self.client.map(fn, chunks, pure=False)
        return self.client.gather(futures)

    def close(self) -> None:
        if self._owned:
            self._owned = False
            self.client.close()

    def __repr__(self):
        scheduler = getattr(self.client, "scheduler", None)
        return f"DaskExecutor({getattr(scheduler, 'address', None)!r})"


_SCHEDULER_ALLOWED = ("must be a dask scheduler's address, e.g. 'tcp://127.0.0.1:8786', "
                      "or a distributed.Client")
_EXECUTOR_ALLOWED = ("must be None (this process), a dask scheduler's address "
                     "such as 'tcp://127.0.0.1:8786', a distributed.Client, or a "
                     "cvtsim.solvers.executor.Executor")


def _import_distributed(field, value):
    try:
        import distributed  # noqa: PLC0415 (optional, imported only when asked for)
    except ImportError:
        raise ParameterError(
            field, value, f"needs dask.distributed, which is not installed: {DASK_EXTRA}"
        ) from None
    return distributed


def _connect(distributed, address, timeout, field):
    where = address if isinstance(address, str) else getattr(address, "scheduler_address",
                                                             address)
    try:
        if isinstance(address, str):
            _probe(address, timeout)
        return distributed.Client(address, timeout=timeout, set_as_default=False)
    except ValueError as error:  # dask's own words on an address it cannot read
        raise ParameterError(
            field, where, f"{_SCHEDULER_ALLOWED} ({' '.join(str(error).split())[:120]})"
        ) from None
    except Exception as error:  # noqa: BLE001 (refused, timed out, not a scheduler, ...)
        reason = " ".join(str(error).split()) or type(error).__name__
        raise ParameterError(
            field, where,
            f"cannot connect to a dask scheduler there within {timeout:g} s ({reason[:120]})",
        ) from None


#: The largest first message a dask scheduler's greeting may announce [bytes]
#: (its handshake is a few hundred): a larger length is not dask's.
_GREETING_MAX = 1 << 26


def _probe(address: str, timeout: float) -> None:
    """Open a plain connection to a TCP scheduler address and wait, within
    ``timeout``, for the greeting a dask scheduler sends at once (its
    handshake, a message whose 8-byte length leads), so that a wrong address
    fails here (an OSError) before a dask client exists: a closed port at
    once, and a server that is not a scheduler (a web server, which waits
    for a request) within ``timeout``, where the client would wait on."""
    from distributed.comm import parse_address, parse_host_port  # noqa: PLC0415
    from distributed.comm.registry import get_backend  # noqa: PLC0415

    scheme, location = parse_address(address)
    get_backend(scheme)  # a ValueError naming the known schemes
    if scheme != "tcp":
        return
    host, port = parse_host_port(location)
    with socket.create_connection((host, port), timeout=timeout) as sock:
        sock.settimeout(timeout)
        try:
            head = sock.recv(8, socket.MSG_WAITALL)
        except TimeoutError:
            raise OSError(f"something answers at {host}:{port} but sends no dask greeting: "
                          "not a dask scheduler") from None
    if len(head) < 8:
        raise OSError(f"{host}:{port} closed the connection without a dask greeting: "
                      "not a dask scheduler")
    if not 0 < int.from_bytes(head, sys.byteorder) <= _GREETING_MAX:
        raise OSError(f"{host}:{port} answers, but not as a dask scheduler does")


def _check_picklable(fn) -> None:
    try:
        pickle.dumps(fn)
    except (pickle.PicklingError, AttributeError, TypeError) as error:
        raise TypeError(
            f"fn = {fn!r}: must be picklable to run in worker processes: a top-level "
            f"function, with its arguments bound by functools.partial ({error})"
        ) from None


def check_workers(workers) -> int:
    """``workers`` as a whole number of at least 1, else :class:`ParameterError`."""
    return _whole(workers, "workers", 1)


def _whole(value, name: str, least: int) -> int:
    try:
        number = None if isinstance(value, bool) else operator.index(value)
    except TypeError:
        number = None
    if number is None or number < least:
        raise ParameterError(name, value, f"must be a whole number of at least {least}")
    return number


def get_executor(executor=None, scheduler=None, workers: int | None = None) -> Executor:
    """The executor for what the user gave.

    - nothing: a :class:`SerialExecutor` (this process);
    - ``workers``: a :class:`ProcessExecutor` with that many local processes
      (``workers=1``: this process); :func:`available_cpus` gives one a CPU;
    - ``scheduler`` (or ``executor``) a dask scheduler's address, a
      ``distributed.Client`` or a cluster: a :class:`DaskExecutor`;
    - ``executor`` an :class:`Executor`: itself.

    >>> get_executor()
    SerialExecutor()
    >>> get_executor(workers=2)
    ProcessExecutor(workers=2)
    >>> ex = SerialExecutor(); get_executor(ex) is ex
    True
    """
    if executor is not None and scheduler is not None:
        raise ParameterError("scheduler", scheduler,
                             "give either scheduler or executor, not both")
    if workers is not None:
        check_workers(workers)
    named = scheduler if scheduler is not None else executor
    field = "scheduler" if scheduler is not None else "executor"
    if named is None:
        return SerialExecutor() if workers is None else ProcessExecutor(workers)
    if workers is not None:
        raise ParameterError(
            "workers", workers,
            f"applies to local worker processes only, not with {field} = {named!r}")
    if isinstance(named, Executor):
        if field == "scheduler":
            raise ParameterError(field, named, _SCHEDULER_ALLOWED)
        return named
    if isinstance(named, str) or _is_dask_object(named):
        return DaskExecutor(named, field=field)
    raise ParameterError(field, named,
                         _SCHEDULER_ALLOWED if field == "scheduler" else _EXECUTOR_ALLOWED)


def _is_dask_object(value) -> bool:
    """A distributed.Client or cluster, recognised without importing dask."""
    return type(value).__module__.split(".")[0] == "distributed"


def split(n_rows: int, chunk: int) -> list[slice]:
    """Slices that cut ``n_rows`` rows into chunks of ``chunk`` rows (the
    last one shorter), in order.

    >>> split(10, 4)
    [slice(0, 4, None), slice(4, 8, None), slice(8, 10, None)]
    >>> split(0, 4)
    []
    """
    n_rows, chunk = _whole(n_rows, "n_rows", 0), _whole(chunk, "chunk", 1)
    return [slice(start, min(start + chunk, n_rows)) for start in range(0, n_rows, chunk)]
