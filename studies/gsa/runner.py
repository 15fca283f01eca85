"""Run a study: batches of samples, on Dask distributed or in this process.

The design (:func:`studies.gsa.methods.sample`) is cut into consecutive
batches of ``batch_size`` sample ids, fixed by the study alone.  A batch is
one task: the worker evaluates its samples in order, warm-starting each
braking solve from the batch's previous optimum, and the solvers it builds
(the ocp's solver cache, the hill chain's ``lru_cache``) stay in the worker
process for its later batches.  No state passes from one batch to another,
so a batch gives the same rows on any worker, in any order, after any retry.

Rows are written per batch as they arrive (:mod:`studies.gsa.store`); the
analysis reads them back from disk sorted by sample id, so a fresh run, a
resumed one and runs on any number of workers give bitwise the same indices.

A worker that dies loses nothing: the scheduler gives its tasks to another
worker (dask's ``allowed-failures``), and a task that raises is retried
(``retries=``) before the study stops.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass

import numpy as np

from studies.progress import progress_bar
from tmeasy_sym.extras import require_extra

from .methods import NEEDS, Analysis, analyze
from .outputs import evaluate_group, group_of
from .store import Store
from .study import Study

#: Retries of a task that raised (a worker that died is rescheduled by dask anyway).
TASK_RETRIES = 2


def evaluate_batch(study: Study, ids: list[int], X: np.ndarray) -> list[dict]:
    """The rows of one batch (runs on a worker)."""
    names = study.space.names
    points = [dict(zip(names, map(float, x), strict=True)) for x in X]
    context = {
        "tire": study.tire,
        "car": study.car,
        "hill": study.hill,
        "braking": study.braking,
        "plugins": study.plugins,
        "hill_method": study.hill_method,
    }
    gradient = study.method == "dgsm"
    groups: dict[str, list[str]] = {}
    for out in study.outputs:
        groups.setdefault(group_of(out, study.plugins), []).append(out)
    records = [{} for _ in ids]
    for group, outs in groups.items():
        for rec, res in zip(
            records, evaluate_group(group, context, points, outs, names, gradient), strict=True
        ):
            rec.update(res)
    rows = []
    for i, x, rec in zip(ids, X, records, strict=True):
        bad = [r["status"] for r in rec.values() if r["status"] != "ok"]
        outs = {k: rec[k] for k in study.outputs}
        status = bad[0] if bad else "ok"
        rows.append({"id": int(i), "status": status, "x": x.tolist(), "outputs": outs})
    return rows


@dataclass(frozen=True, kw_only=True)
class StudyResult:
    """The indices of every output and what the run did.

    Attributes
    ----------
    method : str
    analyses : dict
        Output -> :class:`~studies.gsa.methods.Analysis`.
    status_counts : dict
        Output -> {status: samples}.
    samples, evaluated, reused : int
        Samples of the design; evaluated by this run; read from an earlier run.
    wall_time_s : float
    """

    method: str
    analyses: dict[str, Analysis]
    status_counts: dict[str, dict[str, int]]
    samples: int
    evaluated: int
    reused: int
    wall_time_s: float

    def to_dict(self) -> dict:
        """``{output: {input: {index: value}}}`` (the ``--json`` object)."""
        return {out: a.indices for out, a in self.analyses.items()}

    @property
    def all_failed(self) -> bool:
        return all(c.get("ok", 0) == 0 for c in self.status_counts.values())


def run_study(
    study: Study,
    out,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> StudyResult:
    """Evaluate the missing batches of ``study`` into ``out`` and analyse the rows.

    Parameters
    ----------
    study : Study
    out : path
        The study directory (:class:`~studies.gsa.store.Store`).
    workers : int, optional
        Start a ``LocalCluster`` of this many one-thread worker processes.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
        Neither: the batches run in this process.
    resume : bool
        Keep the batches already on disk (the same study) and run the rest.
    progress : bool
        A progress bar on stderr.
    """
    start = time.perf_counter()
    store = Store(out)
    store.prepare(study.manifest(), resume=resume)
    X = study.design()
    done = store.done()
    todo = [(b, ids) for b, ids in enumerate(study.batches()) if b not in done]
    evaluated = sum(len(ids) for _, ids in todo)
    distributed = bool(todo and (workers or scheduler))
    with contextlib.ExitStack() as stack:
        # the cluster first: a scheduler that cannot be reached fails before the bar shows
        client = stack.enter_context(dask_client(workers, scheduler)) if distributed else None
        with progress_bar(study.samples, f"gsa {study.method}", progress) as bar:
            bar.update(study.samples - evaluated)
            if client is not None:
                _run_dask(client, study, X, todo, store, bar)
            for b, ids in todo if client is None else ():
                store.write_batch(b, evaluate_batch(study, list(ids), X[list(ids)]))
                bar.update(len(ids))
    return analyse(study, store, X, evaluated, time.perf_counter() - start)


@contextlib.contextmanager
def dask_client(workers: int | None, scheduler: str | None):
    """A distributed Client: of a new LocalCluster, or of the scheduler at an address."""
    import logging

    distributed = require_extra("distributed", "gsa", NEEDS)
    Client, LocalCluster = distributed.Client, distributed.LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: several clusters may run on one machine
        silence_logs=logging.ERROR,
    )
    with cluster, Client(cluster) as client:
        yield client


def _run_dask(client, study, X, todo, store, bar) -> None:
    as_completed = require_extra("distributed", "gsa", NEEDS).as_completed

    # The study (a small frozen record) travels with each task rather than
    # being scattered once: scattered data lives on workers, and a task whose
    # data died with its worker is cancelled instead of retried.
    futures = {}
    for b, ids in todo:
        fut = client.submit(
            evaluate_batch, study, list(ids), X[list(ids)], retries=TASK_RETRIES, pure=False
        )
        futures[fut] = (b, ids)
    for fut, rows in as_completed(futures, with_results=True, raise_errors=True):
        b, ids = futures[fut]
        if isinstance(rows, BaseException):  # a cancelled task: nothing to write
            raise RuntimeError(f"batch {b} of the study was lost: {rows!r}") from rows
        store.write_batch(b, rows)
        bar.update(len(ids))


def analyse(study: Study, store: Store, X, evaluated: int, wall: float) -> StudyResult:
    """The indices from the rows on disk (sorted by sample id)."""
    rows = store.read_rows()
    ids = [r["id"] for r in rows]
    if ids != list(range(study.samples)):
        missing = sorted(set(range(study.samples)) - set(ids))[:5]
        raise RuntimeError(f"the study's rows are incomplete; missing ids {missing}...")
    k = len(study.space.inputs)
    analyses, counts = {}, {}
    for out in study.outputs:
        recs = [r["outputs"][out] for r in rows]
        ok = np.array([r["status"] == "ok" for r in recs])
        Y = np.array([r["value"] if r["status"] == "ok" else np.nan for r in recs])
        G = None
        if study.method == "dgsm":
            G = np.array([r["gradient"] if r["status"] == "ok" else [np.nan] * k for r in recs])
        analyses[out] = analyze(study.method, study.space, X, Y, G, ok, study.seed)
        counts[out] = {}
        for r in recs:
            counts[out][r["status"]] = counts[out].get(r["status"], 0) + 1
    return StudyResult(
        method=study.method,
        analyses=analyses,
        status_counts=counts,
        samples=study.samples,
        evaluated=evaluated,
        reused=study.samples - evaluated,
        wall_time_s=wall,
    )
