"""The project's learners as River estimators: River's own check_estimator on every one, and
River's conventions where the checks do not reach (defaults before learning, missing and
unknown features, the targets' names, bad input).

The learners are taken from the registry at collection time (River's own models, river-*,
are skipped: they are River estimators already), so a newly registered learner is checked
here with no other change.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

river = pytest.importorskip("river")
pytest.importorskip("sklearn")  # check_estimator loads its multi-target data from scikit-learn

from river import (  # noqa: E402
    checks,
    compose,
    datasets,
    dummy,
    evaluate,
    metrics,
    preprocessing,
    stream,
)
from river import stats as river_stats  # noqa: E402

import learners  # noqa: E402
from learners.kohonen import KohonenNet  # noqa: E402
from learners.registry import hyperparameter_defaults  # noqa: E402
from learners.river_api import (  # noqa: E402
    OUTSIDE_BLOCK,
    LearnerMultiTargetRegressor,
    LearnerRegressor,
    box_from_samples,
)

#: Cheaper hyperparameters for learners whose defaults make River's ~15 passes over its
#: streams slow (the checks test the wrapper's conventions, not accuracy).
CHEAP = {"ssgpr": {"n_features": 40, "init_samples": 100}}


#: Learners whose River checks take several seconds (their own per-sample cost): slow, since
#: the wrapper's code is the same for every learner and the cheaper ones cover it.
SLOW = {"nested-ff"}


def project_learners() -> list[str]:
    return sorted(name for name in learners.registered() if not name.startswith("river-"))


def check_cases() -> list:
    return [
        pytest.param(name, marks=[pytest.mark.slow] if name in SLOW else [])
        for name in project_learners()
    ]


def box(rows: list[dict], names: list[str]) -> tuple[dict, dict]:
    """The range of each feature over ``rows`` (absent values count as 0), padded by 5 %."""
    data = np.array([[float(x.get(n) or 0.0) for n in names] for x in rows])
    low, high = data.min(axis=0), data.max(axis=0)
    pad = 0.05 * (high - low) + 0.5 * (high == low)
    pairs = zip(names, (low - pad).tolist(), (high + pad).tolist(), strict=True)
    lows, highs = {}, {}
    for name, lo, hi in pairs:
        lows[name], highs[name] = lo, hi
    return lows, highs


def regression_setup() -> tuple[list, dict, dict]:
    """check_estimator's single-target stream (TrumpApproval, up to its 2,000-sample run)."""
    rows = [x for x, _ in datasets.TrumpApproval().take(2000)]
    names = list(rows[0])
    return (names, *box(rows, names))


def multi_target_setup() -> tuple[list, dict, dict]:
    """Features for check_estimator's two multi-target streams, run on one model: Linnerud's
    three and SolarFlare's numeric ones (its one-hot columns are left unknown, so ignored)."""
    from sklearn import datasets as sk_datasets

    linnerud = [x for x, _ in stream.iter_sklearn_dataset(sk_datasets.load_linnerud())]
    first = next(iter(datasets.SolarFlare()))[0]
    numeric = [k for k, v in first.items() if not isinstance(v, str)]
    one_hot = (compose.SelectType(str) | preprocessing.OneHotEncoder()) + compose.SelectType(int)
    solar = [one_hot.transform_one(x) for x, _ in datasets.SolarFlare().take(2000)]
    names = list(linnerud[0]) + numeric
    return (names, *box(linnerud + solar, names))


#: River's checks also feed datasets other than the one the features name: the misspelt-name
#: warning is expected there.
OTHER_DATASETS = pytest.mark.filterwarnings("ignore:features .* are missing:UserWarning")
#: The same for a box fixed by a warm-up of a few samples of one of its datasets.
OUTSIDE = pytest.mark.filterwarnings("ignore:.* lie outside the box:UserWarning")


@OTHER_DATASETS
@pytest.mark.parametrize("name", check_cases())
def test_river_check_estimator_passes_on_the_single_target_wrapper(name):
    features, low, high = regression_setup()
    model = LearnerRegressor(name, features, low, high, seed=3, hyperparameters=CHEAP.get(name))
    checks.check_estimator(model)


