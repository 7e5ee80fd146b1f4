"""I-SSGPR against closed forms: the exact GP it approximates, batch least squares, its own
numpy reference, the marginal likelihood's gradient, and forgetting."""

from __future__ import annotations

import ast
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import approx_fprime

from learners import ssgpr_core
from learners.registry import hyperparameter_defaults
from learners.ssgpr import (
    LENGTH_SCALE_BOUNDS,
    NOISE_VARIANCE_BOUNDS,
    SIGNAL_VARIANCE_BOUNDS,
    SparseSpectrumGP,
    fit_hyperparameters,
    negative_log_marginal_likelihood,
    squared_exponential,
)
from tests.conftest import examples

BOX = (-np.ones(2), np.ones(2))  # normalised coordinates are the inputs themselves


def fixed_gp(n_features: int, seed: int = 0, **kwargs) -> SparseSpectrumGP:
    """An SSGPR with the constructor's hyperparameters for ever (no marginal-likelihood fit)."""
    params = {"length_scale": 0.5, "signal_variance": 1.0, "noise_variance": 0.01, **kwargs}
    return SparseSpectrumGP(
        low=BOX[0], high=BOX[1], n_outputs=1, seed=seed, n_features=n_features, init_samples=0,
        **params,
    )  # fmt: skip


def small_data(seed: int = 0, n: int = 20):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, 2))
    y = np.sin(3 * x[:, :1]) + x[:, 1:] ** 2
    return x, y


def exact_gp_mean(x, y, queries, length_scale=0.5, signal_variance=1.0, noise_variance=0.01):
    scales = np.full(x.shape[1], length_scale)
    covariance = squared_exponential(x, x, scales, signal_variance)
    covariance += noise_variance * np.eye(len(x))
    return squared_exponential(queries, x, scales, signal_variance) @ np.linalg.solve(covariance, y)


#: (frequencies D, seeds averaged): 50, 200, 800 and 3200 features (2 D each).
FEATURE_SWEEP = ((25, 8), (100, 8), (400, 4), (1600, 2))


def approximation_errors() -> list[float]:
    """RMS distance of the SSGPR mean from the exact GP mean on 40 probes, averaged over
    seeds, for each D of FEATURE_SWEEP (20 samples of a 2-D function)."""
    x, y = small_data()
    queries = np.random.default_rng(1).uniform(-1, 1, (40, 2))
    target = exact_gp_mean(x, y, queries)
    errors = []
    for n_features, seeds in FEATURE_SWEEP:
        rms = []
        for seed in range(seeds):
            gp = fixed_gp(n_features, seed=seed)
            for xi, yi in zip(x, y, strict=True):
                gp.learn_one(xi, yi)
            predicted = np.array([gp.predict_one(q) for q in queries])
            rms.append(np.sqrt(np.mean((predicted - target) ** 2)))
        errors.append(float(np.mean(rms)))
    return errors


def test_the_mean_approaches_the_exact_gp_mean_as_features_grow():
    """Random Fourier features approximate the kernel with an error O(1/sqrt(D)); the
    posterior mean inherits it. Per 4x more frequencies the averaged error about halves."""
    errors = approximation_errors()
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 1.0), errors  # shrinks at every step
    # Theory: 2 per step (sqrt(4)), 8 over the range; generous bounds for 2-8 seeds.
    assert 1.4 < np.exp(np.mean(np.log(ratios))) < 3.0, errors
    assert errors[-1] < 0.03 * np.std(small_data()[1]), errors


@pytest.mark.parametrize("forgetting", [1.0, 0.97])
def test_incremental_updates_equal_the_batch_cholesky(forgetting):
    """R and the weights after n rank-one updates equal the Cholesky factor of the full
    (forgetting-weighted) matrix and its least-squares solution."""
    x, y = small_data(seed=2, n=60)
    gp = fixed_gp(30, seed=3, forgetting=forgetting)
    for xi, yi in zip(x, y, strict=True):
        gp.learn_one(xi, yi)
    angles = x @ gp._frequencies.T
    phi = np.sqrt(1.0 / 30) * np.hstack([np.cos(angles), np.sin(angles)])
    decay = forgetting ** np.arange(len(x) - 1, -1, -1.0)
    matrix = forgetting ** len(x) * 0.01 * np.eye(60) + phi.T @ (decay[:, None] * phi)
    if forgetting < 1:  # the prior given back: 0.01 (1 - lambda^60) on coordinate i mod 60
        np.add.at(matrix, (np.arange(60), np.arange(60)), 0.01 * (1 - forgetting**60) * decay)
    information = phi.T @ (decay[:, None] * y)
    np.testing.assert_allclose(gp._factor, np.linalg.cholesky(matrix).T, rtol=0, atol=1e-11)
    np.testing.assert_allclose(gp._weights, np.linalg.solve(matrix, information), atol=1e-8)


