"""River's multi-target regressors: one model for all outputs, from a suite to a run."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.cell import cells_of, run_cell

river = pytest.importorskip("river")

from learners.river_adapter import RiverRegressor  # noqa: E402
from scenarios.suite import load_suite_text  # noqa: E402

SUITE = """
name: multi-target
seed: 1
seeds: 1
trials: 6
babbling_samples: 40
camera: fast
learners:
  - {label: isoup, name: "learners.river_adapter:RiverRegressor",
     hyperparameters: {model: "river.tree:ISOUPTreeRegressor", model_params: {grace_period: 20}}}
scenarios:
  - name: gain
    perturbations:
      - perturbation: {kind: actuator_gain, theta2: 0.8}
        schedule: {kind: step, at: 3}
"""


def test_a_suite_with_a_multi_target_river_model_runs_babbling_and_trials():
    suite = load_suite_text(SUITE)  # constructs the learner once, as validation does
    (cell,) = cells_of(suite, snapshots=False)
    result, _ = run_cell(cell)
    assert result.babbling_samples >= 40
    assert len(result.trials) == 6
    assert all(trial.failure is None for trial in result.trials)
    assert all(trial.errors for trial in result.trials)  # every trial made its moves


def test_one_multi_target_model_learns_all_outputs():
    low, high = np.zeros(2), np.ones(2)
    learner = RiverRegressor(
        low=low, high=high, n_outputs=3, seed=3, model="river.tree:ISOUPTreeRegressor"
    )
    assert learner.multi_target
    np.testing.assert_array_equal(learner.predict_one(np.array([0.5, 0.5])), np.zeros(3))
    rng = np.random.default_rng(0)
    for x in rng.uniform(0, 1, (300, 2)):
        learner.learn_one(x, np.array([x[0], 2.0 * x[0] - x[1], 5.0]))
    assert len(learner._models) == 1
    predicted = learner.predict_one(np.array([0.8, 0.2]))
    np.testing.assert_allclose(predicted, [0.8, 1.4, 5.0], atol=0.15)
    assert learner.stats()["n_learned"] == 300.0


def test_a_multi_target_instance_and_pipeline_are_used_once_for_all_outputs():
    from river import compose, preprocessing, tree

    low, high = np.zeros(2), np.ones(2)
    for model in (
        tree.ISOUPTreeRegressor(grace_period=20),
        compose.Pipeline(preprocessing.StandardScaler(), tree.ISOUPTreeRegressor()),
    ):
        learner = RiverRegressor(low=low, high=high, n_outputs=2, model=model)
        assert learner.multi_target
        learner.learn_one(np.array([0.2, 0.3]), np.array([1.0, -1.0]))
        assert len(learner._models) == 1
        assert learner.predict_one(np.array([0.2, 0.3])).shape == (2,)
    single = RiverRegressor(
        low=low, high=high, n_outputs=2, model="river.linear_model:LinearRegression"
    )
    assert not single.multi_target