@OTHER_DATASETS
@pytest.mark.parametrize("name", check_cases())
def test_river_check_estimator_passes_on_the_multi_target_wrapper(name):
    features, low, high = multi_target_setup()
    model = LearnerMultiTargetRegressor(
        name, features, low, high, seed=3, hyperparameters=CHEAP.get(name)
    )
    checks.check_estimator(model)


@OTHER_DATASETS
@OUTSIDE
@pytest.mark.parametrize("name", ["kohonen", "nested"])
@pytest.mark.parametrize("cls", [LearnerRegressor, LearnerMultiTargetRegressor])
def test_river_check_estimator_passes_on_the_wrappers_without_a_box(cls, name):
    """A warm-up of 10 samples, so the learner is built within every check stream (the
    shortest, Linnerud, has 20) and the checks reach it, not only the warm-up's mean."""
    features = (regression_setup if cls is LearnerRegressor else multi_target_setup)()[0]
    checks.check_estimator(cls(name, features, seed=3, warm_up=10))


def test_the_registry_learners_are_all_covered():
    """Not vacuous: the built-in learners are among the checked ones, River's are not."""
    names = project_learners()
    assert {"nested", "kohonen", "mlp", "ssgpr"} <= set(names)
    assert not any(name.startswith("river-") for name in names)


