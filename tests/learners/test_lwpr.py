"""LWPR: compiled core against the numpy reference, known answers and the field rules.

Known answers: the paper's 2-D cross function (normalised MSE and field count, and the
numbers the authors' library gives on the same stream), and a single receptive field with
a kernel much wider than the box, whose prediction is a closed-form lambda-forgetting
weighted least-squares fit of the online-centred data.
"""

from __future__ import annotations

import os
import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learners.lwpr import LWPR, default_metric
from learners.lwpr_core import (
    ALPHA,
    BETA,
    BETA0,
    C_,
    D_,
    LAMBDA,
    M_,
    MEAN_X,
    N_DATA,
    NREG,
    P_,
    SSS2,
    SUM_W,
    TRUST,
    U_,
)
from learners.registry import hyperparameter_defaults
from tests.learners.test_ssgpr import documented_defaults

TOLERANCE = 1e-10


def close(a, b, tolerance=TOLERANCE) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.max(np.abs(b), initial=0.0)))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tolerance * scale))


def cross(x: np.ndarray) -> np.ndarray:
    """The paper's 2-D cross function on [-1, 1]^2."""
    return np.maximum.reduce(
        [
            np.exp(-10 * x[:, 0] ** 2),
            np.exp(-50 * x[:, 1] ** 2),
            1.25 * np.exp(-5 * (x[:, 0] ** 2 + x[:, 1] ** 2)),
        ]
    )


def cross_run(seed: int, epochs: int, **hyperparameters) -> tuple[float, int]:
    """The paper's protocol: 500 noisy points (noise N(0, 0.01)), ``epochs`` shuffled passes,
    normalised MSE on the noiseless 41 x 41 grid; returns (nMSE, receptive fields)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (500, 2))
    y = cross(x) + rng.normal(0, 0.1, 500)
    order = np.concatenate([rng.permutation(500) for _ in range(epochs)])
    model = LWPR(low=[-1, -1], high=[1, 1], n_outputs=1, **hyperparameters)
    for i in order:
        model.learn_one(x[i], y[i : i + 1])
    grid = np.linspace(-1, 1, 41)
    test = np.array([(a, b) for a in grid for b in grid])
    truth = cross(test)
    predicted = np.array([model.predict_one(p)[0] for p in test])
    return float(np.mean((predicted - truth) ** 2) / np.var(truth)), int(model.stats()["n_nodes"])


#: The library's defaults where ours differ (ours are tuned for the 5-D reach task).
LIBRARY_DEFAULTS = {"init_D": 25.0, "w_gen": 0.1}
#: The library's settings for the cross function (its cross.c example).
CROSS_SETTINGS = {"init_D": 50.0, "init_alpha": 250.0, "w_gen": 0.2}


def test_cross_function_reaches_an_nmse_under_0_07_with_about_50_fields():
    """20 epochs of the 500 points: normalised MSE well under 0.1 with ~50 fields."""
    nmse, fields = cross_run(0, 20, **CROSS_SETTINGS)
    assert nmse < 0.07, nmse
    assert 40 <= fields <= 60, fields


@pytest.mark.parametrize(
    ("epochs", "settings", "library_nmse", "library_fields"),
    [
        (1, LIBRARY_DEFAULTS, 0.1490, 16),
        (1, {**LIBRARY_DEFAULTS, "update_D": False}, 0.1616, 15),
        (20, CROSS_SETTINGS, 0.0543, 51),
        (20, {**CROSS_SETTINGS, "diag_only": False}, 0.0550, 49),
    ],
)
def test_cross_function_matches_the_authors_library(epochs, settings, library_nmse, library_fields):
    """On the same stream (seed 0) the authors' C library (LWPR 1.2, built once outside the
    project) printed these nMSE and field counts; its predictions differed from ours by
    < 1e-14 (see docs/learners/lwpr.md)."""
    nmse, fields = cross_run(0, epochs, **settings)
    assert fields == library_fields
    assert abs(nmse - library_nmse) < 5e-5, nmse


def wide_field_model(**overrides) -> LWPR:
    """One receptive field whose kernel is far wider than the box (w > 0.9999 in it)."""
    settings = {"init_D": 1e-5, "update_D": False, "w_gen": 0.1}
    settings.update(overrides)
    return LWPR(low=[-1.0], high=[1.0], n_outputs=1, **settings)


def closed_form_prediction(stream_z, stream_y, first_y, query, model: LWPR) -> float:
    """The single field's prediction at ``query``, from sums over all samples (not recursive)."""
    lambdas = model.final_lambda + (model.init_lambda - model.final_lambda) * (
        model.tau_lambda ** np.arange(len(stream_z))
    )
    centre = stream_z[0]
    w = np.exp(-0.5 * 1e-5 * (np.asarray(stream_z) - centre) ** 2)
    z, y, w = np.asarray(stream_z)[1:], np.asarray(stream_y)[1:], w[1:]
    lam = lambdas[: len(z)]
    prior = 1e-10

    def weights_at(k):
        """Weights of samples 0..k and of the prior after update k."""
        tail = np.array([np.prod(lam[i + 1 : k + 1]) for i in range(k + 1)])
        return w[: k + 1] * tail, prior * np.prod(lam[: k + 1])

    xmz, ymz = np.empty(len(z)), np.empty(len(z))
    for k in range(len(z)):
        a, a0 = weights_at(k)
        mean_x = (a @ z[: k + 1]) / (a0 + a.sum())
        mean_y = (a0 * first_y + a @ y[: k + 1]) / (a0 + a.sum())
        xmz[k], ymz[k] = z[k] - mean_x, y[k] - mean_y
    a, a0 = weights_at(len(z) - 1)
    slope = (a @ (xmz * ymz)) / (model.init_S2 * np.prod(lam) + a @ xmz**2)
    return mean_y + slope * (query - mean_x)


