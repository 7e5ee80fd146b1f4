"""What the box costs the wrapped nested network on River's streams: the right box, the box
found from the stream, and a wrong one.

For each stream, ``progressive_val_score`` (prequential MAE) of ``LearnerRegressor("nested")``
with the box

* ``range``: the range of the whole stream (the right box, read off the data beforehand);
* ``box_from_samples``: the same, widened by the default margin (10 % of each range per side);
* ``warm-up``: no box given: the range of the first ``warm_up`` samples widened by ``margin``;
* ``[0, 1]``: every feature in [0, 1] (TrumpApproval only: a wrong box; all its inputs lie
  outside it).

It also prints how many learned samples lay outside the box (``n_outside_box``) and whether
the wrapper warned. Run ``.venv/bin/python examples/river_box.py`` (``--warm-up``,
``--margin`` and ``--samples`` change the settings; docs/guide/river.md quotes its output).
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
from river import datasets, evaluate, metrics

from learners.river_api import LearnerRegressor, box_from_samples


def streams(samples: int) -> dict:
    """Name -> a function giving a fresh stream of (x, y) pairs."""
    return {
        "TrumpApproval": lambda: datasets.TrumpApproval().take(samples),
        "ChickWeights": lambda: datasets.ChickWeights().take(samples),
        "Friedman": lambda: datasets.synth.Friedman(seed=1).take(samples),
    }


def score(stream, model) -> tuple[float, int, bool]:
    """Prequential MAE, learned samples outside the box, and whether the wrapper warned."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mae = evaluate.progressive_val_score(stream, model, metrics.MAE()).get()
    warned = any("outside the box" in str(warning.message) for warning in caught)
    return mae, model.n_outside_box, warned


def boxes(name: str, make, warm_up: int, margin: float) -> dict:
    """Box label -> the estimator to score with it."""
    rows = list(make())
    features = list(rows[0][0])
    data = np.array([[x[f] for f in features] for x, _ in rows], dtype=float)
    models = {
        "range": LearnerRegressor(
            "nested", features, data.min(axis=0).tolist(), data.max(axis=0).tolist()
        ),
        "box_from_samples": LearnerRegressor("nested", features, *box_from_samples(rows, features)),
        f"warm-up {warm_up}, margin {margin}": LearnerRegressor(
            "nested", features, warm_up=warm_up, margin=margin
        ),
    }
    if name == "TrumpApproval":
        models["[0, 1]"] = LearnerRegressor("nested", features, [0.0] * 6, [1.0] * 6)
    return models


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--warm-up", type=int, default=100, help="warm-up samples (default 100)")
    parser.add_argument("--margin", type=float, default=0.1, help="warm-up margin (default 0.1)")
    parser.add_argument("--samples", type=int, default=3000, help="most samples per stream")
    args = parser.parse_args(argv)
    for name, make in streams(args.samples).items():
        print(f"{name}, {sum(1 for _ in make())} samples")
        for label, model in boxes(name, make, args.warm_up, args.margin).items():
            mae, outside, warned = score(make(), model)
            warning = "warned" if warned else "no warning"
            print(f"  {label:>24}: MAE {mae:.4f}, {outside:4d} outside the box, {warning}")


if __name__ == "__main__":
    main()