def linear_stream(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for a, b in rng.uniform(0, 1, (n, 2)):
        yield {"a": float(a), "b": float(b)}, {"sum": a + b, "diff": a - b}


def test_predictions_before_learning_are_rivers_defaults():
    regressor = LearnerRegressor("nested", ["a", "b"], [0, 0], [1, 1])
    assert regressor.predict_one({"a": 0.3, "b": 0.2}) == 0.0
    multi = LearnerMultiTargetRegressor("nested", ["a", "b"], [0, 0], [1, 1])
    assert multi.predict_one({"a": 0.3}) == {}
    named = LearnerMultiTargetRegressor("nested", ["a", "b"], [0, 0], [1, 1], targets=["u", "v"])
    assert named.predict_one({"a": 0.3}) == {"u": 0.0, "v": 0.0}


def test_the_wrapper_is_the_learner_on_vectors_in_feature_order():
    """Feature order comes from ``features``, not from the dicts; outputs keep the targets'
    order; predictions equal the learner's own on the same vectors, bit for bit."""
    features = ["b", "a"]  # the learner's input is (b, a)
    wrapped = LearnerMultiTargetRegressor("kohonen", features, {"a": 0, "b": -1}, [1, 1], seed=2)
    direct = learners.make_learner("kohonen", low=[-1, 0], high=[1, 1], n_outputs=2, seed=2)
    for x, y in linear_stream(200):
        expected = direct.predict_one(np.array([x["b"], x["a"]]))
        if wrapped.n_learned:
            predicted = wrapped.predict_one(x)
            assert list(predicted) == ["sum", "diff"]
            np.testing.assert_array_equal(list(predicted.values()), expected)
        wrapped.learn_one(x, y)
        direct.learn_one(np.array([x["b"], x["a"]]), np.array([y["sum"], y["diff"]]))
    assert wrapped.stats() == direct.stats()


def test_missing_features_take_the_box_centre_and_unknown_ones_are_ignored():
    model = LearnerRegressor("kohonen", ["a", "b"], [0, 0], [2, 4])
    for x, y in linear_stream(300):
        model.learn_one(x, y["sum"])
    centre = model.predict_one({"a": 1.0, "b": 2.0})
    assert model.predict_one({}) == centre
    assert model.predict_one({"a": None, "b": None, "c": 7.0}) == centre  # None: no warning
    with pytest.warns(UserWarning, match=r"features \['b'\] are missing .* \['zzz'\] are given"):
        assert model.predict_one({"a": 0.5, "zzz": 1e9}) == model.predict_one({"a": 0.5, "b": 2})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once per estimator
        model.predict_one({"a": 0.5, "bb": 2.0})


def test_feature_values_and_targets_must_be_numbers_not_strings():
    model = LearnerRegressor("kohonen", ["a", "b"], [0, 0], [2, 4])
    with pytest.raises(ValueError, match=r"^feature 'a' is not a number: '1'$"):
        model.learn_one({"a": "1", "b": 1.0}, 1.0)
    with pytest.raises(ValueError, match=r"^y must be a finite number, got '1'$"):
        model.learn_one({"a": 1.0, "b": 1.0}, "1")
    model.learn_one({"a": True, "b": np.float32(1.5)}, np.int64(2))  # numbers, numpy ones too
    multi = LearnerMultiTargetRegressor("kohonen", ["a", "b"], [0, 0], [2, 4])
    with pytest.raises(ValueError, match=r"^every target must be a finite number"):
        multi.learn_one({"a": 1.0, "b": 1.0}, {"s": "2"})


def test_a_learner_class_and_an_import_path_are_accepted_and_nothing_is_registered():
    before = set(learners.registered())
    from learners.kohonen import KohonenNet

    by_class = LearnerRegressor(KohonenNet, ["a", "b"], [0, 0], [1, 1])
    by_path = LearnerRegressor("learners.kohonen:KohonenNet", ["a", "b"], [0, 0], [1, 1])
    by_name = LearnerRegressor("kohonen", ["a", "b"], [0, 0], [1, 1])
    for x, y in linear_stream(50):
        for model in (by_class, by_path, by_name):
            model.learn_one(x, y["sum"])
    probe = {"a": 0.2, "b": 0.9}
    assert by_class.predict_one(probe) == by_path.predict_one(probe) == by_name.predict_one(probe)
    assert set(learners.registered()) == before


def test_hyperparameters_reach_the_learner_and_clone_keeps_them():
    model = LearnerRegressor(
        "ssgpr", ["a", "b"], [0, 0], [1, 1], hyperparameters={"n_features": 7, "init_samples": 0}
    )
    clone = model.clone()
    for x, y in linear_stream(5):
        clone.learn_one(x, y["sum"])
    assert clone.stats()["n_nodes"] == 7.0
    assert model.stats() == {}  # the original stays untrained


@pytest.mark.parametrize(
    ("arguments", "error"),
    [
        ({"learner": "no-such-learner"}, ValueError),
        ({"learner": object()}, TypeError),
        ({"features": "ab"}, TypeError),
        ({"features": ["a", "a"]}, ValueError),
        ({"low": {"a": 0}}, ValueError),
        ({"low": [0, 0, 0]}, ValueError),
        ({"high": [0, 1]}, ValueError),
        ({"hyperparameters": {"no_such_knob": 1}}, ValueError),
    ],
)
def test_bad_construction_is_rejected_naming_the_problem(arguments, error):
    given = {"learner": "kohonen", "features": ["a", "b"], "low": [0, 0], "high": [1, 1]}
    with pytest.raises(error):
        LearnerRegressor(**{**given, **arguments})


def test_bad_samples_are_rejected():
    model = LearnerMultiTargetRegressor("kohonen", ["a"], [0], [1], targets=["u"])
    with pytest.raises(ValueError, match="'a'"):
        model.learn_one({"a": "text"}, {"u": 1.0})
    with pytest.raises(ValueError, match="'a'"):
        model.predict_one({"a": float("nan")})
    for wrong in ({"v": 1.0}, {"u": 1.0, "v": 2.0}, {}):
        with pytest.raises(ValueError, match="targets"):
            model.learn_one({"a": 0.5}, wrong)
    with pytest.raises(ValueError, match="finite number"):
        model.learn_one({"a": 0.5}, {"u": None})
    model.learn_one({"a": 0.5}, {"u": 1.0})
    assert model.n_learned == 1
    single = LearnerRegressor("kohonen", ["a"], [0], [1])
    for bad in (None, "x", float("inf")):
        with pytest.raises(ValueError, match="finite number"):
            single.learn_one({"a": 0.5}, bad)
    assert single.stats() == {}  # nothing was learned


ROOT = Path(__file__).resolve().parents[2]


def test_the_friedman_example_prints_bench_friedmans_numbers(monkeypatch):
    """examples/river_friedman.py (progressive_val_score on River's stream) and
    benchmarks/bench_friedman.py (its own loop on the same stream as arrays) agree on one
    short stream, to rounding: River's MAE is a running mean, the benchmark's a sum / n."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    import bench_friedman
    import river_friedman

    example = river_friedman.scores("lea", 1500, seed=43)
    bench = bench_friedman.stream_scores("lea", 1500, 43, columns=("nested", "HATR"))
    assert list(example) == list(bench) == ["nested", "HATR"]
    for name in example:
        assert example[name] == pytest.approx(bench[name], rel=1e-12, abs=0), name
    assert example["nested"] != example["HATR"]  # two different models were scored


class Recorder:
    """A learner that records what the wrapper hands it and predicts a known function of
    its input: output d is d + the sum of the inputs. Takes any keyword (``**options``)."""

    def __init__(self, *, low, high, n_outputs, seed, **options):
        self.low, self.high, self.n_outputs, self.seed = low, high, n_outputs, seed
        self.options = options
        self.seen = []

    def learn_one(self, x, y):
        self.seen.append((x.copy(), y.copy()))

    def predict_one(self, x):
        return np.arange(self.n_outputs) + x.sum()

    def stats(self):
        return {"n_learned": float(len(self.seen))}


class NoKnobs(Recorder):
    """A learner with no hyperparameters at all."""

    def __init__(self, *, low, high, n_outputs, seed):
        super().__init__(low=low, high=high, n_outputs=n_outputs, seed=seed)


class NoMethods:
    """A class that is not a learner: it has none of the contract's methods."""


def test_the_learner_gets_the_box_the_seed_the_hyperparameters_and_the_vectors():
    low, high = {"b": -1.0, "a": 0.0}, {"a": 4.0, "b": 1.0}  # by name, in any order
    model = LearnerMultiTargetRegressor(
        Recorder, ["a", "b"], low, high, seed=9, hyperparameters={"knob": 3}
    )
    assert model.stats() == {}
    model.learn_one({"a": 1, "b": None, "c": "ignored"}, {"v": 2, "u": -1.5})
    learner = model._learner
    np.testing.assert_array_equal(learner.low, [0.0, -1.0])
    np.testing.assert_array_equal(learner.high, [4.0, 1.0])
    assert (learner.n_outputs, learner.seed, learner.options) == (2, 9, {"knob": 3})
    ((x, y),) = learner.seen
    np.testing.assert_array_equal(x, [1.0, 0.0])  # b missing: its centre
    np.testing.assert_array_equal(y, [2.0, -1.5])  # targets in the first y's order
    assert model.predict_one({"a": 3.0, "b": 0.5}) == {"v": 3.5, "u": 4.5}
    assert model.predict_one({"b": 0.5}) == {"v": 2.5, "u": 3.5}  # a missing: its centre, 2
    assert model.stats() == {"n_learned": 1.0} and model.n_learned == 1
    model.learn_one({"a": 2.0}, {"u": 1.0, "v": 0.0})  # later y: its keys in any order
    np.testing.assert_array_equal(learner.seen[1][1], [0.0, 1.0])
    assert model.n_learned == 2 and model._learner is learner  # built once
    single = LearnerRegressor(Recorder, np.array(["a", "b"]), np.zeros(2), (1, 1), seed=4)
    single.learn_one({"a": 0.25, "b": 0.5}, 7)
    assert (single._learner.n_outputs, single._learner.seed) == (1, 4)
    np.testing.assert_array_equal(single._learner.seen[0][1], [7.0])
    assert single.predict_one({"a": 1.0, "b": 2.0}) == 3.0 and single.n_learned == 1
    single.learn_one({"a": 0.25, "b": 0.5}, 8)
    assert single.n_learned == 2 and len(single._learner.seen) == 2


@pytest.mark.parametrize("cls", [LearnerRegressor, LearnerMultiTargetRegressor])
def test_the_default_seed_is_0(cls):
    model = cls(Recorder, ["a"], [0], [1])
    model.learn_one({"a": 0.5}, 1.0 if cls is LearnerRegressor else {"u": 1.0})
    assert model.seed == 0 and model._learner.seed == 0


def test_clone_keeps_every_parameter():
    model = LearnerMultiTargetRegressor(
        Recorder, ("a", "b"), [0, 0], [1, 2], targets=("u",), seed=5, hyperparameters={"k": 1}
    )
    clone = model.clone()
    clone.learn_one({"a": 0.5}, {"u": 1.0})
    learner = clone._learner
    assert (learner.seed, learner.options, clone.targets) == (5, {"k": 1}, ("u",))
    np.testing.assert_array_equal(learner.seen[0][0], [0.5, 1.0])
    np.testing.assert_array_equal(learner.high, [1.0, 2.0])


def test_a_learner_taking_any_keyword_accepts_any_hyperparameter():
    model = LearnerRegressor(Recorder, ["a"], [0], [1], hyperparameters={"anything": 1})
    model.learn_one({"a": 0.5}, 1.0)
    assert model._learner.options == {"anything": 1}


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        (
            {"learner": NoMethods},
            ValueError,
            r"<class '.*NoMethods'> is not a learner class: missing predict_one, learn_one, "
            r"stats; constructor does not accept low, high, n_outputs, seed$",
        ),
        (
            {"learner": object()},
            TypeError,
            r"learner must be a registered name, an import path or a learner class, got <object"
            r".*> \(the wrapper builds the learner itself, with the box and the number of "
            r"targets\)$",
        ),
        ({"hyperparameters": [("k", 1)]}, TypeError, "hyperparameters must be a mapping or None"),
        (
            {"hyperparameters": {"zz": 1, "aa": 2}},
            ValueError,
            "learner KohonenNet has no hyperparameter aa, zz; it takes: "
            + re.escape(", ".join(hyperparameter_defaults(KohonenNet)))
            + "$",
        ),
        (
            {"learner": NoKnobs, "hyperparameters": {"k": 1}},
            ValueError,
            "learner NoKnobs has no hyperparameter k; it takes: none$",
        ),
        ({"features": "ab"}, TypeError, "features must be a sequence of names, got 'ab'"),
        ({"features": b"ab"}, TypeError, "features must be a sequence of names"),
        ({"features": {"a", "b"}}, TypeError, "features must be a sequence of names"),
        ({"features": []}, ValueError, r"features must be non-empty and unique, got \(\)"),
        ({"features": ["a", "a"]}, ValueError, "features must be non-empty and unique"),
        (
            {"low": {"a": 0, "c": 1}},
            ValueError,
            r"low must give every feature once: missing \['b'\], extra \['c'\]",
        ),
        ({"high": 1.0}, TypeError, "high must be a mapping by feature name or a sequence"),
        ({"low": [0, 0, 0]}, ValueError, "low has 3 values for 2 features"),
    ],
)
def test_bad_construction_names_the_problem(arguments, error, message):
    given = {"learner": "kohonen", "features": ["a", "b"], "low": [0, 0], "high": [1, 1]}
    with pytest.raises(error, match=r"^" + message):
        LearnerRegressor(**{**given, **arguments})