@pytest.mark.parametrize("final_lambda", [0.99999, 0.95])
def test_single_wide_field_is_closed_form_forgetting_least_squares(final_lambda):
    """A wide field without metric updates is exponentially weighted least squares with the
    lambda schedule; with a slope change (2 to 0.5) mid-stream, forgetting (0.95) pulls the
    fit to the new slope, and the closed form tracks both to 1e-9."""
    rng = np.random.default_rng(3)
    z = rng.uniform(-1, 1, 120)
    # Both slopes positive, so the 1-D projection direction u = +1 throughout.
    y = np.where(np.arange(120) < 60, 0.5 + 2.0 * z, -1.0 + 0.5 * z) + rng.normal(0, 0.05, 120)
    model = wide_field_model(final_lambda=final_lambda, tau_lambda=0.9, init_lambda=0.999)
    for zi, yi in zip(z, y, strict=True):
        model.learn_one([zi], [yi])
    assert model.stats()["n_nodes"] == 1
    for query in (-0.7, 0.1, 0.9):
        expected = closed_form_prediction(z, y, y[0], query, model)
        assert abs(model.predict_one([query])[0] - expected) < 1e-9, (query, expected)
    slope = model.predict_one([1.0])[0] - model.predict_one([0.0])[0]
    if final_lambda < 0.99:
        assert abs(slope - 0.5) < 0.15, slope  # the recent samples' slope
    else:
        assert 0.8 < slope < 1.7, slope  # a blend of both halves


def test_single_wide_field_fits_a_linear_function_with_all_projections():
    """On a noiseless linear function of 3 correlated inputs the field's PLS adds the third
    projection and predicts the function to within 1 % of its range. (In more than one
    dimension incremental PLS is not exactly RLS: its projection directions move while the
    statistics that depend on them are forgotten only gradually.)"""
    rng = np.random.default_rng(4)
    mixing = np.array([[1.0, 0.9, 0.0], [0.0, 0.3, 0.8], [0.0, 0.0, 0.2]]) / 2
    coefficients = np.array([1.5, -0.7, 2.0])
    model = LWPR(
        low=-np.ones(3),
        high=np.ones(3),
        n_outputs=1,
        init_D=1e-5,
        update_D=False,
        init_lambda=0.99,
        final_lambda=0.99,
    )
    for x in rng.uniform(-1, 1, (600, 3)) @ mixing:
        model.learn_one(x, [0.3 + coefficients @ x])
    assert model.stats()["n_nodes"] == 1
    assert model._scal[0][0, NREG] == 3
    for x in rng.uniform(-1, 1, (10, 3)) @ mixing:
        assert abs(model.predict_one(x)[0] - (0.3 + coefficients @ x)) < 0.02


@pytest.mark.parametrize("core", ["compiled", "numpy"])
def test_a_new_projection_does_not_predict_before_it_has_2n_samples(core):
    """Right after a third projection is added it has a coefficient but too little data: the
    prediction ignores it (zeroing its coefficient changes nothing)."""
    rng = np.random.default_rng(4)
    mixing = np.array([[1.0, 0.9, 0.0], [0.0, 0.3, 0.8], [0.0, 0.0, 0.2]]) / 2
    model = LWPR(
        low=-np.ones(3),
        high=np.ones(3),
        n_outputs=1,
        init_D=1e-5,
        update_D=False,
        init_lambda=0.99,
        final_lambda=0.99,
        core=core,
    )
    stream = rng.uniform(-1, 1, (600, 3)) @ mixing
    target = np.array([1.5, -0.7, 2.0])
    t = 0
    while model._scal[0][0, NREG] < 3:
        model.learn_one(stream[t], [target @ stream[t]])
        t += 1
    for x in stream[t : t + 2]:
        model.learn_one(x, [target @ x])
    assert model._vecs[0][0, BETA, 2] != 0.0
    muted = pickle.loads(pickle.dumps(model))
    muted._vecs[0][0, BETA, 2] = 0.0
    for probe in stream[:5]:
        assert model.predict_one(probe)[0] == muted.predict_one(probe)[0]


def test_forgetting_speeds_up_tracking_after_a_change():
    """Learn y = sin(3 z) then y = -sin(3 z): lower final_lambda gives a smaller error on the
    new function 300 samples after the change."""
    rng = np.random.default_rng(6)
    z = rng.uniform(-1, 1, 1300)
    y = np.where(np.arange(1300) < 1000, 1.0, -1.0) * np.sin(3 * z)
    errors = {}
    for final in (0.99999, 0.99):
        model = LWPR(low=[-1], high=[1], n_outputs=1, final_lambda=final, tau_lambda=0.99)
        for zi, yi in zip(z, y, strict=True):
            model.learn_one([zi], [yi])
        probe = np.linspace(-0.9, 0.9, 19)
        errors[final] = np.mean([(model.predict_one([p])[0] + np.sin(3 * p)) ** 2 for p in probe])
    assert errors[0.99] < 0.5 * errors[0.99999], errors


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 3), st.floats(0.5, 200.0), st.integers(0, 2**32 - 1))
def test_a_field_is_added_exactly_where_no_activation_exceeds_w_gen(n_inputs, init_d, seed):
    rng = np.random.default_rng(seed)
    model = LWPR(
        low=-np.ones(n_inputs),
        high=np.ones(n_inputs),
        n_outputs=1,
        init_D=init_d,
        update_D=False,
        w_gen=0.3,
    )
    centres = []
    for x in rng.uniform(-1, 1, (40, n_inputs)):
        active = [np.exp(-0.5 * init_d * np.sum((x - c) ** 2)) for c in centres]
        model.learn_one(x, [float(np.sum(x))])
        if max(active, default=0.0) <= 0.3:
            centres.append(x)
        assert model.stats()["n_nodes"] == len(centres)


def test_the_narrower_of_two_overlapping_fields_is_pruned():
    """Two fields both active above w_prune: the one with the larger trace(D) goes."""
    model = LWPR(low=[-1], high=[1], n_outputs=1, init_D=400.0, update_D=False, w_prune=0.25)
    model.learn_one([0.0], [1.0])
    model.learn_one([0.15], [2.0])
    assert model.stats()["n_nodes"] == 2
    model._mats[0][1, D_] *= 1.2  # field at 0.15 narrower (still active > 0.25 at 0.075)
    model._mats[0][1, M_] *= np.sqrt(1.2)
    model.learn_one([0.075], [1.5])
    assert model.stats()["n_nodes"] == 1 and model.stats()["n_pruned"] == 1
    assert model._vecs[0][0, C_, 0] == 0.0  # the field centred at 0 is kept
    assert LWPR(low=[-1], high=[1], n_outputs=1).w_prune == 1.0  # the default never prunes


