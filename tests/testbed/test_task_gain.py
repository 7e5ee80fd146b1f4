"""An actuator-gain change is learnable: adapting learners recover, a frozen copy does not.

The samples pair what the robot sensed with what it *commanded*; under a gain g the
executed move is g x the command, so a learner that learns commands recovers from a gain
change, and a frozen copy keeps commanding moves that fall short. Measured with this
test's set-up (fast camera, gain 0.7 on theta2 and theta3 from trial 100, medians over 50
trials: before = [50, 100), late = the last 50), in millimetres:

    learner, trials   e1 before / late (frozen late)   e3 before / late (frozen late)
    mlp, 350          7.1 /  3.6 (44.2)                0.36 / 0.55 (5.35)
    nested, 350      19.5 / 33.9 (59.1)                0.47 / within the bounds below
    nested, 600      19.5 / 19.7 (58.2)                0.47 / 0.36 (4.02)

With the measured joint change as the output (the old samples) the live learners stayed
where the frozen ones are (nested e1 56.6 vs frozen 56.5 mm, issue 12).
"""

from __future__ import annotations

import numpy as np
import pytest

import learners
from plants.oscar import OscarPlant
from plants.parameters import NOMINAL
from testbed.task import ReachTask, TaskConfig, input_box

ONSET, WINDOW = 100, 50
WEAK = NOMINAL.replace(actuator_gain=(1.0, 0.7, 0.7, 1.0, 1.0, 1.0))


def _medians(name: str, frozen: bool, trials: int) -> dict[str, tuple[float, float]]:
    """{"e1": (before, late), "e3": (before, late)} in metres, from the trial records:
    medians over the ``WINDOW`` trials before the change and the last ``WINDOW``."""
    low, high = input_box()
    if frozen:
        learner = learners.make_learner(
            "frozen", low=low, high=high, n_outputs=3, seed=1, learner=name
        )
    else:
        learner = learners.make_learner(name, low=low, high=high, n_outputs=3, seed=1)
    task = ReachTask(
        OscarPlant(camera="fast"),
        learner,
        TaskConfig(babbling_samples=500),
        seed=2,
        parameters_for=lambda trial: NOMINAL if trial < ONSET else WEAK,
    )
    task.babble()
    records = []
    for trial in range(trials):
        if frozen and trial == ONSET:
            learner.freeze()
        records.append(task.run_trial(trial))
    medians = {}
    for key, moves in (("e1", 1), ("e3", 3)):
        errors = np.array([record.error_after(moves) for record in records])
        medians[key] = (
            float(np.nanmedian(errors[ONSET - WINDOW : ONSET])),
            float(np.nanmedian(errors[trials - WINDOW :])),
        )
    return medians


def _check(name: str, trials: int, closes: float, back: float) -> None:
    """The change hurts the frozen copy and stays; the live learner closes ``closes`` of
    the frozen copy's excess and is within ``back`` x its error before the change."""
    live, frozen = _medians(name, False, trials), _medians(name, True, trials)
    for key in ("e1", "e3"):
        before, late = live[key]
        frozen_before, frozen_late = frozen[key]
        assert frozen_before == before  # one plant sequence, one learner until the freeze
        context = f"{name} {key}: before {before:.5f}, late {late:.5f}, frozen {frozen_late:.5f}"
        assert frozen_late >= 1.5 * before, context
        assert late <= before + (1.0 - closes) * (frozen_late - before), context
        # A trial stops once the sensed error is below the tolerance (0.5 mm), so e3
        # differences smaller than that are the stop rule's, not the learner's.
        assert late <= max(back * before, before + TaskConfig().tolerance), context


@pytest.mark.parametrize("name", ["nested", "mlp"])
def test_adapting_learners_recover_from_a_gain_change_and_the_frozen_copy_does_not(name):
    """250 trials after the change: the MLP is back; the nested network is on its way."""
    if name == "mlp":
        _check("mlp", trials=350, closes=0.75, back=1.5)
    else:
        _check("nested", trials=350, closes=0.5, back=2.0)


@pytest.mark.slow
def test_the_nested_network_is_back_500_trials_after_a_gain_change():
    _check("nested", trials=600, closes=0.9, back=1.25)