@pytest.mark.parametrize("targets", ["uv", [], ["u", "u"]])
def test_bad_target_names_are_rejected(targets):
    with pytest.raises(ValueError, match=r"^targets must be a non-empty sequence of unique names"):
        LearnerMultiTargetRegressor("kohonen", ["a"], [0], [1], targets=targets)


def test_bad_samples_name_the_problem():
    model = LearnerMultiTargetRegressor(Recorder, ["a"], [0], [1])
    with pytest.raises(TypeError, match=r"^x must be a dict of features, got list"):
        model.predict_one([0.5])
    with pytest.raises(ValueError, match=r"^feature 'a' is not a number: 'text'"):
        model.learn_one({"a": "text"}, {"u": 1.0})
    with pytest.raises(ValueError, match=r"^feature 'a' is inf; give None for a missing value"):
        model.learn_one({"a": float("inf")}, {"u": 1.0})
    for wrong in ({}, [1.0], None):
        with pytest.raises(ValueError, match=r"^y must be a non-empty dict of targets"):
            model.learn_one({"a": 0.5}, wrong)
    for wrong in ({"u": "text"}, {"u": float("nan")}):
        with pytest.raises(ValueError, match=r"^every target must be a finite number"):
            model.learn_one({"a": 0.5}, wrong)
    assert model.stats() == {} and model.n_learned == 0 and model.predict_one({}) == {}
    model.learn_one({"a": 0.5}, {"u": 1.0, "v": 2.0})
    with pytest.raises(ValueError, match=r"^y must have exactly the targets \['u', 'v'\]"):
        model.learn_one({"a": 0.5}, {"u": 1.0})
    single = LearnerRegressor(Recorder, ["a"], [0], [1])
    for bad in ("text", float("nan")):
        with pytest.raises(ValueError, match=r"^y must be a finite number"):
            single.learn_one({"a": 0.5}, bad)


