"""Running a black box over many inputs: serially, on a local process pool, or on a Dask cluster.

Every input row gets an index; its result never depends on which process ran it, in what order,
or in which chunk, so all executors give bitwise-identical records for a deterministic ``f``.

* ``"serial"``: in this process, ``f`` called directly (it need not be picklable).
* ``"process"``: a :class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes
  (``spawn`` start method by default: safe with threads, same behaviour on every OS).
* ``"dask"``: a ``distributed.Client`` at ``dask_address``, or ``"local"`` for a
  ``LocalCluster`` of ``workers`` processes with one thread each.

For the parallel executors ``f`` must be picklable (a top-level function or an instance of a
top-level class). It is pickled once per run; each worker process unpickles it and calls its
``setup()`` once, then keeps it for every later task (see :mod:`missionseq.covariance._worker`).
Samples are sent in chunks whose size adapts to ``f``'s measured time (about 0.2 s of work per
chunk, at most 256 samples) so the per-sample overhead stays well below a millisecond, while a
slow ``f`` is sent one sample at a time for load balance and fine-grained commits. At most two
chunks per worker are in flight, so an interruption loses at most those.

With a store (:class:`~missionseq.covariance.store.StoredRun`) every finished chunk is committed
before the next is requested; samples already stored are not recomputed (their stored inputs must
match the given inputs bit for bit).
"""
from __future__ import annotations

import math
import pickle
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.covariance import _worker
from missionseq.covariance.progress import ProgressCallback
from missionseq.covariance.samples import SampleRecord, evaluate_sample
from missionseq.covariance.store import StoredRun, StoreError
from missionseq.covariance.validation import CovarianceError

EXECUTORS = ("serial", "process", "dask")
TARGET_CHUNK_SECONDS = 0.2
MAX_CHUNK = 256
IN_FLIGHT_PER_WORKER = 2


class ExecutionError(CovarianceError):
    """The execution machinery failed (a worker died, the cluster is unreachable, f not picklable)."""


class _Backend(Protocol):
    """A per-run submission queue; :meth:`next_done` blocks until one chunk is finished."""

    workers: int

    def submit(self, indices: list[int], inputs: NDArray[np.float64]) -> None: ...

    def in_flight(self) -> int: ...

    def next_done(self) -> list[SampleRecord]: ...

    def cancel(self) -> None: ...


class _SerialBackend:
    workers = 1

    def __init__(self, f: Callable[[NDArray[np.float64]], Any]) -> None:
        self.f = f
        self.queue: deque[tuple[list[int], NDArray[np.float64]]] = deque()
        _worker.call_setup(f)

    def submit(self, indices: list[int], inputs: NDArray[np.float64]) -> None:
        self.queue.append((indices, inputs))

    def in_flight(self) -> int:
        return len(self.queue)

    def next_done(self) -> list[SampleRecord]:
        indices, inputs = self.queue.popleft()
        return [evaluate_sample(self.f, i, inputs[k]) for k, i in enumerate(indices)]

    def cancel(self) -> None:
        self.queue.clear()


