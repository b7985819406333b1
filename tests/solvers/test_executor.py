"""The executors: same results, in order, wherever the chunks run."""

import functools
import http.server
import os
import socket
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from cvtsim.errors import ParameterError
from cvtsim.simulate import simulate_batch
from cvtsim.solvers import executor as ex
from cvtsim.solvers.executor import (
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    get_executor,
    split,
)

# Eq 16's shape with the paper's coefficients: any pure numpy function would do.
COEFFICIENTS = [-1.4879e-6, 8.3945e-3, 7.8578]
#: Chunks of unequal lengths, so that results out of order cannot look right.
SPEEDS = np.linspace(1600.0, 3800.0, 23)
CHUNKS = [SPEEDS[s] for s in split(len(SPEEDS), 5)]
TORQUE = functools.partial(np.polyval, COEFFICIENTS)


def expected():
    return [np.polyval(COEFFICIENTS, chunk) for chunk in CHUNKS]


def same(results, wanted):
    """Equal to the last bit: the same arithmetic on the same values, in
    whichever process it runs."""
    return len(results) == len(wanted) and all(
        np.array_equal(a, b) for a, b in zip(results, wanted))


def pid_of(_chunk):
    return os.getpid()


def bad_mass(chunk):
    raise ParameterError("mass", float(chunk[0]), "must be greater than zero")


def fail_on_third(chunk):
    if chunk[0] == CHUNKS[2][0]:
        raise ValueError("third chunk")
    return chunk


needs_fork = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="worker processes are forked on Linux only")


def forks_here(request) -> bool:
    """Whether this process can fork the test's workers. Where an earlier
    test left a thread running (dask's offload thread), this process is a
    threaded host, never forked: the test then runs in a fresh process,
    which must pass, and False says that it did."""
    if ex.can_fork():
        return True
    if os.environ.get("CVTSIM_TEST_FRESH"):
        pytest.fail("a fresh process that cannot fork")
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0", request.node.nodeid],
        cwd=request.config.rootpath, env=dict(os.environ, CVTSIM_TEST_FRESH="1"),
        capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:]
    return False


# -- split --------------------------------------------------------------------