def test_outputs_are_independent_models():
    rng = np.random.default_rng(7)
    x = rng.uniform(-1, 1, (300, 2))
    y = np.stack([np.sin(2 * x[:, 0]), x[:, 0] * x[:, 1]], axis=1)
    both = LWPR(low=[-1, -1], high=[1, 1], n_outputs=2)
    singles = [LWPR(low=[-1, -1], high=[1, 1], n_outputs=1) for _ in range(2)]
    for xi, yi in zip(x, y, strict=True):
        both.learn_one(xi, yi)
        for d, single in enumerate(singles):
            single.learn_one(xi, yi[d : d + 1])
    for probe in rng.uniform(-1, 1, (10, 2)):
        expected = [single.predict_one(probe)[0] for single in singles]
        np.testing.assert_array_equal(both.predict_one(probe), expected)


def test_inputs_are_normalised_by_the_box():
    """A model on box [2, 12] x [-300, 100] learns exactly as one on [-1, 1]^2 fed the
    normalised inputs."""
    rng = np.random.default_rng(8)
    low, high = np.array([2.0, -300.0]), np.array([12.0, 100.0])
    z = rng.uniform(-1, 1, (200, 2))
    x = low + (z + 1) / 2 * (high - low)
    boxed = LWPR(low=low, high=high, n_outputs=1)
    unit = LWPR(low=[-1, -1], high=[1, 1], n_outputs=1)
    for zi, xi in zip(z, x, strict=True):
        boxed.learn_one(xi, [np.cos(2 * zi[0]) + zi[1]])
        unit.learn_one(zi, [np.cos(2 * zi[0]) + zi[1]])
    assert boxed.stats()["n_nodes"] == unit.stats()["n_nodes"]
    for zi, xi in zip(z[:10], x[:10], strict=True):
        assert close(boxed.predict_one(xi), unit.predict_one(zi), 1e-9)


def correlated_stream(rng, low, high, n_outputs, count):
    """Inputs with correlated coordinates (so PLS needs more than one projection) and a
    smooth noisy function of them."""
    n = low.size
    z = np.clip(rng.uniform(-1, 1, (count, n)) @ rng.normal(0, 0.6, (n, n)), -1, 1)
    x = low + (z + 1) / 2 * (high - low)
    y = np.sin(z @ rng.normal(0, 1.5, (n, n_outputs))) + rng.normal(0, 0.05, (count, n_outputs))
    return x, y


def state(model: LWPR) -> list[np.ndarray]:
    return [
        array[: model._n_rfs[d]]
        for d in range(model.n_outputs)
        for array in (model._mats[d], model._vecs[d], model._scal[d])
    ]


@settings(max_examples=12, deadline=None)
@given(
    st.integers(1, 4),
    st.integers(1, 2),
    st.booleans(),
    st.booleans(),
    st.sampled_from([1.0, 0.6]),
    st.floats(1.0, 50.0),
    st.integers(0, 2**32 - 1),
)
def test_compiled_core_equals_the_numpy_reference(
    n_inputs, n_outputs, diag_only, update_d, w_prune, init_d, seed
):
    rng = np.random.default_rng(seed)
    low = rng.uniform(-5, 5, n_inputs)
    high = low + rng.uniform(0.1, 10, n_inputs)
    models = [
        LWPR(
            low=low,
            high=high,
            n_outputs=n_outputs,
            init_D=init_d,
            diag_only=diag_only,
            update_D=update_d,
            w_prune=w_prune,
            init_lambda=0.99,
            tau_lambda=0.99,
            core=core,
        )
        for core in ("compiled", "numpy")
    ]
    x = rng.uniform(low, high, (250, n_inputs))
    y = np.sin(x @ rng.normal(size=(n_inputs, n_outputs))) + rng.normal(0, 0.05, (250, n_outputs))
    for xi, yi in zip(x, y, strict=True):
        for model in models:
            model.learn_one(xi, yi)
    compiled, reference = models
    assert compiled._n_rfs == reference._n_rfs
    assert compiled.n_pruned == reference.n_pruned
    for a, b in zip(state(compiled), state(reference), strict=True):
        assert close(a, b)
    for probe in rng.uniform(low - 0.2 * (high - low), high, (20, n_inputs)):
        assert close(compiled.predict_one(probe), reference.predict_one(probe))


def test_the_stream_exercises_what_the_core_test_compares():
    """The core-equality stream grows fields, adds projections, adapts metrics and forgets."""
    rng = np.random.default_rng(3)
    low, high = -np.ones(4), np.ones(4)
    model = LWPR(low=low, high=high, n_outputs=1, init_D=10.0, init_lambda=0.99, final_lambda=0.99)
    x, y = correlated_stream(rng, low, high, 1, 200)
    for xi, yi in zip(x, y, strict=True):
        model.learn_one(xi, yi)
    n = model._n_rfs[0]
    assert n > 3
    assert np.max(model._scal[0][:n, NREG]) > 2
    assert not np.allclose(model._mats[0][:n, D_], 10.0 * np.eye(4))
    assert np.all(model._vecs[0][:n, LAMBDA, 0] == 0.99)
    assert np.any(model._vecs[0][:n, MEAN_X] != 0) and np.any(model._scal[0][:n, BETA0] != 0)


