"""How exact are the task's own samples with the rendered camera, and what the noise bound drops.

Runs motor babbling and some trials of a learner on the nominal rendered plant, collects
every pose pair the task would consider (all pairs, before the ``max_pairs`` subset) whose
virtual target is in front of the camera and inside the image, and compares each pair's
(x~, y~, A~) with the exact projection of the true virtual target. Prints the share of
pairs the sensing-error bound drops and the worst errors with and without it.

    .venv/bin/python benchmarks/bench_samples.py [--trials 100] [--learner nested]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import learners
import testbed.task
from plants.oscar import GOAL_HEIGHT, OscarPlant
from testbed import samples
from testbed.task import ReachTask, TaskConfig, input_box


def _truth(plant: OscarPlant, pose_i, pose_j) -> np.ndarray:
    """Exact (x, y, A) from pose i of the point GOAL_HEIGHT below camera j (nominal plant)."""
    plant.set_joint_positions(pose_j.joints)
    X_WC = plant.camera_pose()
    virtual = X_WC.translation() + X_WC.rotation().matrix() @ np.array([0, 0, GOAL_HEIGHT])
    plant.set_joint_positions(pose_i.joints)
    p_C = plant.camera_pose().inverse() @ virtual
    f, r = plant.params.focal_length, plant.params.target_radius
    return np.array([f * p_C[0] / p_C[2], f * p_C[1] / p_C[2], math.pi * (f * r / p_C[2]) ** 2])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100, help="trials after babbling")
    parser.add_argument("--learner", default="nested", help="registered learner name")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", help="write every pair's errors and bounds to this .npz")
    args = parser.parse_args()

    trials: list[list] = []
    original = testbed.task.build_samples

    def capture(poses, *rest, **options):
        trials.append(list(poses))
        return original(poses, *rest, **options)

    testbed.task.build_samples = capture
    low, high = input_box()
    learner = learners.make_learner(args.learner, low=low, high=high, n_outputs=3, seed=1)
    plant = OscarPlant(camera="rendered")
    task = ReachTask(plant, learner, TaskConfig(), seed=args.seed)
    task.babble()
    episodes = len(trials)
    for trial in range(args.trials):
        task.run_trial(trial)
    testbed.task.build_samples = original

    exact_plant = OscarPlant(camera="fast")
    goal_area, half = plant.goal_area(), plant.params.image_width / 2
    pixel_errors, area_errors, kept, bounds, babbling = [], [], [], [], []
    for number, poses in enumerate(trials):
        for i, j in samples.pair_indices(len(poses), "all"):
            if poses[i].segment != poses[j].segment:
                continue
            adjusted = samples.adjusted_observation(poses[i], poses[j], goal_area)
            if adjusted is None or np.max(np.abs(adjusted[:2])) > half:
                continue
            truth = _truth(exact_plant, poses[i], poses[j])
            pixel_errors.append(np.max(np.abs(adjusted[:2] - truth[:2])))
            area_errors.append(abs(adjusted[2] / truth[2] - 1.0))
            pixels, area = samples.sensing_error(poses[i], poses[j], goal_area, adjusted)
            kept.append(
                pixels <= samples.MAX_SAMPLE_ERROR and area <= samples.MAX_SAMPLE_AREA_ERROR
            )
            bounds.append((pixels, area))
            babbling.append(number < episodes)
    pixel_errors, area_errors, kept, babbling = map(
        np.array, (pixel_errors, area_errors, kept, babbling)
    )
    if args.save:
        np.savez(args.save, pixel_errors=pixel_errors, area_errors=area_errors, bounds=bounds)
    print(
        f"{len(kept)} pairs in the image from {episodes} babbling episodes "
        f"(for {task.config.babbling_samples} samples) and {args.trials} trials"
    )
    print(
        f"dropped by the sensing-error bound: {100 * (1 - kept.mean()):.1f} % "
        f"(babbling {100 * (1 - kept[babbling].mean()):.1f} %, "
        f"trials {100 * (1 - kept[~babbling].mean()):.1f} %)"
    )
    for name, mask in (("without the bound", np.ones_like(kept)), ("with the bound", kept)):
        print(
            f"{name}: centroid error 99 % {np.percentile(pixel_errors[mask], 99):.2f} px, "
            f"worst {pixel_errors[mask].max():.2f} px; area error 99 % "
            f"{100 * np.percentile(area_errors[mask], 99):.1f} %, worst "
            f"{100 * area_errors[mask].max():.1f} %"
        )


if __name__ == "__main__":
    main()