@settings(max_examples=examples(25), deadline=None)
@given(
    seed=st.integers(0, 2**31),
    n_outputs=st.integers(1, 3),
    n_features=st.integers(1, 12),
    init_samples=st.sampled_from([0, 5, 12]),
    forgetting=st.sampled_from([1.0, 0.95, 0.5]),
    samples=st.integers(1, 30),
)
def test_compiled_core_equals_the_numpy_reference(
    seed, n_outputs, n_features, init_samples, forgetting, samples
):
    rng = np.random.default_rng(seed)
    low = rng.uniform(-5, 0, 3)
    high = low + rng.uniform(0.1, 5, 3)
    gps = [
        SparseSpectrumGP(
            low=low,
            high=high,
            n_outputs=n_outputs,
            seed=seed,
            n_features=n_features,
            init_samples=init_samples,
            forgetting=forgetting,
            optimiser_iterations=5,
            core=core,
        )
        for core in ("compiled", "numpy")
    ]
    x = rng.uniform(low, high, (samples, 3))
    y = rng.normal(size=(samples, n_outputs)) * rng.uniform(0.1, 10)
    for xi, yi in zip(x, y, strict=True):
        for gp in gps:
            gp.learn_one(xi, yi)
        a, b = (gp.predict_one(xi) for gp in gps)
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(gps[0]._factor, gps[1]._factor, rtol=1e-10, atol=1e-10)
    assert gps[0].stats() == gps[1].stats()


def test_marginal_likelihood_gradient_matches_finite_differences():
    rng = np.random.default_rng(4)
    inputs = rng.uniform(-1, 1, (25, 3))
    targets = np.stack([np.sin(2 * inputs[:, 0]), inputs[:, 1] * inputs[:, 2]], axis=1)
    point = np.log([0.7, 1.3, 0.4, 1.5, 0.05])
    value, gradient = negative_log_marginal_likelihood(point, inputs, targets)
    numeric = approx_fprime(
        point, lambda p: negative_log_marginal_likelihood(p, inputs, targets)[0]
    )
    np.testing.assert_allclose(gradient, numeric, rtol=1e-4, atol=1e-4)
    # The value itself: the textbook -log N(y; 0, K) summed over the two outputs.
    scales, sf2, sn2 = np.exp(point[:3]), np.exp(point[3]), np.exp(point[4])
    covariance = squared_exponential(inputs, inputs, scales, sf2) + sn2 * np.eye(25)
    sign, log_det = np.linalg.slogdet(2 * np.pi * covariance)
    expected = sum(0.5 * t @ np.linalg.solve(covariance, t) + 0.5 * log_det for t in targets.T)
    assert sign > 0 and value == pytest.approx(expected, rel=1e-10)


def test_the_fit_finds_the_noise_and_ignores_an_irrelevant_input():
    """y = sin(3 z0) + N(0, 0.1^2): after the initial batch the noise variance (of the
    standardised targets) is near 0.01 / var(y), the length scale of z1 far above z0's, and
    the predictions are near the noise-free function."""
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, (400, 2))
    clean = np.sin(3 * x[:, 0])
    y = (clean + 0.1 * rng.standard_normal(400))[:, None]
    gp = SparseSpectrumGP(low=BOX[0], high=BOX[1], n_outputs=1, seed=0, init_samples=200)
    queries = rng.uniform(-1, 1, (100, 2))

    def rms_error():
        predicted = np.array([gp.predict_one(q)[0] for q in queries])
        return np.sqrt(np.mean((predicted - np.sin(3 * queries[:, 0])) ** 2))

    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        gp.learn_one(xi, yi)
        assert gp.fitted == (i + 1 >= 200)
        assert gp.stats()["n_samples"] == (0 if gp.fitted else i + 1)
        if i + 1 == 200:  # the batch is learned again with the chosen values at once
            assert rms_error() < 0.06
    noise = gp._noise_variance * np.var(y[:200])
    assert 0.005 < noise < 0.02, noise
    assert gp._length_scales[1] > 5 * gp._length_scales[0], gp._length_scales
    assert rms_error() < 0.05


