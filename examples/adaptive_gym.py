"""An adaptive controller in the Gymnasium environment: error against episodes under a drift.

The controller is a project learner (the nested network by default): it predicts each move
from the observation and learns from every episode's samples, as in a CLI cell. A frozen
copy (the same learner, which stops learning at the first drift the info's drift log shows)
runs the same episodes beside it. The plot shows the grasp error after three moves (the
ballistic one and two feedback moves, in mm) of each episode and its running median.

    python examples/adaptive_gym.py adaptive_gym.png            # about 10 seconds
    python examples/adaptive_gym.py out.png --learner kohonen --episodes 400
"""

from __future__ import annotations

import argparse

import gymnasium
import matplotlib
import numpy as np

import testbed.gym

matplotlib.use("Agg")
import matplotlib.pyplot as plt

#: Episodes of the running median in the plot.
WINDOW = 15


def run(env, learner, seed: int, episodes: int, freeze_at_drift: bool) -> list[float]:
    """Drive ``learner`` through ``episodes`` episodes; return their errors after 3 moves, mm."""
    errors = []
    observation, info = env.reset(seed=seed, options={"babble": learner})
    for episode in range(episodes):
        if episode:
            observation, info = env.reset()
        learning = not (freeze_at_drift and info["drifts"])
        done = False
        while not done:
            visible = observation[5] == 1.0  # out of view the task makes its recovery move
            action = learner.predict_one(observation[:5]) if visible else np.zeros(3)
            observation, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        if learning:
            for u, move in info["samples"]:
                learner.learn_one(u, move)
        moves = info["errors"]  # the grasp error after every move, metres
        errors.append(1000.0 * moves[min(3, len(moves)) - 1] if moves else np.nan)
    return errors


def running_median(values: list[float], window: int = WINDOW) -> np.ndarray:
    values = np.asarray(values)
    return np.array(
        [np.nanmedian(values[max(0, k - window + 1) : k + 1]) for k in range(len(values))]
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("png", help="where to write the plot")
    parser.add_argument("--scenario", default="quick:forearm-wear-step", help="suite:scenario")
    parser.add_argument("--learner", default="nested", help="a registered learner")
    parser.add_argument("--episodes", type=int, default=300, help="episodes (default 300)")
    parser.add_argument("--seed", type=int, default=0, help="the suite's seed index")
    parser.add_argument("--camera", default="fast", choices=["fast", "rendered"])
    args = parser.parse_args(argv)
    env = gymnasium.make(
        testbed.gym.ENV_ID, scenario=args.scenario, camera=args.camera, episodes=args.episodes
    )
    base = env.unwrapped.base_seed
    curves = {}
    for label, frozen in (("adaptive", False), ("frozen at the drift", True)):
        learner = testbed.gym.make_learner(args.learner, seed=args.seed, base_seed=base)
        curves[label] = run(env, learner, args.seed, args.episodes, freeze_at_drift=frozen)
    drifts = env.unwrapped.drifts_begun(args.episodes - 1)
    figure, axes = plt.subplots(figsize=(8, 4.5))
    for (label, errors), colour in zip(curves.items(), ("tab:blue", "tab:orange"), strict=True):
        axes.plot(errors, ".", color=colour, alpha=0.3, markersize=3)
        axes.plot(running_median(errors), color=colour, label=f"{args.learner}, {label}")
    for drift in drifts:
        axes.axvline(drift["onset"], color="grey", linestyle="--")
        axes.annotate(drift["label"], (drift["onset"], 1.0), xycoords=("data", "axes fraction"),
                      xytext=(3, -12), textcoords="offset points", color="grey")  # fmt: skip
    axes.axhline(1.0, color="green", linewidth=0.8, label="1 mm precision")
    axes.set_yscale("log")
    axes.set_xlabel("episode (trial)")
    axes.set_ylabel("grasp error after 3 moves, mm")
    axes.set_title(f"{args.scenario}, seed {args.seed}: {env.spec.id}")
    axes.legend(loc="upper right")
    figure.tight_layout()
    figure.savefig(args.png, dpi=120)
    env.close()
    onset = drifts[0]["onset"] if drifts else args.episodes
    for label, errors in curves.items():
        spans = {
            "the 50 episodes before the drift": errors[max(0, onset - 50) : onset],
            "the 20 after it": errors[onset : onset + 20],
            "the last 50": errors[-50:],
        }
        medians = ", ".join(
            f"{np.nanmedian(span):.3f} mm over {name}" for name, span in spans.items() if span
        )
        print(f"{label}: median error after 3 moves {medians}")
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