@pytest.mark.parametrize("cls", [LearnerRegressor, LearnerMultiTargetRegressor])
def test_the_unit_test_parameters_make_a_working_estimator(cls):
    """River's own test suite builds estimators from ``_unit_test_params``."""
    for params in cls._unit_test_params():
        model = cls(**params)
        target = 1.0 if cls is LearnerRegressor else {"u": 1.0}
        model.learn_one({"a": 0.5, "b": 0.5}, target)
        assert model.n_learned == 1 and model.stats()["n_learned"] == 1.0


# ----------------------------------------------------------------- the box: warnings, warm-up


def outside_warnings(caught) -> list[str]:
    return [str(w.message) for w in caught if "outside the box" in str(w.message)]


def test_a_wrong_box_warns_once_naming_the_share_the_features_and_the_fix():
    """Issue 32, 7: TrumpApproval in a [0, 1] box is clipped whole, and said so once."""
    rows = list(datasets.TrumpApproval().take(350))
    features = list(rows[0][0])
    model = LearnerRegressor("nested", features, [0.0] * 6, [1.0] * 6)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for k, (x, y) in enumerate(rows):
            model.predict_one(x)
            model.learn_one(x, y)
            if k == OUTSIDE_BLOCK - 2:
                assert not outside_warnings(caught)  # a whole block is counted first
    (message,) = outside_warnings(caught)
    assert re.fullmatch(
        r"100 of the last 100 samples learned \(100%\) lie outside the box low/high in "
        r"features 'ordinal_date' \(100%\), 'gallup' \(100%\), 'ipsos' \(100%\), "
        r"'morning_consult' \(100%\), 'rasmussen' \(100%\) and 1 more; .* To fix: give low "
        r"and high that contain the data \(box_from_samples in learners.river_api computes "
        r"them from samples\), or leave both out .*\(said once\)",
        message,
    ), message
    assert [w.filename for w in caught if "outside" in str(w.message)] == [__file__]
    assert model.n_outside_box == 350 == model.stats()["n_clipped"]


