"""Hypothesis strategies for schedules, perturbations, scenarios and suites (valid ones)."""

from __future__ import annotations

from hypothesis import strategies as st

from scenarios import (
    ActuatorGain,
    CameraRecalibration,
    Constant,
    Cycle,
    JointOffset,
    LearnerSpec,
    LinkWear,
    Ramp,
    RandomWalk,
    Scenario,
    ScheduledPerturbation,
    SensorNoise,
    Step,
    Suite,
    TargetSize,
)

#: Every generated schedule names trials below this, so suites of this many trials are valid.
MAX_TRIAL = 200

magnitudes = st.floats(-1.0, 2.0, allow_nan=False).map(lambda value: round(value, 3))
unit_magnitudes = st.floats(0.0, 1.0, allow_nan=False).map(lambda value: round(value, 3))


@st.composite
def ramps(draw):
    start = draw(st.integers(0, MAX_TRIAL - 2))
    end = draw(st.integers(start + 1, MAX_TRIAL - 1))
    return Ramp(start=start, end=end, initial=draw(magnitudes), final=draw(magnitudes))


@st.composite
def cycles(draw):
    period = draw(st.integers(2, 60))
    a_trials = draw(st.integers(1, period - 1))
    return Cycle(
        period=period,
        start=draw(st.integers(0, MAX_TRIAL - 1)),
        duty=a_trials / period,
        a=draw(magnitudes),
        b=draw(magnitudes),
    )


@st.composite
def random_walks(draw):
    low = draw(st.floats(-1.0, 0.5, allow_nan=False))
    high = draw(st.floats(low + 0.01, 2.0, allow_nan=False))
    initial = draw(st.floats(low, high, allow_nan=False))
    std = draw(st.floats(0.001, 0.5, allow_nan=False))
    return RandomWalk(
        std=std, start=draw(st.integers(0, MAX_TRIAL - 1)), initial=initial, low=low, high=high
    )


schedules = st.one_of(
    st.builds(Constant, value=magnitudes),
    st.builds(Step, at=st.integers(1, MAX_TRIAL - 1), before=magnitudes, after=magnitudes),
    ramps(),
    cycles(),
    random_walks(),
)

# Unit-bounded schedules, for scenarios that must give valid plants on every trial.
bounded_schedules = st.one_of(
    st.builds(Constant, value=unit_magnitudes),
    st.builds(
        Step, at=st.integers(1, MAX_TRIAL - 1), before=unit_magnitudes, after=unit_magnitudes
    ),
    ramps().map(
        lambda r: Ramp(
            start=r.start, end=r.end, initial=abs(r.initial) % 1.0, final=abs(r.final) % 1.0
        )
    ),
    cycles().map(
        lambda c: Cycle(
            period=c.period, start=c.start, duty=c.duty, a=abs(c.a) % 1.0, b=abs(c.b) % 1.0
        )
    ),
    st.builds(RandomWalk, std=st.floats(0.001, 0.3), start=st.integers(0, MAX_TRIAL - 1)),
)

factors = st.floats(0.9, 1.1, allow_nan=False)
small = st.floats(-3.0, 3.0, allow_nan=False)
triples = st.tuples(small, small, small)

perturbations = st.one_of(
    st.builds(
        LinkWear,
        shoulder_height=factors,
        upper_arm=factors,
        forearm=factors,
        wrist_to_camera=factors,
    ),
    st.builds(
        CameraRecalibration,
        rotation_deg=triples,
        offset_mm=triples,
        focal_factor=factors,
        principal_point_shift_px=st.tuples(small, small),
        resolution=st.none() | st.tuples(st.integers(64, 256), st.integers(64, 256)),
    ),
    st.builds(JointOffset, theta1=small, theta2=small, theta3=small),
    st.builds(ActuatorGain, theta1=factors, theta2=factors, theta3=factors),
    st.builds(SensorNoise, pixel=st.floats(0.0, 2.0), encoder_deg=st.floats(0.0, 0.5)),
    st.builds(TargetSize, radius_factor=factors),
)

names = st.from_regex(r"\A[a-z][a-z0-9-]{0,10}\Z")


@st.composite
def scenarios(draw, name=None):
    entries = draw(
        st.lists(
            st.builds(
                ScheduledPerturbation,
                perturbation=perturbations,
                schedule=bounded_schedules,
                label=st.just("") | names,
            ),
            max_size=4,
        )
    )
    return Scenario(
        name=name or draw(names),
        perturbations=tuple(entries),
        description=draw(st.just("") | st.text(max_size=20)),
    )


@st.composite
def suites(draw):
    scenario_names = draw(st.lists(names, min_size=1, max_size=3, unique=True))
    learners = [LearnerSpec(name="oracle")]
    if draw(st.booleans()):
        learners.append(
            LearnerSpec(
                name="kohonen",
                label="som",
                freeze_at_first_drift=draw(st.booleans()),
                hyperparameters=draw(st.just({}) | st.just({"anneal_samples": 100})),
            )
        )
    return Suite(
        name=draw(names),
        seed=draw(st.integers(0, 2**32 - 1)),
        seeds=draw(st.integers(1, 3)),
        trials=draw(st.integers(MAX_TRIAL, MAX_TRIAL + 50)),
        babbling_samples=draw(st.integers(0, 1000)),
        babbling_move=draw(st.floats(0.01, 1.0)),
        max_step=draw(st.floats(0.01, 3.2)),
        camera=draw(st.sampled_from(["rendered", "fast"])),
        scenarios=[draw(scenarios(name)) for name in scenario_names],
        learners=learners,
        description=draw(st.just("") | st.text(max_size=30)),
    )