def _pickled(f: object) -> tuple[str, bytes]:
    try:
        payload = pickle.dumps(f, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise ExecutionError(
            f"the black box {f!r} cannot be sent to worker processes ({exc}); make it a top-level "
            "function or an instance of a top-level class"
        ) from exc
    return _worker.token_of(payload), payload


class _PoolBackend:
    def __init__(self, pool: ProcessPoolExecutor, workers: int, f: object) -> None:
        self.pool, self.workers = pool, workers
        self.token, self.payload = _pickled(f)
        self.futures: set[Future[list[SampleRecord]]] = set()

    def submit(self, indices: list[int], inputs: NDArray[np.float64]) -> None:
        self.futures.add(self.pool.submit(_worker.run_chunk, self.token, self.payload, indices, inputs))

    def in_flight(self) -> int:
        return len(self.futures)

    def next_done(self) -> list[SampleRecord]:
        done, _ = wait(self.futures, return_when=FIRST_COMPLETED)
        fut = min(done, key=id)
        self.futures.discard(fut)
        try:
            return fut.result()
        except Exception as exc:  # BrokenProcessPool, unpickling errors: machinery, not samples
            raise ExecutionError(f"a worker process failed: {type(exc).__name__}: {exc}") from exc

    def cancel(self) -> None:
        for fut in self.futures:
            fut.cancel()
        self.futures.clear()


class _DaskBackend:
    def __init__(self, client: Any, workers: int, f: object) -> None:
        from distributed import as_completed

        self.client, self.workers = client, workers
        self.token, payload = _pickled(f)
        self.payload = client.scatter(payload, broadcast=True, hash=False)
        self.ac = as_completed([], with_results=True)
        self.n = 0
        self.futures: list[Any] = []

    def submit(self, indices: list[int], inputs: NDArray[np.float64]) -> None:
        fut = self.client.submit(_worker.run_chunk, self.token, self.payload, indices, inputs, pure=False)
        self.futures.append(fut)
        self.ac.add(fut)
        self.n += 1

    def in_flight(self) -> int:
        return self.n

    def next_done(self) -> list[SampleRecord]:
        try:
            fut, result = next(self.ac)
        except Exception as exc:  # worker lost, deserialisation failure: machinery, not samples
            raise ExecutionError(f"a Dask task failed: {type(exc).__name__}: {exc}") from exc
        self.n -= 1
        self.futures.remove(fut)
        return result

    def cancel(self) -> None:
        if self.futures:
            self.client.cancel(self.futures)
        self.futures.clear()
        self.n = 0


_LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.gil.enabled": False,
    # the event-loop latency probe wakes every worker's loop thread (and so asks the sample's
    # thread for the GIL) every 20 ms by default
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.tick.limit": "30s",
    # keep Dask's one-thread BLAS settings, without its aggressive malloc trimming
    # (MALLOC_TRIM_THRESHOLD_=65536), which slows planners that allocate many small arrays
    "distributed.nanny.pre-spawn-environ": {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1},
}