@pytest.mark.parametrize(
    ("diag_only", "lam", "n_inputs"),
    [(True, 0.99, 4), (False, 0.99, 4), (True, 0.9, 2), (True, 0.95, 5), (True, (0.95, 0.99), 4)],
)
def test_the_cores_agree_where_projections_join_fields_whose_metrics_adapt(
    diag_only, lam, n_inputs
):
    """With lambda held fixed the metrics keep adapting (n_data (1 - lambda) stays above
    0.1) while new projections join: the metric update then runs with projections too young
    to count (their n_data (1 - lambda) <= 0.1, or n_data <= 2n). At lambda = 0.9 it runs
    from a field's second update on, before its first two projections count (n_data <= 2n).
    With lambda moving from 0.95 to 0.99 a new projection's lambda lags its elders'.
    Both cores, one state."""
    initial, final = lam if isinstance(lam, tuple) else (lam, lam)
    rng = np.random.default_rng(3)
    low, high = -np.ones(n_inputs), np.ones(n_inputs)
    x, y = correlated_stream(rng, low, high, 1, 300)
    models = [
        LWPR(
            low=low, high=high, n_outputs=1, init_D=10.0, init_lambda=initial,
            final_lambda=final, tau_lambda=0.99, diag_only=diag_only, core=core,
        )
        for core in ("compiled", "numpy")
    ]  # fmt: skip
    for xi, yi in zip(x, y, strict=True):
        for model in models:
            model.learn_one(xi, yi)
    compiled, reference = models
    assert compiled._n_rfs == reference._n_rfs and min(compiled._n_rfs) >= 3
    assert max(np.max(scal[:, NREG]) for scal in compiled._scal) >= 2
    for a, b in zip(state(compiled), state(reference), strict=True):
        assert close(a, b)
    for probe in rng.uniform(-1.2, 1.2, (20, n_inputs)):  # a blend of up to 150 fields
        assert close(compiled.predict_one(probe), reference.predict_one(probe), 1e-9)


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("init_D", 0.0, r"init_D must be a finite number > 0, got 0.0"),
        ("init_D", (1.0, 2.0, 3.0), r"init_D must be one number or 2, got \(1.0, 2.0, 3.0\)"),
        ("init_D", (1.0, np.nan), r"init_D must be a finite number > 0, got nan"),
        ("init_D", np.inf, r"init_D must be a finite number > 0, got inf"),
        ("init_D", True, r"init_D must be a finite number > 0, got True"),
        ("init_alpha", -1.0, r"init_alpha must be a finite number > 0, got -1.0"),
        ("init_alpha", np.inf, r"init_alpha must be a finite number > 0, got inf"),
        ("w_gen", 1.5, r"w_gen must be a finite number in \(0, 1\), got 1.5"),
        ("w_gen", 0.0, r"w_gen must be a finite number in \(0, 1\), got 0.0"),
        ("w_prune", 0.0, r"w_prune must be a finite number in \(0, 1\], got 0.0"),
        ("w_prune", 1.01, r"w_prune must be a finite number in \(0, 1\], got 1.01"),
        ("penalty", -1e-3, r"penalty must be a finite number >= 0, got -0.001"),
        ("penalty", np.nan, r"penalty must be a finite number >= 0, got nan"),
        ("init_lambda", 1.0, r"init_lambda must be a finite number in \(0, 1\), got 1.0"),
        ("final_lambda", 0.0, r"final_lambda must be a finite number in \(0, 1\), got 0.0"),
        ("tau_lambda", 1.0, r"tau_lambda must be a finite number in \[0, 1\), got 1.0"),
        ("tau_lambda", -0.1, r"tau_lambda must be a finite number in \[0, 1\), got -0.1"),
        ("add_threshold", 0.0, r"add_threshold must be a finite number > 0, got 0.0"),
        ("init_S2", 0.0, r"init_S2 must be a finite number > 0, got 0.0"),
        ("update_D", 1, r"update_D must be true or false, got 1"),
        ("n_outputs", 0, r"n_outputs must be an integer >= 1, got 0"),
        ("core", "fast", r"core must be one of 'compiled', 'numpy', got 'fast'"),
    ],
)
def test_bad_hyperparameters_are_rejected(name, value, message):
    arguments = {"low": [0, 0], "high": [1, 1], "n_outputs": 1, name: value}
    with pytest.raises(ValueError, match="^" + message):
        LWPR(**arguments)


def test_the_edges_of_the_ranges_are_accepted():
    model = LWPR(
        low=[0, 0], high=[1, 1], n_outputs=1, init_D=(10.0, 40.0), w_prune=1.0, penalty=0.0,
        tau_lambda=0.0,
    )  # fmt: skip
    model.learn_one([0.5, 0.5], [1.0])
    np.testing.assert_allclose(model._mats[0][0, D_], np.diag([10.0, 40.0]), rtol=1e-15)
    # tau_lambda = 0: lambda jumps to final_lambda at the first update.
    model.learn_one([0.5, 0.5], [1.0])
    assert model._vecs[0][0, LAMBDA, 0] == model.final_lambda


def test_bad_samples_are_rejected_naming_the_argument():
    model = LWPR(low=[0, 0], high=[1, 1], n_outputs=1)
    with pytest.raises(ValueError, match=r"^x must have shape \(2,\)"):
        model.predict_one([0.5])
    with pytest.raises(ValueError, match=r"^x contains NaN"):
        model.learn_one([0.5, np.nan], [1.0])
    with pytest.raises(ValueError, match=r"^y must have shape \(1,\)"):
        model.learn_one([0.5, 0.5], [1.0, 2.0])


def test_stats_count_receptive_fields_over_outputs():
    model = LWPR(low=[-1, -1], high=[1, 1], n_outputs=2)
    assert model.stats()["n_nodes"] == 0
    rng = np.random.default_rng(9)
    for x in rng.uniform(-1, 1, (100, 2)):
        model.learn_one(x, [x[0], x[1] ** 2])
    stats = model.stats()
    assert stats["n_nodes"] == stats["n_receptive_fields"] == sum(model._n_rfs) > 2
    assert stats["n_samples"] == 0 and stats["n_learned"] == 100


def test_pruning_a_field_moves_the_last_one_into_its_row():
    """Fields at 0, 0.6 and 0.15; the one at 0 made narrower; a sample at 0.075 activates
    it and the one at 0.15 above w_prune: the field at 0 (row 0) goes, the last field
    (0.15) takes its row. Then the same once more at 0.675, between 0.6 and a new 0.75."""
    model = LWPR(low=[-1], high=[1], n_outputs=1, init_D=400.0, update_D=False, w_prune=0.25)
    for z in (0.0, 0.6, 0.15):
        model.learn_one([z], [z])
    model._mats[0][0, D_] *= 1.2
    model._mats[0][0, M_] *= np.sqrt(1.2)
    moved = [array[2].copy() for array in (model._mats[0], model._vecs[0], model._scal[0])]
    model.learn_one([0.075], [0.075])
    assert model._n_rfs[0] == 2 and model.n_pruned == 1
    np.testing.assert_allclose(model._vecs[0][:2, C_, 0], [0.15, 0.6], rtol=0, atol=1e-15)
    # Row 0 holds the moved field, updated by the sample at 0.075 (its centre unchanged).
    assert model._vecs[0][0, MEAN_X, 0] != moved[1][MEAN_X, 0]
    np.testing.assert_array_equal(model._mats[0][0, D_], moved[0][D_])
    assert all(np.isfinite(array[:2]).all() for array in state(model))
    model.learn_one([0.75], [0.75])
    model._mats[0][2, D_] *= 1.2
    model._mats[0][2, M_] *= np.sqrt(1.2)
    model.learn_one([0.675], [0.675])
    assert model._n_rfs[0] == 2 and model.n_pruned == 2
    assert model.stats()["n_pruned"] == 2.0


