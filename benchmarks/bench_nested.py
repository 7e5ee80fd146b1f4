"""Nested network speed: learn/predict rates, storage independence, linear vs feed-forward.

Prints, in one run (budgets from DESIGN.md section 9 and issue 13, on one core):
- learn_one/s and predict_one/s, linear nodes, 5 inputs, 3 outputs, max depth 6, compiled
  core (budgets >= 60,000 and >= 150,000), the same with ``shrinkage="auto"`` (no budget:
  it scores 11 candidates per sample and a prediction reads every node's covariance) and
  the numpy reference, on a uniform stream and on a concentrated one whose tree grows to
  depth 6 (long root-to-leaf paths);
- the same for River's iSOUP tree (multi-target Hoeffding tree) on the same streams, and
  the ratio nested / iSOUP (budget >= 5);
- the Kohonen net's learn_one, compiled / numpy reference (budget >= 3);
- the compiled core's first-call cost in a fresh process, with an empty numba cache and
  with the cache written by the first;
- learn cost with 10^5 samples stored / with 10^3 stored, same stream (budget <= 1.3), with
  the defaults, with ``regime="seed"`` and with splits off (storage alone: the cap also
  changes how far a tree grows, since a split needs its subspace's stored samples);
- CPU of the nested feed-forward network / the nested linear one on the same stream
  (the seed paper claims ~60x over its first 500 trials).

Usage: python benchmarks/bench_nested.py [--quick]
"""

from __future__ import annotations

import os

# One core: keep BLAS from spreading the small products over threads.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from learners.kohonen import KohonenNet  # noqa: E402
from learners.nested import NestedFeedForward, NestedNetwork  # noqa: E402

LOW, HIGH = -np.ones(5), np.ones(5)


def target(x: np.ndarray) -> np.ndarray:
    """A smooth 5-D -> 3-D function."""
    return np.stack(
        [
            np.sin(2 * x[:, 0]) * x[:, 1] + x[:, 2] ** 2,
            np.cos(x[:, 3] + x[:, 4]) * x[:, 0],
            x[:, 1] * x[:, 2] - 0.5 * x[:, 4] ** 2,
        ],
        axis=1,
    )


