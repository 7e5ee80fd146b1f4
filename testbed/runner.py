"""Run a suite's cells in parallel, locally or on a Dask cluster, resumably.

Cells go to a ``concurrent.futures`` executor: a local process pool (the ``spawn`` start
method, because rendering in a child forked after the parent rendered hangs) or a Dask
``distributed`` cluster's executor. With one local worker and no scheduler, cells run in
this process (same results; it allows a progress bar over trials). Each finished cell is
stored at once, so an interruption loses only the cells in flight; a re-run skips cells
already stored with the same config hash.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import hashlib
import multiprocessing
import os
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from testbed.cell import CellSpec, cells_of, run_cell
from testbed.store import ResultsStore


@dataclass
class RunSummary:
    """What a run did: cell ids computed, skipped (already stored) and failed."""

    out: Path
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    interrupted: bool = False


def default_workers() -> int:
    """The number of cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_cell_safely(spec: CellSpec):
    """Run a cell in a worker; return ("done", (result, images)) or ("failed", traceback).

    Catching here (not in the parent) keeps the worker's own traceback and works the same
    on every executor.
    """
    try:
        return "done", run_cell(spec)
    except Exception:  # a failing cell is recorded, never fatal to the run
        return "failed", traceback.format_exc()


def _executor(workers: int, scheduler: str | None):
    """The executor for the run, and a closer for anything it holds."""
    if scheduler is not None:
        try:
            from distributed import Client
        except ImportError as error:
            raise RuntimeError(
                "--scheduler needs the optional dask extra: pip install 'oscar-testbed[dask]'"
            ) from error
        client = Client(scheduler)
        return client.get_executor(pure=False), client.close
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn")
    )
    return pool, lambda: pool.shutdown(wait=False, cancel_futures=True)


def suite_hash(suite_yaml: str) -> str:
    return hashlib.sha256(suite_yaml.encode()).hexdigest()[:16]


def run_suite(
    suite,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    quiet: bool = False,
    camera: str | None = None,
) -> RunSummary:
    """Run every cell of ``suite`` not already stored in ``out``.

    Args:
        suite: a loaded ``scenarios.Suite``.
        out: the results directory.
        workers: local worker processes (default: the number of cores).
        scheduler: address of a Dask scheduler (``tcp://host:8786``); overrides workers.
        force: recompute cells even when stored with the same config hash.
        quiet: no progress bars.
        camera: override the suite's camera mode ("rendered" or "fast").
    """
    from scenarios import dump_suite

    cells = cells_of(suite)
    if camera is not None:
        cells = [dataclasses.replace(spec, camera=camera) for spec in cells]
    store = ResultsStore(out)
    suite_yaml = dump_suite(suite)
    store.start(suite.name, suite_yaml, suite_hash(suite_yaml), [c.cell_id for c in cells])
    summary = RunSummary(Path(out))
    todo = []
    for spec in cells:
        if not force and store.is_complete(spec.cell_id, spec.config_hash()):
            summary.skipped.append(spec.cell_id)
        else:
            todo.append(spec)
    workers = workers or default_workers()
    bar = tqdm(total=len(cells), initial=len(summary.skipped), unit="cell", disable=quiet,
               desc=suite.name)  # fmt: skip
    try:
        if scheduler is None and (workers == 1 or len(todo) <= 1):
            _run_here(todo, store, summary, bar, quiet)
        else:
            _run_on_executor(todo, store, summary, bar, workers, scheduler)
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        bar.close()
    if not summary.interrupted:
        store.finish()
    return summary


def _store_outcome(spec: CellSpec, outcome, store: ResultsStore, summary: RunSummary) -> None:
    status, payload = outcome
    if status == "done":
        store.write_cell(*payload)
        summary.computed.append(spec.cell_id)
    else:
        details = {"scenario": spec.scenario_name, "learner": spec.learner_label,
                   "seed": spec.seed, "traceback": payload}  # fmt: skip
        store.write_failure(spec.cell_id, spec.config_hash(), details)
        summary.failed.append(spec.cell_id)


def _run_here(todo, store, summary, bar, quiet) -> None:
    """Cells one after another in this process, with a bar over trials when there is one."""
    for spec in todo:
        trials = tqdm(total=spec.trials, unit="trial", leave=False, disable=quiet or len(todo) > 1,
                      desc=spec.cell_id)  # fmt: skip
        try:
            outcome = ("done", run_cell(spec, on_trial=lambda _, bar=trials: bar.update()))
        except Exception:  # recorded like a worker's failure
            outcome = ("failed", traceback.format_exc())
        finally:
            trials.close()
        _store_outcome(spec, outcome, store, summary)
        bar.update()


def _run_on_executor(todo, store, summary, bar, workers, scheduler) -> None:
    executor, close = _executor(workers, scheduler)
    try:
        futures = {executor.submit(run_cell_safely, spec): spec for spec in todo}
        for future in concurrent.futures.as_completed(futures):
            spec = futures[future]
            try:
                outcome = future.result()
            except Exception:  # the worker itself died (e.g. killed): record, go on
                outcome = ("failed", traceback.format_exc())
            _store_outcome(spec, outcome, store, summary)
            bar.update()
    finally:
        close()