@pytest.mark.parametrize("n_rows, chunk", [(23, 5), (20, 5), (1, 5), (5, 1), (7, 100)])
def test_split_covers_every_row_once_in_order(n_rows, chunk):
    slices = split(n_rows, chunk)
    rows = np.concatenate([np.arange(n_rows)[s] for s in slices])
    assert np.array_equal(rows, np.arange(n_rows))
    assert all(s.stop - s.start == chunk for s in slices[:-1])
    assert 1 <= slices[-1].stop - slices[-1].start <= chunk
    assert len(slices) == -(-n_rows // chunk)


def test_split_of_nothing_and_numpy_integers():
    assert split(0, 3) == []
    assert split(np.int64(4), np.int32(3)) == [slice(0, 3), slice(3, 4)]


@pytest.mark.parametrize("n_rows, chunk, field", [
    (10, 0, "chunk"), (10, 2.5, "chunk"), (-1, 3, "n_rows"), (True, 3, "n_rows"),
    ("10", 3, "n_rows"),
])
def test_split_rejects_bad_sizes(n_rows, chunk, field):
    with pytest.raises(ParameterError, match=f"^{field} = .*: must be a whole number") as error:
        split(n_rows, chunk)
    assert error.value.field == field


# -- local executors ----------------------------------------------------------

def test_serial_executor():
    assert same(SerialExecutor().map(TORQUE, CHUNKS), expected())
    assert SerialExecutor().map(TORQUE, []) == []


def _blas_threads(_chunk):
    from threadpoolctl import threadpool_info

    return sorted({lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"})


@needs_fork
def test_worker_processes_use_one_blas_thread_each(request):
    """While chunks run in forked processes, every process (this one too)
    has numpy's BLAS on one thread: a thread a CPU in each of them made a
    batch of 1e5 designs slower in two processes than in one. Afterwards
    this process has its threads back."""
    from threadpoolctl import threadpool_limits

    if not forks_here(request):
        return
    with threadpool_limits(limits=2, user_api="blas"):
        if _blas_threads(None) != [2]:
            pytest.skip("no BLAS library that threadpoolctl can set to two threads")
        out = ProcessExecutor(workers=2).map(_blas_threads, [0, 1, 2, 3])
        assert out == [[1]] * 4
        assert _blas_threads(None) == [2]


def test_a_large_batch_in_this_process_uses_one_blas_thread(monkeypatch, reference):
    """A batch of process_min designs or more runs with one BLAS thread even
    in this process alone (more only spin on the integrators' small
    products), and the setting is back afterwards."""
    from threadpoolctl import threadpool_limits

    from cvtsim.solvers.exact import batch

    seen = []
    real = batch._solve_share

    def spy(model, settings, acc):
        seen.append(_blas_threads(None))
        return real(model, settings, acc)

    monkeypatch.setattr(batch, "_solve_share", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        if _blas_threads(None) != [2]:
            pytest.skip("no BLAS library that threadpoolctl can set to two threads")
        simulate_batch(reference, np.linspace(7.0, 8.0, 2048), workers=1)
        assert seen and all(threads == [1] for threads in seen)
        assert _blas_threads(None) == [2]


@pytest.mark.parametrize("workers", [1, 2, 3, 8])
def test_process_executor_same_results_in_order(workers):
    assert same(ProcessExecutor(workers).map(TORQUE, CHUNKS), expected())


def test_process_executor_takes_iterators():
    assert same(ProcessExecutor(2).map(TORQUE, iter(CHUNKS)), expected())


@needs_fork
def test_process_executor_uses_other_processes_and_this_one(request):
    if not forks_here(request):
        return
    pids = ProcessExecutor(2).map(pid_of, CHUNKS)
    # With 2 workers this process takes chunks 0, 2, 4 and one worker 1, 3.
    assert pids[0::2] == [os.getpid()] * 3
    assert os.getpid() not in pids[1::2]


def test_one_worker_runs_in_this_process():
    assert ProcessExecutor(1).map(pid_of, CHUNKS) == [os.getpid()] * len(CHUNKS)


def test_without_fork_the_chunks_run_here(monkeypatch):
    monkeypatch.setattr(ex, "can_fork", lambda: False)
    pool = ProcessExecutor(4)
    assert pool.map(pid_of, CHUNKS) == [os.getpid()] * len(CHUNKS)
    assert pool.parallelism == 1


@pytest.mark.parametrize("workers", [1, 2])
def test_an_error_in_a_chunk_reaches_the_caller(workers):
    with pytest.raises(ValueError, match="third chunk"):
        ProcessExecutor(workers).map(fail_on_third, CHUNKS)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_parameter_error_in_a_worker_arrives_whole(workers):
    """Not a broken pool: the caller gets cvtsim's one-line error."""
    chunks = [np.array([-float(k)]) for k in range(1, 4)]
    with pytest.raises(ParameterError) as error:
        ProcessExecutor(workers).map(bad_mass, chunks)
    assert (error.value.field, error.value.allowed) == ("mass", "must be greater than zero")
    assert str(error.value).startswith("mass = -")


@needs_fork
def test_a_function_that_cannot_be_pickled_is_named(request):
    if not forks_here(request):
        return
    with pytest.raises(TypeError, match="must be picklable.*functools.partial"):
        ProcessExecutor(2).map(lambda chunk: chunk, CHUNKS)


def test_executors_are_context_managers():
    with ProcessExecutor(2) as pool:
        assert same(pool.map(TORQUE, CHUNKS), expected())


# -- get_executor ---------------------------------------------------------------

def test_get_executor_defaults_to_this_process():
    """A library does not fork its host unasked: worker processes only for
    a number of workers."""
    assert isinstance(get_executor(), SerialExecutor)
    assert isinstance(get_executor(workers=3), ProcessExecutor)
    assert get_executor(workers=3).workers == 3


# -- the host -------------------------------------------------------------------

@pytest.fixture
def threaded_host():
    """This process with a second Python thread running, as a Jupyter
    kernel or a web server has."""
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    yield
    stop.set()
    other.join()


def no_fork(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("forked")

    monkeypatch.setattr(os, "fork", refuse)


def test_a_threaded_host_is_never_forked(threaded_host, monkeypatch):
    """Worker processes asked for: the chunks run in this process, a fork
    could copy a lock that the other thread holds."""
    assert ex.host_is_threaded() and not ex.can_fork()
    no_fork(monkeypatch)
    pool = ProcessExecutor(2)
    assert pool.map(pid_of, CHUNKS) == [os.getpid()] * len(CHUNKS)
    assert pool.parallelism == 1


def test_a_large_batch_forks_no_threaded_host(threaded_host, monkeypatch, reference):
    no_fork(monkeypatch)
    ratios = np.linspace(7.0, 8.0, 2048)
    by_default = simulate_batch(reference, ratios)
    asked = simulate_batch(reference, ratios, workers=2)
    assert np.array_equal(by_default.traversal_time, asked.traversal_time)


def test_a_large_batch_forks_nothing_unasked(monkeypatch, reference):
    no_fork(monkeypatch)
    simulate_batch(reference, np.linspace(7.0, 8.0, 2048))



@pytest.mark.parametrize("workers", [None, 2])
def test_the_host_has_its_threads_after_a_batch(workers, reference, request):
    # (In a host left threaded by an earlier test, whose threads may end at any
    # time, the count is taken in a fresh process.)
    if threading.active_count() > 1 and not forks_here(request):
        return
    # numpy's BLAS keeps a pool of native threads that it starts, parks and
    # wakes as it likes (their count in /proc moves by one from one batch to
    # the next), so what is compared is what the host can see and set: its
    # Python threads and each BLAS library's thread setting.
    from threadpoolctl import threadpool_info

    def blas():
        return sorted((i["internal_api"], i["num_threads"]) for i in threadpool_info())

    before = threading.active_count(), blas()
    simulate_batch(reference, np.linspace(7.0, 8.0, 2048), workers=workers)
    assert (threading.active_count(), blas()) == before


HOST = textwrap.dedent("""
    import ctypes, sys
    import numpy as np
    calls = []
    real = ctypes.CDLL

    class Spy(real):
        def __getattr__(self, name):
            if name == "mallopt":
                calls.append(name)
            return super().__getattr__(name)

    ctypes.CDLL = Spy
    from cvtsim.io.vehiclefile import reference_vehicle
    from cvtsim.simulate import simulate_batch
    from cvtsim.solvers.exact import batch
    car = reference_vehicle()
    simulate_batch(car, np.linspace(7.0, 8.0, 2048))
    simulate_batch(car, np.linspace(7.0, 8.0, 2048), workers=2)
    assert not calls and not batch.freed_heap_kept(), calls
    batch.keep_freed_heap()
    assert batch.freed_heap_kept()
    print("ok", calls == ["mallopt"] or sys.platform != "linux")
""")


def test_a_batch_leaves_the_host_allocator_as_it_was():
    """glibc's M_TOP_PAD cannot be read or set back: the library leaves it
    alone, and only a process that asks (the cvtsim command) keeps freed
    heap."""
    out = subprocess.run([sys.executable, "-c", HOST], check=True, capture_output=True,
                         text=True).stdout.split()
    assert out == ["ok", "True"]


def test_get_executor_passes_an_executor_through():
    serial = SerialExecutor()
    assert get_executor(serial) is serial
    assert get_executor(executor=serial) is serial


@pytest.mark.parametrize("kwargs, field, words", [
    ({"executor": 3}, "executor", "must be None (this process), a dask scheduler"),
    ({"executor": np.polyval}, "executor", "or a cvtsim.solvers.executor.Executor"),
    ({"scheduler": 8786}, "scheduler", "must be a dask scheduler's address"),
    ({"scheduler": SerialExecutor()}, "scheduler", "must be a dask scheduler's address"),
    ({"workers": 0}, "workers", "must be a whole number of at least 1"),
    ({"workers": 2.0}, "workers", "must be a whole number of at least 1"),
    ({"workers": "2"}, "workers", "must be a whole number of at least 1"),
    ({"executor": SerialExecutor(), "workers": 2}, "workers",
     "applies to local worker processes only"),
    ({"executor": SerialExecutor(), "scheduler": "tcp://127.0.0.1:8786"}, "scheduler",
     "give either scheduler or executor, not both"),
])
def test_get_executor_rejects_bad_arguments(kwargs, field, words):
    with pytest.raises(ParameterError) as error:
        get_executor(**kwargs)
    assert error.value.field == field
    assert words in str(error.value)
    assert "\n" not in str(error.value)


def test_without_dask_the_message_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if missing
    with pytest.raises(ParameterError) as error:
        get_executor(scheduler="tcp://127.0.0.1:8786")
    assert str(error.value) == ("scheduler = tcp://127.0.0.1:8786: needs dask.distributed, "
                                "which is not installed: pip install 'cvtsim[dask]'")


# -- dask ---------------------------------------------------------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address, words", [
    ("nonsense", "must be a dask scheduler's address"),
    ("foo://127.0.0.1:1", "unknown address scheme"),
    ("", "must be a dask scheduler's address"),
])
def test_an_unreadable_scheduler_address(address, words):
    pytest.importorskip("distributed")
    with pytest.raises(ParameterError, match="^scheduler = ") as error:
        get_executor(scheduler=address)
    assert words in str(error.value)


def test_a_scheduler_that_is_not_there():
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(ParameterError) as error:
        get_executor(scheduler=address)
    assert str(error.value).startswith(f"scheduler = {address}: cannot connect to a dask "
                                       "scheduler there")


@pytest.fixture(scope="module")
def cluster():
    """One worker process with one thread: the chunks cross a process
    boundary, pickled, as on a real cluster."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as local:
        yield local


@pytest.mark.slow
def test_dask_executor_by_address_same_results_in_order(cluster):
    with get_executor(scheduler=cluster.scheduler_address) as dask:
        assert isinstance(dask, DaskExecutor)
        assert dask.parallelism == 1
        assert same(dask.map(TORQUE, CHUNKS), expected())
        assert dask.map(TORQUE, []) == []


@pytest.mark.slow
def test_dask_executor_leaves_a_given_client_open(cluster):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(cluster, set_as_default=False) as client:
        with get_executor(client) as dask:
            assert dask.client is client
        assert client.status == "running"
        assert same(DaskExecutor(client).map(TORQUE, CHUNKS), expected())


@pytest.mark.slow
def test_an_error_on_a_dask_worker_reaches_the_caller(cluster):
    with DaskExecutor(cluster.scheduler_address) as dask:
        with pytest.raises(ValueError, match="third chunk"):
            dask.map(fail_on_third, CHUNKS)
        with pytest.raises(ParameterError, match="^mass = -1: must be greater than zero$"):
            dask.map(bad_mass, [np.array([-1.0])])


@pytest.mark.slow
def test_a_batch_on_a_local_cluster_gives_the_local_rows(cluster, reference):
    """A batch of runs (a third of them slip) split into chunks: the rows on
    the dask worker are the rows of the local worker processes, exactly."""
    ratios = np.linspace(6.0, 10.0, 37)
    run = functools.partial(simulate_batch, reference, solver="exact")
    chunks = [ratios[s] for s in split(len(ratios), 8)]
    local = ProcessExecutor(2).map(run, chunks)
    with DaskExecutor(cluster.scheduler_address) as dask:
        remote = dask.map(run, chunks)
    assert len(remote) == len(local) == 5
    slipped = 0
    for a, b in zip(local, remote):
        for name, column in a.columns().items():
            assert np.array_equal(column, b.columns()[name], equal_nan=column.dtype != object)
        slipped += int(a.wheel_slip.sum())
    assert 0 < slipped < len(ratios)
    assert np.array_equal(np.concatenate([a.gearbox_ratio for a in remote]), ratios)


def test_executor_interface():
    with pytest.raises(NotImplementedError):
        Executor().map(TORQUE, CHUNKS)


def test_a_server_that_is_not_a_scheduler_is_refused_within_the_timeout():
    """A web server on the port accepts the connection but never greets as a
    dask scheduler does: refused within the timeout, not waited on."""
    pytest.importorskip("distributed")
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             http.server.BaseHTTPRequestHandler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.server_address[1]}"
    try:
        started = time.monotonic()
        with pytest.raises(ParameterError) as error:
            DaskExecutor(address, timeout=0.5)
        assert time.monotonic() - started < 5
    finally:
        server.shutdown()
        server.server_close()
    assert str(error.value).startswith(f"scheduler = {address}: cannot connect to a dask "
                                       "scheduler there within 0.5 s")
    assert "not a dask scheduler" in str(error.value)