def test_forgetting_follows_a_changed_function_and_no_forgetting_does_not():
    rng = np.random.default_rng(6)
    x = rng.uniform(-1, 1, (1200, 2))
    before, after = np.sin(3 * x[:, :1]), np.sin(3 * x[:, :1]) + 1.0
    errors = {}
    for forgetting in (1.0, 0.98):
        gp = fixed_gp(50, forgetting=forgetting)
        for i, xi in enumerate(x):
            gp.learn_one(xi, before[i] if i < 800 else after[i])
        queries = rng.uniform(-1, 1, (50, 2))
        predicted = np.array([gp.predict_one(q)[0] for q in queries])
        errors[forgetting] = np.mean(np.abs(predicted - np.sin(3 * queries[:, 0]) - 1.0))
    assert errors[0.98] < 0.05 < 0.25 < errors[1.0], errors


def test_forgetting_keeps_the_prior_where_the_data_never_go():
    """Samples on a line excite few directions of the 40 features; with lambda = 0.99 plain
    exponential forgetting lets the prior there fade to nothing (weights of 1e18, predictions
    off by tens on the line itself). With the prior given back, weights stay bounded and the
    line is learned."""
    rng = np.random.default_rng(7)
    gp = fixed_gp(20, forgetting=0.99)
    errors = []
    for i in range(5000):
        t = rng.uniform(-0.3, 0.3)
        if i >= 4500:
            errors.append(abs(gp.predict_one([t, 0.1])[0] - np.sin(3 * t)))
        gp.learn_one([t, 0.1], [np.sin(3 * t)])
    assert np.mean(errors) < 1e-3 and np.max(errors) < 0.01, (np.mean(errors), np.max(errors))
    assert np.abs(gp._weights).max() < 10.0
    off_line = gp.predict_one([0.9, -0.9])[0]
    assert abs(off_line) < 2.0, off_line


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"n_features": 0}, "n_features must be an integer >= 1, got 0"),
        ({"n_features": float("inf")}, "n_features must be an integer >= 1, got inf"),
        ({"n_features": True}, "n_features must be an integer >= 1, got True"),
        ({"init_samples": -1}, "init_samples must be an integer >= 0, got -1"),
        ({"optimiser_iterations": 0}, "optimiser_iterations must be an integer >= 1, got 0"),
        ({"forgetting": 0.0}, r"forgetting must be a finite number in \(0, 1\], got 0.0"),
        ({"forgetting": 1.5}, r"forgetting must be a finite number in \(0, 1\], got 1.5"),
        ({"noise_variance": 0.0}, "noise_variance must be a finite number > 0, got 0.0"),
        ({"length_scale": float("nan")}, "length_scale must be a finite number > 0, got nan"),
        ({"length_scale": float("inf")}, "length_scale must be a finite number > 0, got inf"),
        ({"signal_variance": 0.0}, "signal_variance must be a finite number > 0, got 0.0"),
        ({"core": "gpu"}, "core must be one of 'compiled', 'numpy', got 'gpu'"),
    ],
)
def test_bad_hyperparameters_are_rejected(bad, message):
    with pytest.raises(ValueError, match="^" + message):
        SparseSpectrumGP(low=BOX[0], high=BOX[1], n_outputs=1, **bad)


def noisy_sine(seed: int, n: int):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, 2))
    return x, 0.5 * np.sin(3 * x[:, 0]) + 0.1 * rng.standard_normal(n)