class SampleExecutor:
    """An open executor (pool or cluster), reusable across several :func:`run_samples` calls.

    Use :func:`open_executor` (a context manager) to make one; :meth:`close` shuts it down.
    """

    def __init__(self, kind: str, workers: int = 1, dask_address: str | None = None, mp_context: str = "spawn") -> None:
        if kind not in EXECUTORS:
            raise ExecutionError(f"unknown executor {kind!r}; use one of {', '.join(EXECUTORS)}")
        if workers < 1:
            raise ExecutionError(f"workers must be at least 1, got {workers}")
        self.kind, self.workers = kind, int(workers)
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None
        self._cluster: Any = None
        if kind == "process":
            import multiprocessing

            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context(mp_context))
        elif kind == "dask":
            self._open_dask(dask_address)

    def _open_dask(self, address: str | None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # optional dependency
            raise ExecutionError("the Dask executor needs 'dask[distributed]' (pip install missionseq[dask])") from exc
        if address is None or address == "local":
            import logging

            import dask

            # A local cluster shares the machine's cores with the samples: switch off the
            # worker's statistical profiler (a 10 ms stack sampler holding the GIL) and slow the
            # monitors and probes, which otherwise take a measurable share of a 2-core box.
            with dask.config.set(_LOCAL_CLUSTER_CONFIG):
                self._cluster = LocalCluster(
                    n_workers=self.workers, threads_per_worker=1, processes=True,
                    dashboard_address=":0", silence_logs=logging.ERROR,
                )
                self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(address, timeout=30)
            except OSError as exc:
                raise ExecutionError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from exc
            n = len(self._client.scheduler_info().get("workers", {}))
            self.workers = max(n, 1)

    def backend(self, f: Callable[[NDArray[np.float64]], Any]) -> _Backend:
        if self.kind == "serial":
            return _SerialBackend(f)
        if self.kind == "process":
            assert self._pool is not None
            return _PoolBackend(self._pool, self.workers, f)
        return _DaskBackend(self._client, self.workers, f)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> "SampleExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_executor(kind: str = "serial", workers: int = 1, dask_address: str | None = None) -> SampleExecutor:
    """Open an executor; use as ``with open_executor("dask", 2, "local") as ex: ...``."""
    return SampleExecutor(kind, workers, dask_address)


@dataclass
class Execution:
    """How and where the covariance methods evaluate their black box.

    Attributes
    ----------
    executor : {"serial", "process", "dask"} or SampleExecutor
        Kind of executor, or an already open one (reused; not closed).
    workers : int
        Processes for ``"process"`` and ``dask_address="local"``.
    dask_address : str, optional
        Scheduler address (``"tcp://host:8786"``) or ``"local"``.
    chunk_size : int, optional
        Fixed samples per task (default: adaptive).
    store : ResultsStore, optional
        Where every finished sample is committed.
    resume : bool
        Continue a stored run instead of refusing one that has samples.
    overwrite : bool
        Delete a stored run's samples and start again.
    progress : callable, optional
        ``progress(done, total, failed)``.
    """

    executor: "str | SampleExecutor" = "serial"
    workers: int = 1
    dask_address: str | None = None
    chunk_size: int | None = None
    store: Any = None
    resume: bool = False
    overwrite: bool = False
    progress: ProgressCallback | None = None

    @property
    def store_mode(self) -> str:
        return "overwrite" if self.overwrite else ("resume" if self.resume else "new")


def _check_stored(rec: SampleRecord, inputs: NDArray[np.float64], run: StoredRun) -> None:
    if rec.index >= inputs.shape[0]:
        return
    if rec.input.shape != inputs[rec.index].shape or rec.input.tobytes() != inputs[rec.index].tobytes():
        raise StoreError(
            f"run {run.run_id!r}: stored sample {rec.index} has a different input than this run; "
            "refusing to mix runs"
        )


def run_samples(
    f: Callable[[NDArray[np.float64]], Any],
    inputs: ArrayLike,
    *,
    executor: "str | SampleExecutor" = "serial",
    workers: int = 1,
    dask_address: str | None = None,
    store: StoredRun | None = None,
    progress: ProgressCallback | None = None,
    chunk_size: int | None = None,
) -> list[SampleRecord]:
    """Evaluate ``f`` on every row of ``inputs``; return one record per row, sorted by index.

    Parameters
    ----------
    f : callable
        ``f(x) -> array (m,) | SampleOutcome``; see :mod:`missionseq.covariance.samples`.
    inputs : array_like, shape (n, L)
        Row ``k`` is sample ``k``.
    executor : {"serial", "process", "dask"} or SampleExecutor
        Where to run (an open :class:`SampleExecutor` is reused and left open).
    workers : int
        Worker processes (``"process"``, and ``"dask"`` with ``dask_address="local"``).
    dask_address : str, optional
        Dask scheduler address or ``"local"``.
    store : StoredRun, optional
        Already-stored indices are loaded, not recomputed; new records are committed per chunk.
    progress : callable, optional
        ``progress(done, total, failed)`` after every chunk (and once at the start).
    chunk_size : int, optional
        Samples per task; default adaptive (about 0.2 s of work, 1 to 256 samples).

    Returns
    -------
    list of SampleRecord, length n, sorted by index.
    """
    X = np.ascontiguousarray(np.asarray(inputs, dtype=float))
    if X.ndim != 2:
        raise CovarianceError(f"run_samples: inputs must be 2-D (n, L), got shape {X.shape}")
    n = X.shape[0]
    records: dict[int, SampleRecord] = {}
    if store is not None:
        for rec in store.load_all():
            _check_stored(rec, X, store)
            if rec.index < n:
                records[rec.index] = rec
    todo = deque(i for i in range(n) if i not in records)
    failed = sum(1 for r in records.values() if not r.success)
    if progress is not None:
        progress(len(records), n, failed)
    if not todo:
        return [records[i] for i in range(n)]

    own = not isinstance(executor, SampleExecutor)
    ex = SampleExecutor(executor, workers, dask_address) if own else executor  # type: ignore[arg-type]
    backend: _Backend | None = None
    try:
        backend = ex.backend(f)
        max_in_flight = 1 if ex.kind == "serial" else IN_FLIGHT_PER_WORKER * backend.workers
        wall_sum, wall_n = 0.0, 0

        def next_size() -> int:
            if chunk_size is not None:
                return max(1, int(chunk_size))
            if ex.kind == "serial" or wall_n == 0:
                return 1
            mean = wall_sum / wall_n
            size = MAX_CHUNK if mean <= 0 else int(TARGET_CHUNK_SECONDS / mean)
            # keep at least ~4 chunks per worker for the remaining work, for load balance
            balance = math.ceil(len(todo) / (4 * backend.workers)) if todo else 1
            return max(1, min(size, MAX_CHUNK, balance))

        while todo or backend.in_flight():
            while todo and backend.in_flight() < max_in_flight:
                size = next_size()
                idx = [todo.popleft() for _ in range(min(size, len(todo)))]
                backend.submit(idx, X[idx])
            done = backend.next_done()
            if store is not None:
                store.record_many(done)
            for rec in done:
                records[rec.index] = rec
                wall_sum += rec.wall_s
                wall_n += 1
                failed += 0 if rec.success else 1
            if progress is not None:
                progress(len(records), n, failed)
    except BaseException:
        if backend is not None:
            backend.cancel()
        raise
    finally:
        if own:
            ex.close()
    return [records[i] for i in range(n)]
