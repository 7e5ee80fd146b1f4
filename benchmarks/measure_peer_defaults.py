"""Do the peers learn with their defaults? LWPR, I-SSGPR and XCSF on streams of 1-20 inputs.

Each learner is built with its defaults (only the box and the output count given), predicts
every sample before it learns it, and is scored by its prequential MAE divided by that of
the running mean of the outputs seen so far (the predictor that knows nothing of the inputs):
below 1 it learns something, near 0 it learns the function. Beside it: the model's size at
the end (LWPR's receptive fields over all outputs, I-SSGPR's random frequencies, XCSF's
macro-classifiers) and the CPU seconds of the stream.

Streams (``STREAMS``), each ``--samples`` long (20,000), inputs uniform in their box:

* ``ridge``: y = sin(1.5 s1) + 0.5 cos(1.5 s2), with s1, s2 the projections of the centred,
  box-normalised input on two random unit directions (scaled to unit variance), so every
  input matters and the function's scale does not change with the input count;
* ``ridge-rough``: |s1| + 0.5 sign(s2) + N(0, 0.1^2) noise: a kink and a jump;
* ``bumps``: three Gaussian bumps (width 0.15 of the box) in the first two inputs, the others
  irrelevant;
* River's ``Friedman``, ``FriedmanDrift`` (global-local-abrupt: local changes at 1/3, 2/3
  and 5/6 of the stream; 10 inputs of which 5 matter) and ``Planes2D`` (10 discrete inputs
  in {-1, 0, 1}, two linear regimes, noise N(0, 1): the best MAE, 0.80, is 0.22 of the
  running mean's, 3.63).

The first ten (``ridge`` and ``ridge-rough`` with 1, 2, 5, 10 and 20 inputs on [0, 1]^n)
are where LWPR's default schedule was tuned; the others are held out: other input counts
(3, 6, 8, 12, 15), other boxes ([-1, 1]^n, [-5, 5]^n, [0, 100]^n, [100, 200]^n: the peers
normalise inputs by the box, so a box matters only with the outputs' units, scaled by 100
where the box is [0, 100] or [100, 200]), irrelevant inputs, River's streams and a drift.

Run against another tree (HEAD's defaults, say) with ``PYTHONPATH=<that tree>``;
``--output-scale`` multiplies every stream's outputs (LWPR's metric learning and XCSF's
``e0`` depend on the outputs' units), ``--lwpr-widening`` measures LWPR's default schedule
with another power (``learners.lwpr.WIDENING``). What a learner said (``warnings.warn``)
is named after its cell: "none predicts" (LWPR: no field of an output predicts), "a field
for most samples" (LWPR: more than 3/4 of the samples added a field).

Usage: python benchmarks/measure_peer_defaults.py [--learners lwpr ssgpr xcsf]
    [--samples N] [--streams NAME ...] [--output-scale F] [--lwpr-widening K]
"""

from __future__ import annotations

import argparse
import importlib
import time
import warnings

import numpy as np
from measurements import markdown_table, stamp_line

import learners

SAMPLES = 20_000


def _directions(n: int, rng: np.random.Generator) -> np.ndarray:
    directions = rng.standard_normal((2, n))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)


def ridge(unit: np.ndarray, rng: np.random.Generator, rough: bool) -> np.ndarray:
    s = (unit - 0.5) @ _directions(unit.shape[1], rng).T * 2.0 * np.sqrt(3.0)
    if rough:
        return np.abs(s[:, 0]) + 0.5 * np.sign(s[:, 1]) + 0.1 * rng.standard_normal(len(unit))
    return np.sin(1.5 * s[:, 0]) + 0.5 * np.cos(1.5 * s[:, 1])


