"""How far the fast camera is from the rendered one, by disc size, and on the task's start poses.

Prints, per band of disc area, the worst |rendered - fast| area (pixels, relative and per
sqrt(radius in pixels)) and centroid distance over random unclipped poses, then the same
over the reach task's own start poses. The constants of ``testbed/samples.py``
(AREA_QUANTISATION, CENTROID_QUANTISATION) come from the first table.

    .venv/bin/python benchmarks/measure_camera.py [--poses 3000]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from plants.kinematics import inverse_camera_position
from plants.model import TARGET_THICKNESS
from plants.oscar import OscarPlant
from plants.parameters import NOMINAL
from testbed.oracle import Oracle
from testbed.task import ReachTask, TaskConfig


def _compare(plant: OscarPlant):
    """(exact area, area difference, centroid distance), or None when either is unusable."""
    fast, rendered = plant.observe_fast(), plant.observe()
    if not (fast.visible and rendered.visible) or fast.clipped or rendered.clipped:
        return None
    return (
        fast.area,
        rendered.area - fast.area,
        math.hypot(rendered.x - fast.x, rendered.y - fast.y),
    )


def random_poses(plant: OscarPlant, count: int, rng: np.random.Generator) -> np.ndarray:
    rows = []
    while len(rows) < count:
        radius, angle = rng.uniform(0.35, 0.65), rng.uniform(-0.8, 0.8)
        target = np.array([radius * math.cos(angle), radius * math.sin(angle), TARGET_THICKNESS])
        height = rng.uniform(0.05, 0.4)
        lateral = rng.uniform(-0.6, 0.6, 2) * height * math.tan(math.radians(30))
        try:
            q = inverse_camera_position(target + np.array([*lateral, height]), NOMINAL)
        except ValueError:
            continue  # out of reach
        plant.place_target(target)
        plant.set_joint_positions(q)
        row = _compare(plant)
        if row is not None:
            rows.append(row)
    return np.array(rows)


def start_poses(plant: OscarPlant, count: int) -> np.ndarray:
    task = ReachTask(plant, Oracle(plant), TaskConfig(babbling_samples=0), seed=0)
    rows = []
    while len(rows) < count:
        task._new_target_and_start(task._targets)
        row = _compare(plant)
        if row is not None:
            rows.append(row)
    return np.array(rows)


def _report(name: str, rows: np.ndarray) -> None:
    area, difference, distance = rows.T
    radius = np.sqrt(area / math.pi)
    print(
        f"{name} (n={len(rows)}): area within {100 * np.max(np.abs(difference) / area):.1f} % "
        f"({np.max(np.abs(difference) / np.sqrt(radius)):.2f} sqrt(r) px), centroid within "
        f"{distance.max():.2f} px"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=3000, help="random poses")
    args = parser.parse_args()
    plant = OscarPlant(camera="rendered")
    rows = random_poses(plant, args.poses, np.random.default_rng(0))
    area = rows[:, 0]
    for low, high in [(0, 200), (200, 600), (600, 1600), (1600, 1e9)]:
        band = (area >= low) & (area < high)
        if band.any():
            _report(f"random poses, {low:g}-{high:g} px", rows[band])
    _report("random poses, all", rows)
    _report("the task's start poses", start_poses(plant, 500))


if __name__ == "__main__":
    main()