def test_the_fit_and_the_predictions_do_not_depend_on_the_targets_units():
    """Targets are standardised per output before the fit: outputs (y, y) and
    (3 + 0.1 y, 100 + 10 y) give the same hyperparameters, and predictions related by the
    same affine maps (each output its own mean and spread)."""
    x, y = noisy_sine(11, 60)
    units = SparseSpectrumGP(
        low=BOX[0], high=BOX[1], n_outputs=2, n_features=20, init_samples=40,
        optimiser_iterations=30,
    )  # fmt: skip
    scaled = pickle.loads(pickle.dumps(units))
    for xi, yi in zip(x, y, strict=True):
        units.learn_one(xi, [yi, yi])
        scaled.learn_one(xi, [3.0 + 0.1 * yi, 100.0 + 10.0 * yi])
    for key in ("length_scale_mean", "signal_variance", "noise_variance"):
        assert scaled.stats()[key] == pytest.approx(units.stats()[key], rel=1e-9), key
    assert units.stats()["signal_variance"] != 1.0  # the fit moved the constructor's values
    for probe in np.random.default_rng(12).uniform(-1.5, 1.5, (6, 2)):
        a = units.predict_one(probe)
        np.testing.assert_allclose(a[0], a[1], rtol=1e-12)
        np.testing.assert_allclose(
            scaled.predict_one(probe), [3.0 + 0.1 * a[0], 100.0 + 10.0 * a[1]], rtol=1e-9
        )


def test_a_constant_output_is_predicted_as_that_constant():
    x, y = noisy_sine(13, 50)
    gp = SparseSpectrumGP(low=BOX[0], high=BOX[1], n_outputs=2, n_features=10, init_samples=30)
    for xi, yi in zip(x, y, strict=True):
        gp.learn_one(xi, [yi, 4.0])
    for probe in x[:5]:
        assert gp.predict_one(probe)[1] == pytest.approx(4.0, abs=1e-12)


def test_the_fit_stays_inside_its_bounds_where_the_optimum_lies_beyond_them():
    """Noise-free data of z0 alone: the likelihood wants no noise and an infinite length
    scale for z1; the fit stops at the bounds (1e-6 and 20), from a start outside them too."""
    rng = np.random.default_rng(0)
    z = rng.uniform(-1, 1, (40, 2))
    y = np.sin(2 * z[:, :1])
    y = (y - y.mean()) / y.std()
    for start in ((np.ones(2), 1.0, 0.01), (np.full(2, 100.0), 1000.0, 5.0)):
        scales, signal, noise = fit_hyperparameters(z, y, *start, iterations=100)
        assert noise == pytest.approx(NOISE_VARIANCE_BOUNDS[0], rel=1e-9), start
        assert scales[1] == pytest.approx(LENGTH_SCALE_BOUNDS[1], rel=1e-9), start
        assert LENGTH_SCALE_BOUNDS[0] < scales[0] < LENGTH_SCALE_BOUNDS[1]
        assert SIGNAL_VARIANCE_BOUNDS[0] < signal < SIGNAL_VARIANCE_BOUNDS[1]


def test_the_fit_improves_on_its_start_within_its_iteration_cap():
    """One iteration already lowers -log p(y) below the start's, but stops short of what
    100 iterations reach (the cap is honoured)."""
    rng = np.random.default_rng(0)
    z = rng.uniform(-1, 1, (40, 2))
    y = np.sin(2 * z[:, :1]) + 0.05 * rng.standard_normal((40, 1))
    y = (y - y.mean()) / y.std()

    def value(scales, signal, noise):
        return negative_log_marginal_likelihood(np.log([*scales, signal, noise]), z, y)[0]

    start = (np.ones(2), 1.0, 0.01)
    values = [value(*fit_hyperparameters(z, y, *start, iterations=k)) for k in (1, 100)]
    assert values[1] < values[0] - 1.0 < value(*start) - 1.0, values


def test_the_search_starts_at_the_given_values():
    """Started at the optimum 100 iterations found, one more iteration stays there."""
    rng = np.random.default_rng(0)
    z = rng.uniform(-1, 1, (40, 2))
    y = np.sin(2 * z[:, :1]) + 0.05 * rng.standard_normal((40, 1))
    y = (y - y.mean()) / y.std()
    best = fit_hyperparameters(z, y, np.ones(2), 1.0, 0.01, iterations=100)
    again = fit_hyperparameters(z, y, *best, iterations=1)
    np.testing.assert_allclose(np.hstack(again), np.hstack(best), rtol=1e-4)


