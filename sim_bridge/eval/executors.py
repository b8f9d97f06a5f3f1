"""Where the Monte Carlo evaluations run: one interface, three places, one flag
(``--executor local|dask``, ``--workers``, ``--scheduler``) for every tool and study.

An executor evaluates P coefficient sets on the same M initial states and
returns (P, M) arrays (``CostArrays``: the design tool, the predictions, the envelope), and
maps any top-level function over a list of cases (``map``: the studies in experiments/,
each case one closed-loop flight). Every executor calls the very same
``sim_bridge.eval.batch.evaluate_batch`` on contiguous chunks of the P*M
trajectories, with the backend resolved once on the client side, and the
batch kernels integrate each trajectory independently of the others; so the
arrays are bit-identical whatever the executor, the number of workers or the
chunking (tests/unit/sim_bridge/design/test_design.py holds the three equal).

* ``LocalExecutor(workers=1)``: in this process; the numba kernel is already
  parallel over trajectories (prange) and uses every core. The default: on
  this project's 2-core machine it is as fast as two worker processes and has
  no start-up or transfer cost (benchmarks/bench_design.py).
* ``LocalExecutor(workers=k)``, k > 1: k spawned worker processes, each with
  cores // k numba threads, one chunk each.
* ``DaskExecutor(address)``: a Dask distributed cluster (optional extra
  ``dask``); ``address=None`` starts a ``LocalCluster`` of single-threaded
  worker processes. One chunk per worker thread.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import logging
import multiprocessing
import os
import threading
import time
from dataclasses import dataclass

import numpy as np

from firmware_py.law import PAPER_SHAPE, LawShape
from firmware_py.model.plant import Scenario
from sim_bridge.eval.batch import evaluate_batch, numba_available

EXECUTORS = ("local", "dask")


@dataclass(frozen=True)
class CostArrays:
    """Per (candidate, initial state) results, each (P, M). SI units."""

    j_ise: np.ndarray  # m^2 s, eq. (20)
    j_e: np.ndarray  # J, eq. (21)
    t_reach_s: np.ndarray  # s, first t_i inside the scenario's reach radius; NaN if never
    final_distance_m: np.ndarray  # m, at T_f
    energy_to_reach_j: np.ndarray  # J drawn up to and with the sample of arrival; NaN if never

    @property
    def shape(self) -> tuple[int, int]:
        return self.j_ise.shape  # type: ignore[return-value]


def resolve_backend(backend: str) -> str:
    """'auto' -> 'numba' when it imports, else 'numpy' (resolved on the client so
    every worker runs the same kernel: numba and numpy differ by rounding)."""
    if backend == "auto":
        return "numba" if numba_available() else "numpy"
    if backend not in ("numba", "numpy"):
        raise ValueError(f"backend must be auto, numba or numpy, got {backend!r}")
    return backend


def usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _flatten(thetas: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Trajectory k = p * M + m: candidate p from initial state m."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=np.float64))
    x0 = np.atleast_2d(np.asarray(x0, dtype=np.float64))
    return np.repeat(thetas, x0.shape[0], axis=0), np.tile(x0, (thetas.shape[0], 1))


def chunk_bounds(count: int, chunks: int) -> list[tuple[int, int]]:
    """Contiguous, nearly equal [start, stop) ranges covering range(count)."""
    chunks = max(1, min(int(chunks), count)) if count else 1
    edges = [round(k * count / chunks) for k in range(chunks + 1)]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:])]


_KERNEL_LOCK = threading.Lock()  # numba's default threading layer is not safe for concurrent launches


def evaluate_chunk(x0: np.ndarray, thetas: np.ndarray, scenario: Scenario, lower: float, upper: float,
                   backend: str, numba_threads: int | None = None, shape: LawShape = PAPER_SHAPE) -> np.ndarray:
    """evaluate_batch on one chunk (one vector per trajectory: theta, or for an extended ``shape``
    theta ++ phi ++ psi, LawShape.split) -> (5, m) float array
    (j_ise, j_e, t_reach_s, final_distance_m, energy_to_reach_j). Runs in workers too: top-level."""
    theta, rate_theta, surge_theta = shape.split(np.asarray(thetas, dtype=np.float64))
    with _KERNEL_LOCK:
        if numba_threads and backend == "numba":
            import numba
            numba.set_num_threads(max(1, min(int(numba_threads), numba.config.NUMBA_NUM_THREADS)))
        result = evaluate_batch(x0, theta, scenario, lower, upper, rate_theta=rate_theta if shape.rate_order else None,
                                surge_theta=surge_theta if shape.surge_order else None, shape=shape, backend=backend)
    return np.stack([result.j_ise, result.j_e, result.t_reach_s, result.final_distance_m, result.energy_to_reach_j])


def _assemble(parts: list[np.ndarray], candidates: int, states: int) -> CostArrays:
    flat = np.concatenate(parts, axis=1) if parts else np.zeros((5, 0))
    j_ise, j_e, t_reach, final, to_reach = (a.reshape(candidates, states) for a in flat)
    return CostArrays(j_ise, j_e, t_reach, final, to_reach)


class Executor:
    """The interface: map_costs(thetas (P, 2N+1), x0 (M, 6), scenario, lower, upper) -> CostArrays (P, M);
    for an extended law ``shape`` each candidate is theta ++ phi ++ psi (firmware_py.law.LawShape.split)."""

    name = "executor"
    workers = 1

    def map_costs(self, thetas: np.ndarray, x0: np.ndarray, scenario: Scenario,
                  lower: float, upper: float, shape: LawShape = PAPER_SHAPE) -> CostArrays:
        raise NotImplementedError

    def describe(self) -> str:
        return self.name

    def map(self, function, items) -> list:
        """[function(item) for item in items], in order; ``function`` must be picklable (top level)."""
        raise NotImplementedError

    def warm_up(self, scenario: Scenario) -> None:
        """Load the compiled kernel in every worker (timings then exclude it)."""
        x0 = np.zeros((2, 6))
        x0[:, 0] = 10.0
        self.map_costs(np.array([[120.0]]), x0, dataclasses.replace(scenario, duration=scenario.dt), -60.0, 60.0)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _warm_worker(x0, scenario, backend, numba_threads) -> None:
    evaluate_chunk(x0, np.array([[120.0]]), scenario, -60.0, 60.0, backend, numba_threads)
    time.sleep(0.05)  # hold this process so the next task goes to another one


def _init_worker(numba_threads: int) -> None:
    os.environ.setdefault("NUMBA_NUM_THREADS", str(max(1, numba_threads)))


class LocalExecutor(Executor):
    """workers=1: in this process (numba's own threads over all cores);
    workers=k > 1: k spawned processes, the trajectories split in k chunks."""

    name = "local"

    def __init__(self, workers: int = 1, backend: str = "auto", numba_threads: int | None = None):
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers
        self.backend = resolve_backend(backend)
        self.numba_threads = numba_threads or (None if workers == 1 else max(1, usable_cores() // workers))
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None
        if workers > 1:
            # spawn, not fork: a forked numba thread pool can deadlock.
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker, initargs=(self.numba_threads,))

    def describe(self) -> str:
        if self.workers == 1:
            return f"local (in-process, {self.backend})"
        return f"local ({self.workers} processes x {self.numba_threads} numba threads, {self.backend})"

    def warm_up(self, scenario: Scenario) -> None:
        if self._pool is None:
            return super().warm_up(scenario)
        tiny = dataclasses.replace(scenario, duration=scenario.dt)
        x0 = np.zeros((1, 6))
        x0[0, 0] = 10.0
        futures = [self._pool.submit(_warm_worker, x0, tiny, self.backend, self.numba_threads)
                   for _ in range(4 * self.workers)]
        for f in futures:
            f.result()

    def map_costs(self, thetas, x0, scenario, lower, upper, shape=PAPER_SHAPE) -> CostArrays:
        all_thetas, all_x0 = _flatten(thetas, x0)
        candidates, states = np.atleast_2d(thetas).shape[0], np.atleast_2d(x0).shape[0]
        if self._pool is None:
            return _assemble([evaluate_chunk(all_x0, all_thetas, scenario, lower, upper, self.backend,
                                             self.numba_threads, shape)], candidates, states)
        futures = [self._pool.submit(evaluate_chunk, all_x0[a:b], all_thetas[a:b], scenario, lower, upper,
                                     self.backend, self.numba_threads, shape)
                   for a, b in chunk_bounds(len(all_x0), self.workers)]
        return _assemble([f.result() for f in futures], candidates, states)

    def map(self, function, items) -> list:
        items = list(items)
        if self._pool is None:
            return [function(item) for item in items]
        return list(self._pool.map(function, items, chunksize=max(1, len(items) // (4 * self.workers))))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """A Dask distributed cluster: ``address`` of a scheduler (tcp://host:8786),
    or None for a LocalCluster of ``workers`` single-threaded processes.
    Needs the optional extra ``dask`` (pip install "dask[distributed]")."""

    name = "dask"

    def __init__(self, address: str | None = None, workers: int | None = None, backend: str = "auto",
                 numba_threads: int = 1):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise ImportError("the dask executor needs dask: pip install 'dask[distributed]' "
                              "(extra 'dask')") from None
        self.backend = resolve_backend(backend)
        self.numba_threads = numba_threads
        self._cluster = None
        if address is None:
            n = workers or usable_cores()
            # silence_logs: a worker whose heartbeat meets the scheduler closing first logs an ERROR
            # with a traceback (seen on a busy machine at every close); task errors still reach the caller
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=logging.CRITICAL)
            self._client = Client(self._cluster)
        else:
            self._client = Client(address)
        self.address = self._client.scheduler.address

    @property
    def workers(self) -> int:  # type: ignore[override]
        info = self._client.scheduler_info(n_workers=-1)["workers"]
        return max(1, sum(w.get("nthreads", 1) for w in info.values()))

    def describe(self) -> str:
        where = "LocalCluster" if self._cluster is not None else self.address
        return f"dask ({where}, {self.workers} worker threads, {self.backend})"

    def warm_up(self, scenario: Scenario) -> None:
        tiny = dataclasses.replace(scenario, duration=scenario.dt)
        x0 = np.zeros((1, 6))
        x0[0, 0] = 10.0
        self._client.run(evaluate_chunk, x0, np.array([[120.0]]), tiny, -60.0, 60.0, self.backend,
                         self.numba_threads)

    def map_costs(self, thetas, x0, scenario, lower, upper, shape=PAPER_SHAPE) -> CostArrays:
        all_thetas, all_x0 = _flatten(thetas, x0)
        candidates, states = np.atleast_2d(thetas).shape[0], np.atleast_2d(x0).shape[0]
        bounds = chunk_bounds(len(all_x0), self.workers)
        futures = [self._client.submit(evaluate_chunk, all_x0[a:b], all_thetas[a:b], scenario, lower, upper,
                                       self.backend, self.numba_threads, shape, pure=False)
                   for a, b in bounds]
        return _assemble(self._client.gather(futures), candidates, states)

    def map(self, function, items) -> list:
        return self._client.gather(self._client.map(function, list(items), pure=False))

    def close(self) -> None:
        client, cluster = getattr(self, "_client", None), getattr(self, "_cluster", None)
        if client is not None:
            client.close()
            self._client = None
        if cluster is not None:
            cluster.close()
            self._cluster = None


def make_executor(kind: str = "local", workers: int | None = None, scheduler: str | None = None,
                  backend: str = "auto") -> Executor:
    """'local' (workers default 1: in-process) or 'dask' (scheduler address, or a LocalCluster)."""
    if scheduler is not None or kind == "dask":
        return DaskExecutor(scheduler, workers, backend)
    if kind != "local":
        raise ValueError(f"executor must be one of {EXECUTORS}, got {kind!r}")
    return LocalExecutor(workers or 1, backend)