def test_the_right_box_gives_no_warning_and_box_from_samples_finds_it():
    rows = list(datasets.TrumpApproval())
    features = list(rows[0][0])
    low, high = box_from_samples(rows, features)
    data = np.array([[x[f] for f in features] for x, _ in rows])
    span = data.max(axis=0) - data.min(axis=0)
    np.testing.assert_allclose(list(low.values()), data.min(axis=0) - 0.1 * span)
    np.testing.assert_allclose(list(high.values()), data.max(axis=0) + 0.1 * span)
    model = LearnerRegressor("nested", features, low, high)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mae = evaluate.progressive_val_score(rows, model, metrics.MAE()).get()
    assert model.n_outside_box == 0 == model.stats()["n_clipped"]
    wrong = LearnerRegressor("nested", features, [0.0] * 6, [1.0] * 6)
    with pytest.warns(UserWarning, match="outside the box"):
        wrong_mae = evaluate.progressive_val_score(rows, wrong, metrics.MAE()).get()
    assert mae < wrong_mae / 2  # what the warning is about (0.47 against 1.57 when written)


@pytest.mark.parametrize(("outside", "warns"), [(9, False), (10, True)])
@pytest.mark.parametrize("late", [False, True])
def test_the_warning_takes_10_percent_of_a_block_early_or_late(outside, warns, late):
    """Blocks of 100 learned samples: 10 outside the box in one warns, 9 do not; a block
    after a clean one counts alone (a late drift out of the box is caught too)."""
    model = LearnerRegressor(Recorder, ["a", "b"], [0, 0], [1, 1])
    samples = [{"a": 0.5, "b": 0.5}] * (OUTSIDE_BLOCK if late else 0)
    samples += [{"a": 0.5, "b": 2.0 if k < outside else 0.5} for k in range(OUTSIDE_BLOCK)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for x in samples:
            model.learn_one(x, 1.0)
    assert len(outside_warnings(caught)) == warns
    assert model.n_outside_box == outside
    if warns:
        assert (
            f"{outside} of the last 100 samples learned ({outside}%)" in caught[0].message.args[0]
        )
        assert "features 'b' (10%);" in caught[0].message.args[0]


def test_missing_features_are_never_outside_the_box():
    model = LearnerRegressor(Recorder, ["a", "b"], [0, 0], [1, 1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(2 * OUTSIDE_BLOCK):
            model.learn_one({"a": 0.5, "b": None}, 1.0)
    assert model.n_outside_box == 0


def test_without_a_box_the_warm_up_fixes_it_and_the_learner_learns_the_kept_samples():
    model = LearnerRegressor(Recorder, ["a", "b", "c", "d"], warm_up=3, margin=0.5)
    samples = [({"a": 1.0, "b": 5.0}, 1.0), ({"a": 3.0, "b": 5.0}, 2.0), ({"a": 2.0}, 6.0)]
    assert model.predict_one({"a": 1.0}) == 0.0  # River's default before learning
    for k, (x, y) in enumerate(samples[:2]):
        model.learn_one(x, y)
        assert model.box is None and model.stats() == {} and model._learner is None
        assert model.predict_one({"a": 1.0}) == np.mean([y for _, y in samples[: k + 1]])
    model.learn_one(*samples[2])
    low, high = model.box
    # a: range [1, 3] +- 0.5 * 2; b: constant 5 +- 0.5 * 5; c, d: never seen, [-1, 1]
    assert low == {"a": 0.0, "b": 2.5, "c": -1.0, "d": -1.0}
    assert high == {"a": 4.0, "b": 7.5, "c": 1.0, "d": 1.0}
    assert (low, high) == box_from_samples(samples, ["a", "b", "c", "d"], margin=0.5)
    learner = model._learner
    np.testing.assert_array_equal(learner.low, [0.0, 2.5, -1.0, -1.0])
    seen = np.array([x for x, _ in learner.seen])  # kept samples, in order, missing: centre
    np.testing.assert_array_equal(seen, [[1, 5, 0, 0], [3, 5, 0, 0], [2, 5, 0, 0]])
    assert [float(y[0]) for _, y in learner.seen] == [1.0, 2.0, 6.0]
    assert model.predict_one({"a": 1.0, "b": 2.0}) == 3.0  # the learner's now: 1 + 2
    model.learn_one({"a": 10.0}, 0.0)
    assert len(learner.seen) == 4 and model.n_learned == 4 and model.n_outside_box == 1
    assert model.clone().box is None  # a clone starts its own warm-up


def test_the_box_less_wrapper_is_the_wrapper_with_the_warm_ups_box():
    """Differential: after the warm-up, the box-less nested network predicts exactly what
    one given box_from_samples(first warm_up samples) predicts on the same stream, and it
    learns: its MAE is well under that of the running mean."""
    rows = list(datasets.synth.Friedman(seed=1).take(600))
    box = box_from_samples(rows[:100], range(10))
    boxless = LearnerRegressor("nested", range(10))
    boxed = LearnerRegressor("nested", range(10), *box)
    for x, y in rows[:100]:
        boxed.learn_one(x, y)
        boxless.learn_one(x, y)
    assert boxless.box == box
    for x, y in rows[100:]:
        assert boxless.predict_one(x) == boxed.predict_one(x)
        boxless.learn_one(x, y)
        boxed.learn_one(x, y)
    mae = evaluate.progressive_val_score(rows, LearnerRegressor("nested", range(10)), metrics.MAE())
    mean = dummy.StatisticRegressor(river_stats.Mean())
    mean_mae = evaluate.progressive_val_score(rows, mean, metrics.MAE())
    assert mae.get() < 0.7 * mean_mae.get()


def test_the_multi_target_warm_up_predicts_each_targets_mean():
    model = LearnerMultiTargetRegressor("kohonen", ["a"], warm_up=2)
    model.learn_one({"a": 0.0}, {"u": 1.0, "v": -1.0})
    assert model.predict_one({"a": 0.0}) == {"u": 1.0, "v": -1.0}
    model.learn_one({"a": 1.0}, {"v": 3.0, "u": 2.0})
    assert model.box == ({"a": -0.1}, {"a": 1.1}) and model._learner is not None
    assert list(model.predict_one({"a": 0.5})) == ["u", "v"]


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"low": [0, 0]}, ValueError, r"give both low and high, or neither"),
        ({"high": [1, 1]}, ValueError, r"give both low and high, or neither"),
        ({"warm_up": 0}, ValueError, r"warm_up must be a whole number of samples >= 1, got 0"),
        ({"warm_up": True}, ValueError, r"warm_up must be a whole number"),
        ({"warm_up": 2.5}, ValueError, r"warm_up must be a whole number"),
        ({"margin": 0.0}, ValueError, r"margin must be finite and > 0"),
        ({"margin": float("nan")}, ValueError, r"margin must be finite and > 0"),
        ({"margin": "0.1"}, TypeError, r"margin must be a number, got '0.1'"),
    ],
)
def test_bad_warm_up_settings_name_the_problem(arguments, error, message):
    with pytest.raises(error, match=r"^" + message):
        LearnerRegressor("kohonen", ["a", "b"], **arguments)