def test_a_covariance_that_is_not_positive_definite_scores_infinity():
    """Duplicated inputs and no noise: the Cholesky factorisation fails, and the search is
    told +inf with a zero gradient of the parameters' shape."""
    inputs = np.repeat(np.random.default_rng(1).uniform(-1, 1, (3, 2)), 2, axis=0)
    point = np.log([0.5, 0.5, 1.0, 1e-300])
    value, gradient = negative_log_marginal_likelihood(point, inputs, np.ones((6, 1)))
    assert value == np.inf
    assert gradient.shape == (4,) and gradient.dtype == np.float64 and not gradient.any()


def test_stats_are_the_state_and_the_hyperparameters_in_use():
    gp = SparseSpectrumGP(
        low=[0, 0, 0], high=[1, 2, 3], n_outputs=2, seed=1, n_features=5, init_samples=4,
        length_scale=0.5, signal_variance=2.0, noise_variance=0.05,
    )  # fmt: skip
    # Omega and Omega / l (5 x 3), R (10 x 10), information and weights (10 x 2), float64.
    state_bytes = 8.0 * (15 + 15 + 100 + 20 + 20)
    expected = {
        "n_nodes": 5.0, "n_samples": 0.0, "memory_bytes": state_bytes, "n_learned": 0.0,
        "fitted": 0.0, "length_scale_mean": 0.5, "signal_variance": 2.0, "noise_variance": 0.05,
    }  # fmt: skip
    assert gp.stats() == expected
    rng = np.random.default_rng(2)
    for _ in range(3):
        gp.learn_one(rng.uniform(0, 1, 3), rng.normal(size=2))
    # Three batch samples kept: 3 inputs and 2 targets each.
    batch = {"n_samples": 3.0, "memory_bytes": state_bytes + 8.0 * 3 * 5, "n_learned": 3.0}
    assert gp.stats() == {**expected, **batch}
    gp.learn_one(rng.uniform(0, 1, 3), rng.normal(size=2))
    fitted = gp.stats()
    assert {k: fitted[k] for k in ("n_samples", "memory_bytes", "n_learned", "fitted")} == {
        "n_samples": 0.0, "memory_bytes": state_bytes, "n_learned": 4.0, "fitted": 1.0,
    }  # fmt: skip
    assert fitted["length_scale_mean"] == np.mean(gp._length_scales) != 0.5
    assert fitted["signal_variance"] == gp._signal_variance != 2.0
    assert fitted["noise_variance"] == gp._noise_variance != 0.05


@pytest.mark.parametrize("core", ["compiled", "numpy"])
def test_the_core_option_chooses_the_kernels_or_their_reference(core, monkeypatch):
    """core="numpy" runs the reference functions, core="compiled" the kernels (their results
    agree to rounding, so only the calls tell them apart)."""
    calls = []
    for name in ("learn", "predict", "learn_reference", "predict_reference"):
        original = getattr(ssgpr_core, name)

        def spy(*args, _original=original, _name=name):
            calls.append(_name)
            return _original(*args)

        monkeypatch.setattr(ssgpr_core, name, spy)
    gp = fixed_gp(3, core=core)
    gp.learn_one([0.1, 0.2], [1.0])
    gp.predict_one([0.1, 0.2])
    suffix = "" if core == "compiled" else "_reference"
    assert calls == ["learn" + suffix, "predict" + suffix]