def test_stats_are_the_fields_the_state_and_the_forgetting():
    model = LWPR(low=[-1, -1], high=[1, 1], n_outputs=2, init_lambda=0.99, tau_lambda=0.5)
    # Per output, room for 8 fields: mats 8 x 7 x 2 x 2, vecs 8 x 12 x 2, scal 8 x 4.
    state_bytes = 2 * 8.0 * (8 * 7 * 4 + 8 * 12 * 2 + 8 * 4)
    expected = {
        "n_nodes": 0.0, "n_receptive_fields": 0.0, "n_samples": 0.0,
        "memory_bytes": state_bytes, "n_learned": 0.0, "n_pruned": 0.0, "mean_lambda": 0.99,
    }  # fmt: skip
    assert model.stats() == expected
    model.learn_one([0.0, 0.0], [1.0, 2.0])  # a field per output, not yet updated
    model.learn_one([0.9, 0.9], [1.0, 2.0])  # two more, away from the first
    model.learn_one([0.0, 0.0], [1.0, 2.0])  # updates the first field of each output
    updated = 0.5 * 0.99 + 0.5 * model.final_lambda
    assert model.stats() == {
        **expected, "n_nodes": 4.0, "n_receptive_fields": 4.0, "n_learned": 3.0,
        "mean_lambda": pytest.approx((2 * updated + 2 * 0.99) / 4, rel=1e-15),
    }  # fmt: skip