def test_box_from_samples_takes_dicts_or_pairs_and_rejects_what_is_no_box():
    xs = [{"a": 1.0, "b": 2.0}, {"a": 3.0}]
    assert box_from_samples(xs, ["a", "b"]) == box_from_samples([(x, 0.0) for x in xs], ["a", "b"])
    assert box_from_samples(xs, ["a", "b"], margin=1.0) == (
        {"a": -1.0, "b": 0.0},
        {"a": 5.0, "b": 4.0},
    )
    with pytest.raises(ValueError, match="samples is empty"):
        box_from_samples([], ["a"])
    with pytest.raises(ValueError, match=r"^feature 'a' is not a number: 'x'"):
        box_from_samples([{"a": "x"}], ["a"])
    with pytest.raises(ValueError, match=r"^margin must be finite and > 0"):
        box_from_samples(xs, ["a"], margin=-1)


def test_the_box_example_prints_the_costs_and_which_boxes_warned(monkeypatch, capsys):
    """examples/river_box.py, quoted by docs/guide/river.md, on 300 samples per stream."""
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    import river_box

    river_box.main(["--samples", "300"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "TrumpApproval, 300 samples"
    verdicts = {line.split(":")[0].strip(): line.rsplit(", ", 1)[1] for line in lines[1:5]}
    assert verdicts == {
        "range": "no warning",
        "box_from_samples": "no warning",
        "warm-up 100, margin 0.1": "warned",  # ordinal_date grows out of its range
        "[0, 1]": "warned",
    }
    maes = [float(re.search(r"MAE (\S+),", line).group(1)) for line in lines[1:5]]
    assert maes[0] < maes[3] / 2  # the right box against the wrong one
    assert [line.split(",")[0] for line in lines if not line.startswith(" ")] == [
        "TrumpApproval",
        "ChickWeights",
        "Friedman",
    ]
