"""Evaluating many genomes at once with joblib: loky, Dask or Ray (DESIGN.md section 6).

A *task* is one genome with its evaluation seeds, ``(genome, shared, own)``;
its result is the objective's score array. Tasks are grouped into chunks,
one joblib call per chunk, so that the per-call overhead stays under
:data:`MAX_OVERHEAD` of the evaluation time (chunk sizes adapt to the
measured time per task). Because every task carries its own seeds and
results come back in task order, the scores do not depend on the backend,
the number of workers or the chunking.

Backends:

* ``loky`` (default): local worker processes, ``jobs`` of them (-1: all
  cores); ``jobs = 1`` evaluates in this process, with no joblib at all.
* ``dask``: a ``distributed`` scheduler at ``scheduler`` (``tcp://host:port``;
  its workers decide the parallelism and ``jobs`` is ignored), or a
  ``LocalCluster`` of ``jobs`` single-threaded worker processes on loopback
  when no address is given (``pip install 'heteroswarm[dask]'``).
* ``ray``: Ray's joblib backend (``pip install 'heteroswarm[ray]'``),
  connecting to ``scheduler`` if given, else starting Ray locally.

The objective's ``warm()`` (numba's compile cache) runs once in this
process before the first fan-out, and once on every Dask worker.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Self

import numpy as np

from abm.errors import ConfigError

__all__ = ["BACKENDS", "MAX_OVERHEAD", "EvaluationStats", "Evaluator", "plan_chunks"]

BACKENDS = ("loky", "dask", "ray")
#: Largest allowed share of evaluation time spent on per-call overhead.
MAX_OVERHEAD = 0.05
#: Measured cost of one joblib call per backend, seconds (loky on 2 cores:
#: about 0.3 ms per call in a long batch, 1.3 ms in a batch of 8; Dask on
#: loopback: about 2 ms). Used to size chunks; overestimates are harmless.
CALL_OVERHEAD_S = {"loky": 0.002, "dask": 0.005, "ray": 0.005}
#: Chunks per worker when the tasks are long enough (load balance).
CHUNKS_PER_WORKER = 4
#: Seconds to wait for a Dask scheduler or Ray cluster to answer.
CONNECT_TIMEOUT_S = 5.0


def plan_chunks(n_tasks: int, workers: int, task_s: float | None,
                overhead_s: float, max_overhead: float = MAX_OVERHEAD,
                per_worker: int = CHUNKS_PER_WORKER) -> list[tuple[int, int]]:
    """Split ``range(n_tasks)`` into contiguous chunks ``(start, stop)``.

    Aim for ``per_worker`` chunks per worker (so a slow chunk does not hold
    the generation up), but never chunks so small that one call's overhead
    ``overhead_s`` exceeds ``max_overhead`` of the chunk's evaluation time
    (``task_s`` seconds per task, measured; None: unknown, one chunk per
    worker). Chunk sizes differ by at most one.
    """
    if n_tasks <= 0:
        return []
    workers = max(1, int(workers))
    if task_s is None or task_s <= 0:
        n_chunks = workers
    else:
        min_tasks = max(1, math.ceil(overhead_s / (max_overhead * task_s)))
        n_chunks = max(1, min(workers * per_worker, n_tasks // min_tasks))
    n_chunks = min(n_chunks, n_tasks)
    bounds = np.linspace(0, n_tasks, n_chunks + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b > a]


def _run_chunk(objective, tasks):
    """Worker side: evaluate a chunk of tasks; return (scores per task, seconds)."""
    t0 = time.perf_counter()
    out = [np.asarray(objective.evaluate(g, s, o), dtype=np.float64) for g, s, o in tasks]
    return out, time.perf_counter() - t0


def _warm(objective) -> None:
    objective.warm()


@dataclass
class EvaluationStats:
    """Timing of one :meth:`Evaluator.evaluate` call (not part of any result)."""

    tasks: int
    chunks: int
    wall_s: float
    compute_s: float  # summed time spent inside objective.evaluate, all workers
    workers: int

    @property
    def overhead_fraction(self) -> float:
        """Share of worker time not spent evaluating (overhead and idle workers)."""
        capacity = self.wall_s * min(self.workers, max(self.chunks, 1))
        return max(0.0, 1.0 - self.compute_s / capacity) if capacity > 0 else 0.0


def _check_dask_address(address: str) -> str:
    """``address`` if it looks like a Dask address (``[proto://]host:port``), else ConfigError."""
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        proto, loc = parse_address(address)
        if proto in ("tcp", "tls", "ws", "wss"):
            host, port = parse_host_port(loc)
            if not host or port is None:
                raise ValueError(address)
    except (ValueError, TypeError):
        raise ConfigError(f"scheduler = {address!r} is not a Dask address; expected "
                          "[tcp://]host:port, e.g. tcp://10.0.0.5:8786") from None
    return address


@contextlib.contextmanager
def _sigint_ignored_by_children():
    """Start worker processes with SIGINT ignored (the disposition survives exec), so a
    Ctrl-C in the terminal stops the GA cleanly from the main process instead of
    killing each worker with a traceback; they are shut down when the GA ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _connect_with_deadline(client_class, address: str, timeout_s: float):
    """``Client(address)``, giving up after about ``timeout_s`` even if name lookup hangs."""
    box: dict = {}

    def connect():
        try:
            box["client"] = client_class(address, timeout=timeout_s)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            box["error"] = exc

    th = threading.Thread(target=connect, name="dask-connect", daemon=True)
    th.start()
    th.join(timeout_s + 1.0)
    if th.is_alive():
        raise TimeoutError(address)
    if "error" in box:
        raise box["error"]
    return box["client"]


class Evaluator:
    """Evaluate task lists on a backend; use as a context manager.

    Entering connects (Dask client or cluster, Ray) and raises ConfigError
    with one line if that fails, before anything is written anywhere.
    """

    def __init__(self, backend: str = "loky", jobs: int = 1, scheduler: str | None = None,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S,
                 max_overhead: float = MAX_OVERHEAD):
        if backend not in BACKENDS:
            raise ConfigError(f"backend = {backend!r} is not allowed; expected one of "
                              + ", ".join(repr(b) for b in BACKENDS))
        if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs == 0 or jobs < -1:
            raise ConfigError(f"jobs = {jobs!r} is not allowed; expected a positive integer "
                              "or -1 (all cores)")
        if scheduler is not None and backend == "loky":
            raise ConfigError("scheduler is only used with backend 'dask' or 'ray'; "
                              f"got scheduler = {scheduler!r} with backend 'loky'")
        self.backend = backend
        self.jobs = jobs
        self.scheduler = scheduler
        self.connect_timeout_s = connect_timeout_s
        self.max_overhead = max_overhead  # 1.0 forces fan-out of tiny batches (tests)
        self.workers = 1
        self._client = None
        self._cluster = None
        self._parallel = None
        self._ray_started = False
        self._warmed: set[str] = set()
        self._eval_s: float | None = None  # measured seconds per score
        self.last_stats: EvaluationStats | None = None

    # ----------------------------------------------------------- set-up --
    def __enter__(self) -> Self:
        try:
            if self.backend == "loky":
                self._open_loky()
            elif self.backend == "dask":
                self._open_dask()
            else:
                self._open_ray()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _open_loky(self) -> None:
        from joblib import Parallel, effective_n_jobs

        self.workers = effective_n_jobs(self.jobs) if self.jobs != 1 else 1
        if self.workers > 1:
            self._parallel = Parallel(n_jobs=self.workers, backend="loky", batch_size=1,
                                      pre_dispatch="all")
            self._parallel.__enter__()

    def _open_dask(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigError("backend 'dask' needs the distributed package: "
                              "pip install 'heteroswarm[dask]'") from None
        from joblib import Parallel, parallel_config

        if self.scheduler is None:
            n = (os.cpu_count() or 1) if self.jobs == -1 else self.jobs
            with _sigint_ignored_by_children():
                self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                             processes=True, host="127.0.0.1",
                                             dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            addr = _check_dask_address(self.scheduler)
            try:
                self._client = _connect_with_deadline(Client, addr, self.connect_timeout_s)
            except Exception as exc:  # noqa: BLE001 - refused, timed out, or not a scheduler
                raise ConfigError(
                    f"scheduler = {addr!r}: no Dask scheduler answered within "
                    f"{self.connect_timeout_s:g} s ({type(exc).__name__}); expected the address "
                    "of a running scheduler, such as tcp://host:8786"
                ) from None
        nthreads = self._client.nthreads()
        if not nthreads:
            try:
                self._client.wait_for_workers(1, timeout=self.connect_timeout_s)
            except Exception:  # noqa: BLE001 - any failure here means no workers
                raise ConfigError(f"scheduler = {self.scheduler!r} has no workers (none joined "
                                  f"within {self.connect_timeout_s:g} s); start dask workers "
                                  "for it first") from None
            nthreads = self._client.nthreads()
        self.workers = max(1, sum(nthreads.values()))
        self._config = parallel_config(backend="dask", client=self._client)
        self._config.__enter__()
        self._parallel = Parallel(n_jobs=-1, batch_size=1, pre_dispatch="all")

    def _open_ray(self) -> None:
        try:
            import ray
            from ray.util.joblib import register_ray
        except ImportError:
            raise ConfigError("backend 'ray' needs Ray, which is not installed: "
                              "pip install 'heteroswarm[ray]'") from None
        from joblib import Parallel, parallel_config

        register_ray()
        if not ray.is_initialized():
            if self.scheduler is not None:
                kwargs = {"address": self.scheduler}
            else:
                kwargs = {"include_dashboard": False}
                if self.jobs != -1:
                    kwargs["num_cpus"] = self.jobs
            try:
                ray.init(**kwargs, log_to_driver=False)
            except Exception as exc:  # noqa: BLE001 - Ray raises many types for a bad address
                raise ConfigError(f"scheduler = {self.scheduler!r}: cannot connect to Ray "
                                  f"({type(exc).__name__}); expected a Ray address such as "
                                  "ray://host:10001") from None
            self._ray_started = True
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._config = parallel_config(backend="ray")
        self._config.__enter__()
        self._parallel = Parallel(n_jobs=-1, batch_size=1, pre_dispatch="all")

    def close(self) -> None:
        """Release workers, clients and clusters (idempotent)."""
        if self._parallel is not None and self.backend == "loky":
            self._parallel.__exit__(None, None, None)
        self._parallel = None
        cfg = getattr(self, "_config", None)
        if cfg is not None:
            cfg.__exit__(None, None, None)
            self._config = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
        if self._ray_started:
            import ray

            ray.shutdown()
            self._ray_started = False

    def describe(self) -> str:
        """One line: backend and workers, for progress output."""
        where = f" at {self.scheduler}" if self.scheduler else ""
        return f"{self.backend}{where}, {self.workers} worker{'s' if self.workers > 1 else ''}"

    # ------------------------------------------------------- evaluation --
    def warm(self, objective) -> None:
        """Run ``objective.warm()`` here (and on Dask workers) once per objective kind."""
        key = type(objective).__qualname__
        if key in self._warmed:
            return
        objective.warm()  # fills numba's on-disk cache before any worker starts
        if self._client is not None:
            self._client.run(_warm, objective)
        self._warmed.add(key)

    def evaluate(self, objective, tasks: Sequence[tuple]) -> list[np.ndarray]:
        """Scores of every task, in task order. Sets :attr:`last_stats`."""
        self.warm(objective)
        tasks = list(tasks)
        t0 = time.perf_counter()
        chunks = [(0, len(tasks))]
        if self._parallel is not None and self.workers > 1 and tasks:
            per_task = (None if self._eval_s is None
                        else self._eval_s * float(np.mean([len(t[1]) for t in tasks])))
            chunks = plan_chunks(len(tasks), self.workers, per_task,
                                 CALL_OVERHEAD_S[self.backend], self.max_overhead)
        if len(chunks) == 1:
            # Too little work to pay for a fan-out (or one worker): run it here.
            results = [_run_chunk(objective, tasks)]
        else:
            from joblib import delayed

            results = list(self._parallel(delayed(_run_chunk)(objective, tasks[a:b])
                                          for a, b in chunks))
        wall = time.perf_counter() - t0
        scores = [s for chunk_scores, _ in results for s in chunk_scores]
        compute = float(sum(sec for _, sec in results))
        n_scores = sum(len(x) for x in scores)
        if n_scores:
            self._eval_s = compute / n_scores
        self.last_stats = EvaluationStats(tasks=len(tasks), chunks=len(chunks), wall_s=wall,
                                          compute_s=compute, workers=self.workers)
        return scores
