"""Per-step observation cost of the plant: set joint positions, then observe.

Rendered label images at 64, 128 and 256 px (same 60 deg field of view) and the fast
(analytic) camera, each as the median over random poses with the target in view, in
milliseconds. The design's budget: rendered 128 px <= 3 ms, fast <= 0.1 ms per step.

Run: ``.venv/bin/python benchmarks/bench_plant.py [--poses N] [--seed S]``
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from plants.kinematics import inverse_camera_position
from plants.model import TARGET_THICKNESS
from plants.oscar import OscarPlant
from plants.parameters import NOMINAL, NOMINAL_FIELD_OF_VIEW, focal_length_for

#: Budgets per step, milliseconds (DESIGN.md section 9); None: measured, no budget.
BUDGETS_MS = {("rendered", 64): None, ("rendered", 128): 3.0, ("rendered", 256): None}
FAST_BUDGET_MS = 0.1


def random_poses(rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(target top-face centre, metres; theta1..theta3, radians) with the target in view.

    Targets in the reach space (0.35-0.65 m from the base, +-45 deg); the camera
    0.10-0.30 m above the table, up to 5 cm to the side of the target.
    """
    poses = []
    for _ in range(count):
        radius, angle = rng.uniform(0.35, 0.65), rng.uniform(-math.pi / 4, math.pi / 4)
        p_WT = np.array([radius * math.cos(angle), radius * math.sin(angle), TARGET_THICKNESS])
        p_WC = p_WT + np.array([*rng.uniform(-0.05, 0.05, 2), rng.uniform(0.10, 0.30)])
        poses.append((p_WT, inverse_camera_position(p_WC, NOMINAL)))
    return poses


def step_times_ms(plant: OscarPlant, poses, warmup: int = 20) -> np.ndarray:
    """Wall time of set_joint_positions + observe for each pose, milliseconds."""
    times = []
    for index, (p_WT, q) in enumerate([*poses[:warmup], *poses]):
        plant.place_target(p_WT)  # not timed: the target moves once per trial, not per step
        start = time.perf_counter_ns()
        plant.set_joint_positions(q)
        observation = plant.observe()
        elapsed = time.perf_counter_ns() - start
        if not observation.visible:
            raise AssertionError(f"pose {index}: target not in view")
        if index >= warmup:
            times.append(elapsed / 1e6)
    return np.array(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--poses", type=int, default=300, help="random poses per mode")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random poses")
    args = parser.parse_args(argv)
    poses = random_poses(np.random.default_rng(args.seed), args.poses)

    rows = []
    for size in (64, 128, 256):
        params = NOMINAL.replace(
            image_width=size,
            image_height=size,
            focal_length=focal_length_for(NOMINAL_FIELD_OF_VIEW, size),
        )
        plant = OscarPlant(camera="rendered", params=params)
        rows.append(
            (f"rendered {size} px", step_times_ms(plant, poses), BUDGETS_MS[("rendered", size)])
        )
    fast = OscarPlant(camera="fast")
    rows.append(("fast (analytic)", step_times_ms(fast, poses), FAST_BUDGET_MS))

    print(f"Plant step cost (set_joint_positions + observe), {args.poses} poses, milliseconds")
    header = f"{'camera':<18} {'median':>8} {'p10':>8} {'p90':>8} {'budget':>8}  check"
    print(header)
    print("-" * len(header))
    for name, times, budget in rows:
        median, p10, p90 = np.percentile(times, [50, 10, 90])
        if budget is None:
            budget_text, check = "-", "-"
        else:
            ok = median <= budget
            budget_text, check = (
                f"{budget:.3f}",
                f"ok ({budget / median:.0f}x headroom)" if ok else "OVER",
            )
        print(f"{name:<18} {median:8.3f} {p10:8.3f} {p90:8.3f} {budget_text:>8}  {check}")
    rendered_128 = np.median(rows[1][1])
    print(f"rendered 128 px / fast: {rendered_128 / np.median(rows[3][1]):.0f}x")
    # Over budget is reported, not an error: the numbers depend on the machine's load.
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