def test_bad_samples_are_rejected_naming_the_argument():
    gp = fixed_gp(3)
    with pytest.raises(ValueError, match=r"^x must have shape \(2,\)"):
        gp.predict_one([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"^x contains NaN"):
        gp.learn_one([0.1, np.nan], [1.0])
    with pytest.raises(ValueError, match=r"^y must have shape \(1,\)"):
        gp.learn_one([0.1, 0.2], [1.0, 2.0])


def test_without_an_initial_batch_nothing_is_stored_and_one_sample_is_a_batch():
    x, y = noisy_sine(14, 6)
    never = fixed_gp(4)  # init_samples=0: the constructor's values for ever
    once = SparseSpectrumGP(low=BOX[0], high=BOX[1], n_outputs=1, n_features=4, init_samples=1)
    for xi, yi in zip(x, y, strict=True):
        never.learn_one(xi, [yi])
        once.learn_one(xi, [yi])
        assert never.stats()["n_samples"] == 0 and not never.fitted
        assert once.stats()["n_samples"] == 0 and once.fitted
    assert never.stats()["memory_bytes"] == fixed_gp(4).stats()["memory_bytes"]


def test_the_smallest_settings_are_accepted():
    gp = SparseSpectrumGP(
        low=BOX[0], high=BOX[1], n_outputs=1, n_features=1, init_samples=2,
        optimiser_iterations=1, forgetting=1.0,
    )  # fmt: skip
    for xi, yi in zip(*noisy_sine(15, 3), strict=True):
        gp.learn_one(xi, [yi])
    assert gp.fitted and np.isfinite(gp.predict_one([0.0, 0.0])).all()


def documented_defaults(page: Path) -> dict[str, object]:
    """The defaults in a learner page's hyperparameter table (`name` | default | ...); a row
    may name several hyperparameters and give their defaults in the same order."""
    defaults = {}
    for line in page.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not cells[0].startswith("`"):
            continue
        names = [name.strip(" `") for name in cells[0].split(",")]
        values = [ast.literal_eval(value.strip(" `")) for value in cells[1].split(", ")]
        defaults.update(zip(names, values, strict=True))
    return defaults


SSGPR_PAGE = Path(__file__).resolve().parents[2] / "docs" / "learners" / "ssgpr.md"


def test_the_defaults_are_the_manuals():
    documented = documented_defaults(SSGPR_PAGE)
    assert documented == hyperparameter_defaults(SparseSpectrumGP)
    assert len(documented) == 8


def test_a_default_model_is_the_one_the_manuals_defaults_make():
    """Built without hyperparameters or with the manual's defaults spelt out: the same
    constructor values, the fit after exactly ``init_samples`` samples, the same model."""
    documented = documented_defaults(SSGPR_PAGE)
    models = [
        SparseSpectrumGP(low=BOX[0], high=BOX[1], n_outputs=1, seed=0, **extra)
        for extra in ({}, documented)
    ]
    assert models[0].stats() == models[1].stats()
    assert models[0].stats()["n_nodes"] == documented["n_features"]
    x, y = noisy_sine(16, documented["init_samples"])
    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        for model in models:
            model.learn_one(xi, [yi])
        assert models[0].fitted == (i + 1 == documented["init_samples"])
    assert models[0].stats() == models[1].stats()
    for probe in x[:3]:
        assert models[0].predict_one(probe) == models[1].predict_one(probe)


def prequential_ratio(model, x: np.ndarray, y: np.ndarray) -> float:
    """Prequential MAE over that of the running mean of the outputs (1: learns nothing)."""
    error = baseline = 0.0
    mean = np.zeros(y.shape[1])
    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        error += np.mean(np.abs(model.predict_one(xi) - yi))
        baseline += np.mean(np.abs(mean - yi))
        model.learn_one(xi, yi)
        mean += (yi - mean) / (i + 1)
    return error / baseline


@pytest.mark.parametrize(
    ("n_inputs", "low", "high", "units", "bound"),
    [(1, 100.0, 200.0, 100.0, 0.05), (20, -1.0, 1.0, 1.0, 0.4)],
)
def test_the_defaults_learn_on_1_and_20_inputs_whatever_the_box(n_inputs, low, high, units, bound):
    """Three Gaussian bumps in the first input or two (the ``bumps`` streams of
    benchmarks/measure_peer_defaults.py), on a box far from the unit one with outputs in
    the hundreds, and with 18 irrelevant inputs among 20: the defaults (no hyperparameter
    given) learn both within a few thousand samples."""
    rng = np.random.default_rng(n_inputs)
    unit = rng.uniform(size=(3000, n_inputs))
    relevant = min(n_inputs, 2)
    centres, heights = rng.uniform(0.2, 0.8, (3, relevant)), rng.uniform(0.5, 1.5, 3)
    distance2 = np.sum((unit[:, None, :relevant] - centres[None]) ** 2, axis=2)
    y = units * (np.exp(-distance2 / (2 * 0.15**2)) @ heights)[:, None]
    box = np.full(n_inputs, low), np.full(n_inputs, high)
    model = SparseSpectrumGP(low=box[0], high=box[1], n_outputs=1)
    assert prequential_ratio(model, box[0] + unit * (high - low), y) < bound