def test_a_default_model_is_the_one_the_manuals_defaults_make():
    documented = documented_defaults(Path(__file__).parents[2] / "docs" / "learners" / "lwpr.md")
    assert len(documented) == 13
    assert documented == hyperparameter_defaults(LWPR)
    models = [LWPR(low=[-1, -1], high=[1, 1], n_outputs=1, **extra) for extra in ({}, documented)]
    rng = np.random.default_rng(10)
    x = rng.uniform(-1, 1, (300, 2))
    for xi in x:
        for model in models:
            model.learn_one(xi, [np.sin(3 * xi[0]) * xi[1]])
    assert models[0].stats() == models[1].stats()
    for a, b in zip(state(models[0]), state(models[1]), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("core", ["compiled", "numpy"])
def test_the_core_option_chooses_the_kernels_or_their_reference(core, monkeypatch):
    """core="numpy" runs the reference functions, core="compiled" the kernels (their results
    agree to rounding, so only the calls tell them apart)."""
    import learners.lwpr as lwpr_module
    import learners.lwpr_core as lwpr_core

    calls = []
    targets = [(lwpr_core, "update"), (lwpr_core, "predict")]
    targets += [(lwpr_module, "reference_update"), (lwpr_module, "reference_predict")]
    for module, name in targets:
        original = getattr(module, name)

        def spy(*args, _original=original, _name=name):
            calls.append(_name)
            return _original(*args)

        monkeypatch.setattr(module, name, spy)
    model = LWPR(low=[-1], high=[1], n_outputs=1, core=core)
    model.learn_one([0.1], [1.0])
    model.predict_one([0.1])
    prefix = "" if core == "compiled" else "reference_"
    assert calls == [prefix + "update", prefix + "predict"]


def test_a_new_field_starts_as_the_library_starts_one():
    """Centred on the sample, beta0 its output, D = init_D, alpha = init_alpha, two
    projections along the first two axes (U = P = identity rows), SSs2 = init_S2, near-zero
    weight and data counts, lambda = init_lambda, not yet trustworthy."""
    model = LWPR(low=[-1, -1, -1], high=[1, 1, 1], n_outputs=1, init_D=(4.0, 9.0, 16.0))
    model.learn_one([0.2, -0.4, 0.6], [1.5])
    mats, vecs, scal = model._mats[0][0], model._vecs[0][0], model._scal[0][0]
    np.testing.assert_allclose(vecs[C_], [0.2, -0.4, 0.6], rtol=1e-15)
    assert scal[BETA0] == 1.5 and scal[NREG] == 2 and scal[TRUST] == 0
    np.testing.assert_allclose(mats[D_], np.diag([4.0, 9.0, 16.0]), rtol=1e-15)
    np.testing.assert_array_equal(mats[M_], np.diag([2.0, 3.0, 4.0]))
    np.testing.assert_array_equal(mats[ALPHA], np.full((3, 3), model.init_alpha))
    for plane in (U_, P_):
        np.testing.assert_array_equal(mats[plane], np.diag([1.0, 1.0, 0.0]))
    np.testing.assert_array_equal(vecs[SSS2], [model.init_S2] * 2 + [0.0])
    np.testing.assert_array_equal(vecs[SUM_W], [1e-10, 1e-10, 0.0])
    np.testing.assert_array_equal(vecs[N_DATA], [1e-10, 1e-10, 0.0])
    np.testing.assert_array_equal(vecs[LAMBDA], [model.init_lambda] * 2 + [0.0])
    one_input = LWPR(low=[-1], high=[1], n_outputs=1)
    one_input.learn_one([0.0], [1.0])
    assert one_input._scal[0][0, NREG] == 1  # one projection where there is one input


def test_a_field_near_a_trusted_one_copies_its_metric():
    """A sample activating a trustworthy field between w_gen / 10 and w_gen gets a new field
    with that field's metric, learning rates, beta0 and projection count (field 0 here, the
    first row, which is a template like any other)."""
    model = LWPR(low=[-1], high=[1], n_outputs=1, init_D=25.0, update_D=False, w_gen=0.2)
    for _ in range(5):  # trustworthy after more than 2 n samples
        model.learn_one([0.0], [1.0])
    assert model._scal[0][0, TRUST] == 1.0
    model._mats[0][0, M_] = [[10.0]]  # a metric of its own: D = 100, narrower than init_D
    model._mats[0][0, D_] = [[100.0]]
    model._mats[0][0, ALPHA] = [[7.0]]
    model.learn_one([0.25], [3.0])  # w = exp(-0.5 100 0.25^2) = 0.044, in (0.02, 0.2)
    assert model._n_rfs[0] == 2
    new = (model._mats[0][1], model._scal[0][1])
    assert new[0][D_, 0, 0] == 100.0 and new[0][M_, 0, 0] == 10.0 and new[0][ALPHA, 0, 0] == 7.0
    assert new[1][BETA0] == model._scal[0][0, BETA0] != 3.0
    far = LWPR(low=[-1], high=[1], n_outputs=1, init_D=25.0, update_D=False, w_gen=0.2)
    for _ in range(5):
        far.learn_one([0.0], [1.0])
    far._mats[0][0, M_] = [[10.0]]
    far._mats[0][0, D_] = [[100.0]]
    far.learn_one([0.5], [3.0])  # w = exp(-12.5), below w_gen / 10: from init_D
    assert far._mats[0][1, D_, 0, 0] == pytest.approx(25.0) and far._scal[0][1, BETA0] == 3.0


@pytest.mark.parametrize("core", ["compiled", "numpy"])
def test_without_a_trustworthy_active_field_the_prediction_is_0(core):
    model = LWPR(low=[-1, -1], high=[1, 1], n_outputs=1, core=core)
    assert model.predict_one([0.3, 0.3])[0] == 0.0  # no field
    model.learn_one([0.3, 0.3], [5.0])
    assert model.predict_one([0.3, 0.3])[0] == 0.0  # one field, not yet trustworthy
    for _ in range(10):
        model.learn_one([0.3, 0.3], [5.0])
    assert model.predict_one([0.3, 0.3])[0] == pytest.approx(5.0)
    far = LWPR(low=[-1, -1], high=[1, 1], n_outputs=1, core=core, init_D=1e4)
    for _ in range(10):
        far.learn_one([-1.0, -1.0], [5.0])
    assert far.predict_one([1.0, 1.0])[0] == 0.0  # its activation there underflows to 0


def test_the_cores_agree_on_noise_free_linear_data():
    """Noise-free data: the cross-validated errors fall to rounding, where the 1e-10 terms of
    the projection-adding rule decide."""
    rng = np.random.default_rng(4)
    mixing = np.array([[1.0, 0.9, 0.0], [0.0, 0.3, 0.8], [0.0, 0.0, 0.2]]) / 2
    models = [
        LWPR(
            low=-np.ones(3), high=np.ones(3), n_outputs=1, init_D=1e-5, update_D=False,
            init_lambda=0.99, final_lambda=0.99, core=core,
        )
        for core in ("compiled", "numpy")
    ]  # fmt: skip
    for x in rng.uniform(-1, 1, (600, 3)) @ mixing:
        for model in models:
            model.learn_one(x, [0.3 + np.array([1.5, -0.7, 2.0]) @ x])
    for a, b in zip(state(models[0]), state(models[1]), strict=True):
        assert close(a, b)


def reach_like_stream(count: int, seed: int = 11) -> tuple[np.ndarray, np.ndarray]:
    """5 inputs uniform in a box of mixed units, 3 outputs."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(-1, 1, (count, 5))
    low, high = np.array([-1.5, 0.0, 0.0, 0.0, 50.0]), np.array([1.5, 2.5, 128.0, 128.0, 3000.0])
    x = low + (z + 1) / 2 * (high - low)
    y = np.stack([np.sin(2 * z[:, 0] + z[:, 2]), np.cos(2 * z[:, 1]) * z[:, 3], z[:, 4]], 1)
    return x, y


BOX = (np.array([-1.5, 0.0, 0.0, 0.0, 50.0]), np.array([1.5, 2.5, 128.0, 128.0, 3000.0]))


def test_the_compiled_core_learns_the_same_from_any_form_of_a_sample():
    """Lists, integer and float32 arrays, strided views and read-only arrays go through the
    same validation as before (they are copied to float64); contiguous float64 vectors go to
    the core as they are. Every form learns and predicts the same."""
    x, y = reach_like_stream(120)
    x = np.round(x)  # exact in every dtype below
    y32 = y.astype(np.float32)
    y = y32.astype(np.float64)
    wide = np.zeros((120, 10))
    wide[:, ::2] = x
    frozen = x.copy()
    frozen.flags.writeable = False
    forms = {
        "float64 rows": (lambda i: x[i], lambda i: y[i]),
        "lists": (lambda i: x[i].tolist(), lambda i: y[i].tolist()),
        "int64": (lambda i: x[i].astype(np.int64), lambda i: y[i]),
        "float32 y": (lambda i: x[i], lambda i: y32[i]),
        "strided": (lambda i: wide[i, ::2], lambda i: y[i]),
        "read-only": (lambda i: frozen[i], lambda i: y[i]),
    }
    models = {}
    for name, (x_of, y_of) in forms.items():
        model = LWPR(low=BOX[0], high=BOX[1], n_outputs=3, init_D=5.0, w_gen=0.1)
        for i in range(120):
            model.learn_one(x_of(i), y_of(i))
        models[name] = model
    reference = models["float64 rows"]
    for name, model in models.items():
        assert model._n_rfs == reference._n_rfs, name
        for a, b in zip(state(model), state(reference), strict=True):
            np.testing.assert_array_equal(a, b, err_msg=name)
        x_of = forms[name][0]
        np.testing.assert_array_equal(model.predict_one(x_of(7)), reference.predict_one(x[7]))


@pytest.mark.parametrize("core", ["compiled", "numpy"])
@pytest.mark.parametrize(
    ("x", "y", "message"),
    [
        ([0.1, np.nan, 3.0, 4.0, 100.0], [0.0, 0.0, 0.0], r"^x contains NaN"),
        ([0.1, 1.0, np.inf, 4.0, 100.0], [0.0, 0.0, 0.0], r"^x contains inf"),
        ([0.1, 1.0, 3.0, 4.0, 100.0], [0.0, np.nan, 0.0], r"^y contains NaN"),
        ([0.1, 1.0, 3.0, 4.0, 100.0], [0.0, 0.0, -np.inf], r"^y contains inf"),
        ([0.1, np.nan, 3.0, 4.0, 100.0], [0.0, np.nan], r"^x contains NaN"),
        ([0.1, 1.0, 3.0, 4.0], [0.0, 0.0, 0.0], r"^x must have shape \(5,\)"),
    ],
)
def test_a_bad_sample_is_refused_and_changes_nothing(core, x, y, message):
    """Both cores name the first bad argument (x before y) and leave the model as it was."""
    xs, ys = reach_like_stream(60)
    model = LWPR(low=BOX[0], high=BOX[1], n_outputs=3, init_D=5.0, w_gen=0.1, core=core)
    for xi, yi in zip(xs, ys, strict=True):
        model.learn_one(xi, yi)
    before = pickle.loads(pickle.dumps(model))
    with pytest.raises(ValueError, match=message):
        model.learn_one(np.array(x), np.array(y))
    with pytest.raises(ValueError, match=message):
        model.learn_one(x, y)  # lists take the validating path on the compiled core too
    assert model.n_learned == before.n_learned and model._n_rfs == before._n_rfs
    for a, b in zip(state(model), state(before), strict=True):
        np.testing.assert_array_equal(a, b)
    if message.startswith("^x contains"):
        with pytest.raises(ValueError, match=message):
            model.predict_one(np.array(x))


def test_a_diagonal_metric_stays_exactly_diagonal():
    """The compiled core skips a diagonal metric's off-diagonal entries (in the activation
    and the metric update) because they are exact zeros; learning keeps them so."""
    x, y = reach_like_stream(400)
    for core in ("compiled", "numpy"):
        model = LWPR(low=BOX[0], high=BOX[1], n_outputs=3, init_D=5.0, w_gen=0.1, core=core)
        for xi, yi in zip(x, y, strict=True):
            model.learn_one(xi, yi)
        off_diagonal = ~np.eye(5, dtype=bool)
        for d in range(3):
            mats = model._mats[d][: model._n_rfs[d]]
            assert not np.allclose(mats[:, D_][:, ~off_diagonal], 5.0)  # the metrics moved
            assert np.all(mats[:, M_][:, off_diagonal] == 0.0)
            assert np.all(mats[:, D_][:, off_diagonal] == 0.0)


def test_the_cores_agree_when_every_output_outgrows_its_rows_at_once():
    """Without metric updates every output adds its fields at the same samples, so all of
    them run out of rows in one update (at 8, 16 and 32 fields): the compiled core leaves
    those new fields to the caller, which grows the arrays; both cores give one state and
    one memory figure."""
    x, y = reach_like_stream(400)
    models = [
        LWPR(low=BOX[0], high=BOX[1], n_outputs=3, init_D=5.0, w_gen=0.1, update_D=False, core=core)
        for core in ("compiled", "numpy")
    ]
    for xi, yi in zip(x, y, strict=True):
        for model in models:
            model.learn_one(xi, yi)
    compiled, reference = models
    assert compiled._n_rfs == reference._n_rfs and len(set(compiled._n_rfs)) == 1
    assert compiled._n_rfs[0] > 32 and compiled._mat_state.shape[1] == 64  # grown 3 times
    for a, b in zip(state(compiled), state(reference), strict=True):
        assert close(a, b)
    assert compiled.stats() == pytest.approx(reference.stats(), rel=1e-12)


@pytest.mark.parametrize(
    ("w_gen", "w_prune", "init_d"),
    [
        (0.005, 1.0, 5.0), (1e-4, 1.0, 5.0), (0.5, 1.0, 5.0), (0.2, 1e-6, 50.0),
        (0.2, 0.0005, 5.0), (0.2, 0.02, 5.0), (0.01, 0.3, 5.0),
    ],
)  # fmt: skip
def test_the_cores_agree_whatever_threshold_decides_which_fields_count(w_gen, w_prune, init_d):
    """The compiled core passes over fields whose activation is below the smallest of the
    update cutoff (0.001), w_gen / 10 and w_prune; with each of them the smallest, and with
    pruning below the cutoff, the cores keep one state."""
    x, y = reach_like_stream(300, seed=12)
    models = [
        LWPR(low=BOX[0], high=BOX[1], n_outputs=3, init_D=init_d, w_gen=w_gen, w_prune=w_prune,
             init_lambda=0.99, tau_lambda=0.99, core=core)
        for core in ("compiled", "numpy")
    ]  # fmt: skip
    for xi, yi in zip(x, y, strict=True):
        for model in models:
            model.learn_one(xi, yi)
    compiled, reference = models
    assert compiled._n_rfs == reference._n_rfs and compiled.n_pruned == reference.n_pruned
    if w_prune <= 0.02:
        assert compiled.n_pruned > 0
    for a, b in zip(state(compiled), state(reference), strict=True):
        assert close(a, b)
    for probe in x[:20]:
        assert close(compiled.predict_one(probe), reference.predict_one(probe))


BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def test_the_speed_benchmark_runs_and_keeps_its_page_without_the_c_library(tmp_path, monkeypatch):
    """benchmarks/bench_lwpr_speed.py, tiny: a row per setting with our rates; without the
    authors' library the page (which holds the last comparison with it) is not written."""
    monkeypatch.delenv("LWPR_C_LIBRARY", raising=False)
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import bench_lwpr_speed

    page = tmp_path / "lwpr-speed.md"
    arguments = ["--warm-up", "30", "--samples", "20", "--repeats", "1", "--markdown", str(page)]
    rows = bench_lwpr_speed.main(arguments)
    assert [row["name"] for row in rows] == [name for name, _ in bench_lwpr_speed.SETTINGS]
    for row in rows:
        assert row["ours"]["learn"][0] > 0 and row["ours"]["predict"][0] > 0
        assert 0 < row["fields"] <= row["end_fields"]
    assert not page.exists()