def stream(kind: str, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        x = rng.uniform(LOW, HIGH, (count, 5))
    else:  # concentrated: a small blob, so the tree splits down to max depth
        x = np.clip(0.3 + 0.03 * rng.normal(size=(count, 5)), LOW, HIGH)
    return x, target(x) + 0.001 * rng.normal(size=(count, 3))


def learn_all(net, x, y) -> float:
    """CPU seconds to learn every sample."""
    start = time.process_time()
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    return time.process_time() - start


def predict_all(net, x) -> float:
    start = time.process_time()
    for xi in x:
        net.predict_one(xi)
    return time.process_time() - start


def rates(
    kind: str, count: int, core: str, label: str = "", **hyperparameters
) -> tuple[float, float]:
    x, y = stream(kind, count, seed=0)
    # Every kernel (learn, predict, a split's) compiled or loaded from the cache before
    # timing: a throwaway network splits on the first samples.
    settings = dict(low=LOW, high=HIGH, n_outputs=3, seed=0, max_depth=6, core=core)
    warm = NestedNetwork(**settings, **hyperparameters)
    learn_all(warm, x[:500], y[:500])
    warm.predict_one(x[0])
    net = NestedNetwork(**settings, **hyperparameters)
    net.learn_one(x[0], y[0])
    learn_seconds = learn_all(net, x[1:], y[1:])
    probes, _ = stream(kind, count, seed=1)
    predict_seconds = predict_all(net, probes)
    stats = net.stats()
    learn_rate, predict_rate = (count - 1) / learn_seconds, count / predict_seconds
    print(
        f"{kind:>12} {core:>8}{label}: learn_one/s {learn_rate:9,.0f}   "
        f"predict_one/s {predict_rate:9,.0f}   "
        f"(nodes {stats['n_nodes']:.0f}, deepest {stats['max_depth_reached']:.0f}, "
        f"chops {stats['n_chops']:.0f}, regime {net.regime_in_use})"
    )
    return learn_rate, predict_rate


def isoup_rates(kind: str, count: int) -> tuple[float, float] | None:
    """River's iSOUP tree on the same stream (dicts built before timing)."""
    try:
        from river.tree import ISOUPTreeRegressor
    except ImportError:
        print(f"{kind:>12}    iSOUP: river not installed (pip install -e '.[river]')")
        return None
    x, y = stream(kind, count, seed=0)
    xs = [dict(enumerate(row.tolist())) for row in x]
    ys = [dict(enumerate(row.tolist())) for row in y]
    tree = ISOUPTreeRegressor()
    start = time.process_time()
    for xi, yi in zip(xs, ys, strict=True):
        tree.learn_one(xi, yi)
    learn_rate = count / (time.process_time() - start)
    probes = [dict(enumerate(row.tolist())) for row in stream(kind, count, seed=1)[0]]
    start = time.process_time()
    for xi in probes:
        tree.predict_one(xi)
    predict_rate = count / (time.process_time() - start)
    print(
        f"{kind:>12}    iSOUP: learn_one/s {learn_rate:9,.0f}   predict_one/s {predict_rate:9,.0f}"
    )
    return learn_rate, predict_rate


def kohonen_ratio(count: int) -> None:
    x, y = stream("uniform", count, seed=5)
    seconds = {}
    for core in ("numpy", "compiled"):
        net = KohonenNet(low=LOW, high=HIGH, n_outputs=3, seed=0, core=core)
        net.learn_one(x[0], y[0])
        seconds[core] = learn_all(net, x[1:], y[1:])
        print(f"  kohonen {core:>8}: {1e6 * seconds[core] / (count - 1):7.1f} us per learn_one")
    speed_up = seconds["numpy"] / seconds["compiled"]
    print(f"kohonen learn_one, compiled speed-up over numpy: {speed_up:.1f}x")


_FIRST_CALL = """
import time
start = time.perf_counter(); cpu = time.process_time()
import numpy as np
from learners.kohonen import KohonenNet
from learners.nested import NestedNetwork
net = NestedNetwork(low=-np.ones(5), high=np.ones(5), n_outputs=3)
net.learn_one(np.zeros(5), np.zeros(3)); net.predict_one(np.zeros(5))
som = KohonenNet(low=-np.ones(5), high=np.ones(5), n_outputs=3)
som.learn_one(np.zeros(5), np.zeros(3)); som.predict_one(np.zeros(5))
print(time.perf_counter() - start, time.process_time() - cpu)
"""


def compilation_cost() -> None:
    """Import + first learn/predict in fresh processes: empty numba cache, then warm."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("empty cache (compiles)", "warm cache (loads)"):
            output = subprocess.run(
                [sys.executable, "-c", _FIRST_CALL],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            ).stdout.split()
            wall, cpu = float(output[0]), float(output[1])
            print(f"  import + first calls, {label}: {wall:5.2f} s wall, {cpu:5.2f} s CPU")


def mean_path_length(net, x) -> float:
    tree = net.tree
    return float(np.mean([len(tree.path(tree.bin_key(xi.tolist()))) for xi in x]))


def storage_ratio(fill: int, measure: int, **hyperparameters) -> float:
    """Same history at caps 10^5 and 10^3: CPU of learning the next samples at each cap."""
    x, y = stream("uniform", fill + measure, seed=2)
    seconds = {}
    for cap in (100_000, 1_000):
        net = NestedNetwork(
            low=LOW, high=HIGH, n_outputs=3, seed=0, max_samples=cap, **hyperparameters
        )
        learn_all(net, x[:fill], y[:fill])
        stored = net.stats()["n_samples"]
        seconds[cap] = learn_all(net, x[fill:], y[fill:])
        print(
            f"  {stored:8,.0f} stored: {1e6 * seconds[cap] / measure:6.1f} us per learn_one "
            f"(nodes {net.stats()['n_nodes']:.0f}, mean path "
            f"{mean_path_length(net, x[fill:]):.2f} nodes)"
        )
    return seconds[100_000] / seconds[1_000]


def feed_forward_ratio(count: int) -> None:
    x, y = stream("uniform", count, seed=3)
    seconds, errors = {}, {}
    for name, cls in (("linear", NestedNetwork), ("ff", NestedFeedForward)):
        net = cls(low=LOW, high=HIGH, n_outputs=3, seed=0)
        seconds[name] = learn_all(net, x, y)
        probes, truth = stream("uniform", 1000, seed=4)
        prediction = np.array([net.predict_one(p) for p in probes])
        errors[name] = np.mean(np.sum((prediction - truth) ** 2, axis=1))
        print(
            f"  nested {name:>6}: {seconds[name]:7.2f} s CPU for {count} samples, "
            f"test mse {errors[name]:.4f}, nodes {net.stats()['n_nodes']:.0f}"
        )
    print(f"nested ff CPU / nested linear CPU: {seconds['ff'] / seconds['linear']:.0f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller streams (a smoke run)")
    quick = parser.parse_args().quick
    count = 5_000 if quick else 20_000
    print("Nested network, linear nodes, 5 in / 3 out, max depth 6 (CPU time, one core)")
    for kind in ("uniform", "concentrated"):
        learn, predict = rates(kind, count, "compiled")
        rates(kind, count, "compiled", " shrinkage auto", shrinkage="auto")
        rates(kind, count // 4, "numpy")
        river = isoup_rates(kind, count // 4)
        if river is not None:
            print(
                f"{kind:>12}: nested / iSOUP learn_one {learn / river[0]:.1f}x, "
                f"predict_one {predict / river[1]:.1f}x"
            )
    kohonen_ratio(500 if quick else 3000)
    print("Compiled core, first-call cost in a fresh process:")
    compilation_cost()
    fill, measure = (10_000, 2_000) if quick else (100_000, 10_000)
    print("Learn cost by samples stored, growing tree (deeper paths with more samples):")
    ratio = storage_ratio(fill, measure)
    print(f"learn cost 10^5 stored / 10^3 stored: {ratio:.2f}")
    print('Same, regime="seed" (this stream decides "noisy", whose tree the cap changes more):')
    ratio = storage_ratio(fill, measure, regime="seed")
    print(f"learn cost 10^5 stored / 10^3 stored, seed regime: {ratio:.2f}")
    print("Same, splits off (one node): the cost of storage alone:")
    ratio = storage_ratio(fill, measure, split_threshold=float("inf"))
    print(f"learn cost 10^5 stored / 10^3 stored, storage alone: {ratio:.2f}")
    feed_forward_ratio(1_000 if quick else 5_000)


if __name__ == "__main__":
    main()