def bumps(unit: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    centres, heights = rng.uniform(0.2, 0.8, (3, 2)), rng.uniform(0.5, 1.5, 3)
    distance2 = np.sum((unit[:, None, :2] - centres[None]) ** 2, axis=2)
    return np.exp(-distance2 / (2 * 0.15**2)) @ heights


def synthetic(kind: str, n: int, box: tuple[float, float], scale: float, seed: int, count: int):
    rng = np.random.default_rng(seed)
    unit = rng.uniform(size=(count, n))
    if kind == "bumps":
        y = bumps(unit, rng)
    else:
        y = ridge(unit, rng, rough=kind == "ridge-rough")
    low, high = np.full(n, box[0], dtype=float), np.full(n, box[1], dtype=float)
    return low + unit * (high - low), scale * y[:, None], low, high


def river_stream(kind: str, seed: int, count: int):
    from river.datasets import synth

    if kind == "Friedman":
        data = synth.Friedman(seed=seed)
    elif kind == "FriedmanDrift":
        data = synth.FriedmanDrift(
            drift_type="lea", position=(count // 3, 2 * count // 3, 5 * count // 6), seed=seed
        )
    else:
        data = synth.Planes2D(seed=seed)
    rows = list(data.take(count))
    keys = sorted(rows[0][0])
    x = np.array([[row[0][k] for k in keys] for row in rows], dtype=float)
    y = np.array([[row[1]] for row in rows], dtype=float)
    box = (-1.0, 1.0) if kind == "Planes2D" else (0.0, 1.0)
    return x, y, np.full(10, box[0]), np.full(10, box[1])


#: (name, kind, inputs, box, output scale, seed, tuned on): the tuning streams first.
STREAMS = [
    *[(f"ridge-{n}", "ridge", n, (0.0, 1.0), 1.0, n, True) for n in (1, 2, 5, 10, 20)],
    *[(f"ridge-rough-{n}", "ridge-rough", n, (0.0, 1.0), 1.0, n, True) for n in (1, 2, 5, 10, 20)],
    ("ridge-3", "ridge", 3, (-1.0, 1.0), 1.0, 103, False),
    ("ridge-8", "ridge", 8, (0.0, 100.0), 100.0, 108, False),
    ("ridge-15", "ridge", 15, (-5.0, 5.0), 1.0, 115, False),
    ("ridge-rough-6", "ridge-rough", 6, (-1.0, 1.0), 1.0, 106, False),
    ("ridge-rough-12", "ridge-rough", 12, (100.0, 200.0), 100.0, 112, False),
    ("bumps-4", "bumps", 4, (0.0, 1.0), 1.0, 204, False),
    ("bumps-20", "bumps", 20, (-1.0, 1.0), 1.0, 220, False),
    ("Friedman", "Friedman", 10, (0.0, 1.0), 1.0, 42, False),
    ("FriedmanDrift", "FriedmanDrift", 10, (0.0, 1.0), 1.0, 42, False),
    ("Planes2D", "Planes2D", 10, (-1.0, 1.0), 1.0, 42, False),
]


def stream(name: str, count: int):
    _, kind, n, box, scale, seed, _ = next(entry for entry in STREAMS if entry[0] == name)
    if kind in ("Friedman", "FriedmanDrift", "Planes2D"):
        return river_stream(kind, seed, count)
    return synthetic(kind, n, box, scale, seed, count)


def score(name: str, x, y, low, high) -> dict[str, float]:
    """Prequential MAE / the running mean's, the model's size, CPU seconds, warnings."""
    model = learners.make_learner(name, low=low, high=high, n_outputs=y.shape[1], seed=0)
    error = baseline = 0.0
    mean = np.zeros(y.shape[1])
    start = time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
            error += np.mean(np.abs(model.predict_one(xi) - yi))
            baseline += np.mean(np.abs(mean - yi))
            model.learn_one(xi, yi)
            mean += (yi - mean) / (i + 1)
    return {
        "ratio": error / baseline,
        "mae": error / len(x),
        "size": model.stats()["n_nodes"],
        "cpu": time.process_time() - start,
        "warnings": sorted({said(str(w.message)) for w in caught}),
    }


def said(message: str) -> str:
    """A short name for a learner's warning."""
    if "no receptive field" in message:
        return "none predicts"
    if "receptive fields after" in message:
        return "a field for most samples"
    return message[:60]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--learners", nargs="+", default=["lwpr", "ssgpr", "xcsf"])
    parser.add_argument("--samples", type=int, default=SAMPLES, help="samples per stream")
    parser.add_argument("--streams", nargs="+", help="a subset of the streams, by name")
    parser.add_argument("--output-scale", type=float, default=1.0, help="outputs times this")
    parser.add_argument("--lwpr-widening", type=float, help="learners.lwpr.WIDENING to use")
    arguments = parser.parse_args()
    if arguments.lwpr_widening is not None:
        importlib.import_module("learners.lwpr").WIDENING = arguments.lwpr_widening
    names = arguments.streams or [entry[0] for entry in STREAMS]
    print(stamp_line())
    print(
        f"learners from {learners.__file__}; {arguments.samples:,} samples per stream, "
        f"outputs times {arguments.output_scale:g}"
    )
    rows = []
    for name in names:
        entry = next(e for e in STREAMS if e[0] == name)
        x, y, low, high = stream(name, arguments.samples)
        y = y * arguments.output_scale
        box = f"[{low[0]:g}, {high[0]:g}]^{len(low)}"
        row = [name, len(low), box, "tuning" if entry[6] else "held out"]
        for learner in arguments.learners:
            result = score(learner, x, y, low, high)
            told = "; ".join(result["warnings"])
            row.append(f"{result['ratio']:.3f} ({result['size']:.0f})" + (f", {told}" * bool(told)))
            print(
                f"{name:>15} {learner:>6}: MAE / mean's {result['ratio']:.3f} "
                f"(MAE {result['mae']:.4g}), size {result['size']:.0f}, "
                f"{result['cpu']:.1f} s CPU, said: {told or '-'}",
                flush=True,
            )
        rows.append(row)
    header = ["stream", "inputs", "box", "role"]
    header += [f"{learner}: MAE / mean's (size)" for learner in arguments.learners]
    print(markdown_table((header, rows)))


if __name__ == "__main__":
    main()