@pytest.mark.skipif(
    not os.environ.get("LWPR_C_LIBRARY"), reason="the authors' C library is not at hand"
)
def test_the_speed_benchmark_agrees_with_the_c_library(tmp_path, monkeypatch):
    """With the library (LWPR_C_LIBRARY names a build of it) both learners grow the same
    fields and predict the same to rounding, and the page is written."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import bench_lwpr_speed

    page = tmp_path / "lwpr-speed.md"
    arguments = ["--warm-up", "200", "--samples", "50", "--repeats", "1", "--markdown", str(page)]
    for row in bench_lwpr_speed.main(arguments):
        assert row["difference"] < 1e-12, row["name"]
        assert row["end_fields"] == row["end_fields_theirs"]
    assert page.read_text().startswith("# LWPR against the authors' C library")


# --- defaults derived from the input count, and the warnings --------------------------------


def ridge_stream(n: int, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Inputs uniform in [0, 1]^n, y = sin(1.5 s1) + 0.5 cos(1.5 s2) on two random unit
    directions (the ``ridge`` streams of benchmarks/measure_peer_defaults.py)."""
    rng = np.random.default_rng(seed)
    directions = rng.standard_normal((2, n))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    x = rng.uniform(size=(count, n))
    s = (x - 0.5) @ directions.T * 2.0 * np.sqrt(3.0)
    return x, (np.sin(1.5 * s[:, 0]) + 0.5 * np.cos(1.5 * s[:, 1]))[:, None]


