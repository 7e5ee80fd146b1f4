"""Runner throughput: the `quick` suite with 1 and 2 local workers.

Prints, for each worker count, the wall time of the whole run (from ``run_suite`` to the
last stored cell, worker start-up included), the cells per minute, the sum of the cells'
own wall times (``CellResult.wall_s``, so the gap is executor overhead) and, at the end,
the speed-up ratio wall(1 worker) / wall(2 workers). Each run goes to a fresh temporary
results directory and builds no report (``run_suite`` is called directly).

With one worker the cells run in this process; with more, in a spawned process pool, each
worker importing Drake once. On a machine shared with other jobs the ratio understates
what two idle cores give.

Usage: python benchmarks/bench_runner.py [--suite quick] [--workers 1 2] [--fast-camera]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from scenarios import load_suite
from testbed.runner import run_suite
from testbed.store import ResultsStore


def timed_run(suite, workers: int, camera: str | None) -> tuple[float, int, float]:
    """Run ``suite`` into a fresh directory: (wall seconds, cells computed, summed cell
    wall seconds)."""
    with tempfile.TemporaryDirectory(prefix="bench_runner_") as directory:
        started = time.perf_counter()
        summary = run_suite(suite, Path(directory), workers=workers, quiet=True, camera=camera)
        wall = time.perf_counter() - started
        if summary.failed or summary.interrupted:
            raise SystemExit(f"run with {workers} workers failed: {summary.failed}")
        store = ResultsStore(directory)
        cell_wall = sum(store.read_cell(cell).wall_s for cell in summary.computed)
    return wall, len(summary.computed), cell_wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="quick", help="suite name or YAML file (default quick)")
    parser.add_argument(
        "--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)"
    )
    parser.add_argument(
        "--fast-camera", action="store_true", help="analytic camera instead of rendering"
    )
    args = parser.parse_args()
    suite = load_suite(args.suite)
    camera = "fast" if args.fast_camera else None
    print(f"suite {suite.name}: {suite.describe_size()}, camera {camera or suite.camera}")
    walls = {}
    for workers in args.workers:
        wall, cells, cell_wall = timed_run(suite, workers, camera)
        walls[workers] = wall
        print(
            f"  {workers} worker{'s' * (workers != 1)}: {wall:7.1f} s wall, "
            f"{60 * cells / wall:6.2f} cells/min, cells' own wall {cell_wall:7.1f} s "
            f"({cells} cells)"
        )
    if 1 in walls:
        for workers, wall in walls.items():
            if workers != 1:
                print(f"  speed-up 1 -> {workers} workers: {walls[1] / wall:.2f}x")


if __name__ == "__main__":
    main()
