"""Reach-loop throughput: trials/s and where the time goes, per learner and camera.

Prints, for each learner (after babbling) and each camera mode, trials per second and the
share of wall time spent observing (rendering or projecting), in the learner (predict and
learn), and in the rest of the loop (FK, sample construction, bookkeeping). Measured in one
run so the ratios compare like with like.

    .venv/bin/python benchmarks/bench_task.py [--trials N] [--learners NAME ...]
"""

from __future__ import annotations

import argparse
import time

import learners
from plants.oscar import OscarPlant
from testbed.oracle import Oracle
from testbed.task import ReachTask, TaskConfig, input_box

LEARNERS = ("oracle", "nested", "kohonen", "mlp", "nested-ff")


class Timed:
    """Wraps a callable and adds its wall time to ``self.seconds``."""

    def __init__(self, function):
        self.function, self.seconds = function, 0.0

    def __call__(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - started


def measure(name: str, camera: str, trials: int) -> tuple[float, float, float, float]:
    plant = OscarPlant(camera=camera)
    low, high = input_box()
    if name == "oracle":
        learner = Oracle(plant)
    else:
        learner = learners.make_learner(name, low=low, high=high, n_outputs=3, seed=0)
    task = ReachTask(plant, learner, TaskConfig(babbling_samples=500), seed=0)
    task.babble()
    observe = plant.observe = Timed(plant.observe)
    predict = learner.predict_one = Timed(learner.predict_one)
    learn = learner.learn_one = Timed(learner.learn_one)
    started = time.perf_counter()
    for trial in range(trials):
        task.run_trial(trial)
    wall = time.perf_counter() - started
    in_learner = predict.seconds + learn.seconds
    if name == "oracle":  # the oracle's IK renders nothing but calls FK: count it as "rest"
        in_learner = learn.seconds
    return trials / wall, observe.seconds / wall, in_learner / wall, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=200, help="trials per measurement")
    parser.add_argument("--learners", nargs="+", default=LEARNERS, help="learners to measure")
    args = parser.parse_args()
    print(f"{'learner':<10} {'camera':<9} {'trials/s':>9} {'observe':>8} {'learner':>8} "
          f"{'rest':>6}")  # fmt: skip
    for name in args.learners:
        for camera in ("rendered", "fast"):
            rate, observe, learner, _ = measure(name, camera, args.trials)
            rest = 1.0 - observe - learner
            print(f"{name:<10} {camera:<9} {rate:>9.1f} {observe:>8.0%} {learner:>8.0%} "
                  f"{rest:>6.0%}")  # fmt: skip


if __name__ == "__main__":
    main()