def prequential(model: LWPR, x: np.ndarray, y: np.ndarray) -> tuple[float, list[str]]:
    """(prequential MAE / that of the running mean, the warnings the stream raised)."""
    error = baseline = mean = 0.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
            error += abs(model.predict_one(xi)[0] - yi[0])
            baseline += abs(mean - yi[0])
            model.learn_one(xi, yi)
            mean += (yi[0] - mean) / (i + 1)
    return error / baseline, [str(w.message) for w in caught]


def test_the_default_metric_is_the_librarys_example_up_to_5_inputs_then_wider():
    for n in (1, 2, 5):
        assert default_metric(n) == (50.0, 50.0, 1e-6)
        model = LWPR(low=np.zeros(n), high=np.ones(n), n_outputs=1)
        assert (model.init_D, model.init_alpha, model.penalty) == (50.0, 50.0, 1e-6)
    metrics = [default_metric(n) for n in range(5, 21)]
    widths = [init_d for init_d, _, _ in metrics]
    assert np.all(np.diff(widths) < 0)
    for init_d, init_alpha, penalty in metrics:
        # the metric's step relative to M (alpha / D) and the penalty's weight (penalty D^2)
        # stay the example's
        assert init_alpha / init_d == pytest.approx(1.0, rel=1e-12)
        assert penalty * init_d**2 == pytest.approx(1e-6 * 50.0**2, rel=1e-12)
    model = LWPR(low=np.zeros(10), high=np.ones(10), n_outputs=1)
    assert model.init_D == default_metric(10)[0] == pytest.approx(50 * 0.5**4.5)
    np.testing.assert_array_equal(model._init_m, np.sqrt(model.init_D) * np.eye(10))
    assert model._params[0] == model.penalty / 10  # PENALTY, divided by the input count


def test_explicit_settings_mean_what_they_meant_whatever_the_input_count():
    model = LWPR(
        low=np.zeros(10), high=np.ones(10), n_outputs=1, init_D=50.0, init_alpha=50.0,
        penalty=1e-6,
    )  # fmt: skip
    assert (model.init_D, model.init_alpha, model.penalty) == (50.0, 50.0, 1e-6)
    x, y = ridge_stream(10, 400)
    spelt_out = LWPR(low=np.zeros(10), high=np.ones(10), n_outputs=1, init_D=(50.0,) * 10)
    for xi, yi in zip(x, y, strict=True):
        model.learn_one(xi, yi)
        spelt_out.learn_one(xi, yi)
    assert model._n_rfs == [400]  # the example's width in 10 inputs: a field per sample
    assert spelt_out._n_rfs == [400] and spelt_out.init_alpha == default_metric(10)[1]
    with pytest.raises(ValueError, match="init_D"):
        LWPR(low=[0.0], high=[1.0], n_outputs=1, init_D="wide")


@pytest.mark.parametrize("n_inputs", [10, 20])
def test_the_defaults_learn_where_the_examples_width_never_predicts(n_inputs):
    """10 and 20 inputs filling the box: with the defaults the prequential MAE is well below
    the running mean's and the fields few; with the library example's width (HEAD's
    default) every sample gets a field of its own and every prediction is 0, and the model
    says so."""
    x, y = ridge_stream(n_inputs, 3000, seed=n_inputs)
    box = {"low": np.zeros(n_inputs), "high": np.ones(n_inputs), "n_outputs": 1}
    default = LWPR(**box)
    ratio, said = prequential(default, x, y)
    assert ratio < 0.8, ratio
    assert default.stats()["n_receptive_fields"] < len(x) / 3
    assert said == []
    example = LWPR(**box, init_D=50.0, init_alpha=50.0, penalty=1e-6)
    ratio, said = prequential(example, x, y)
    assert ratio > 0.95 and example._n_rfs == [3000]
    assert all(example.predict_one(xi)[0] == 0.0 for xi in x[:50])
    assert len(said) == 1 and "no receptive field of output 0" in said[0], said
    assert f"a smaller init_D (e.g. {default_metric(n_inputs)[0]:.3g})" in said[0]


def test_fields_grown_for_most_samples_are_said_once_and_a_concentrated_stream_is_not():
    """5 inputs filling the box with the defaults: a field for 93 % of the first 1,024
    samples, said once (by 4,096 samples) naming a smaller init_D; the same function with
    the inputs concentrated as on the reach task (a third of the box per input) says
    nothing."""
    x, y = ridge_stream(5, 4096, seed=5)
    box = {"low": np.zeros(5), "high": np.ones(5), "n_outputs": 1}
    ratio, said = prequential(LWPR(**box), x, y)
    assert ratio < 0.7
    assert len(said) == 1 and "receptive fields after 1024 samples" in said[0], said
    assert "a smaller init_D (e.g. 12.5; the default for 5 inputs is 50)" in said[0]
    concentrated = np.clip(0.5 + 0.17 * np.random.default_rng(1).standard_normal(x.shape), 0, 1)
    model = LWPR(**box)
    _, said = prequential(model, concentrated, y)
    assert said == [] and 0 < model._n_rfs[0] < 2048


def test_a_pickled_model_does_not_repeat_what_it_said():
    x, y = ridge_stream(10, 1100, seed=3)
    model = LWPR(low=np.zeros(10), high=np.ones(10), n_outputs=1, init_D=50.0)
    _, said = prequential(model, x, y)
    assert len(said) == 1
    _, said = prequential(pickle.loads(pickle.dumps(model)), *ridge_stream(10, 3000, seed=4))
    assert said == []
