"""A scenario: perturbations on schedules, giving the true plant of every trial.

The whole parameter sequence is a pure function of the scenario's definition and a seed,
so every learner run on one (scenario, seed) sees the identical sequence of plants.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plants.parameters import NOMINAL, PlantParameters
from scenarios.perturbations import Perturbation
from scenarios.schedules import NEVER, Schedule


@dataclass(frozen=True)
class ScheduledPerturbation:
    """One (perturbation, schedule) pair of a scenario; ``label`` names its drifts."""

    perturbation: Perturbation
    schedule: Schedule
    label: str = ""

    @property
    def name(self) -> str:
        """The label, or the perturbation's kind when no label was given."""
        return self.label or self.perturbation.kind


@dataclass(frozen=True)
class Scenario:
    """A named list of (perturbation, schedule) pairs applied to the nominal plant in order.

    An empty list is the unperturbed plant.
    """

    name: str
    perturbations: tuple[ScheduledPerturbation, ...] = ()
    description: str = ""

    def pairs(self) -> list[tuple[Perturbation, Schedule]]:
        """The (perturbation, schedule) pairs, in the order they are applied."""
        return [(entry.perturbation, entry.schedule) for entry in self.perturbations]

    def magnitudes(self, n_trials: int, seed: int) -> np.ndarray:
        """Magnitude of every pair on every trial, shape (n_trials, pairs).

        Each pair draws from its own child stream of ``SeedSequence(seed)`` (by position),
        so adding a pair does not change the others' random walks.
        """
        children = np.random.SeedSequence(seed).spawn(len(self.perturbations))
        columns = [
            entry.schedule.values(n_trials, np.random.default_rng(child))
            for entry, child in zip(self.perturbations, children, strict=True)
        ]
        if not columns:
            return np.zeros((n_trials, 0))
        return np.stack(columns, axis=1)

    def parameters(self, n_trials: int, seed: int) -> list[PlantParameters]:
        """The true, validated plant of every trial 0 .. n_trials - 1 (a pure function).

        Raises:
            ValueError: a trial's plant is invalid (names the trial and the field).
        """
        magnitudes = self.magnitudes(n_trials, seed)
        sequence: list[PlantParameters] = []
        previous_row = None
        for trial, row in enumerate(magnitudes):
            if previous_row is not None and np.array_equal(row, previous_row):
                sequence.append(sequence[-1])  # frozen value: sharing is safe and cheap
                continue
            parameters = NOMINAL
            for entry, magnitude in zip(self.perturbations, row, strict=True):
                parameters = entry.perturbation.apply(parameters, float(magnitude))
            try:
                parameters.validate()
            except ValueError as error:
                raise ValueError(f"scenario {self.name!r}, trial {trial}: {error}") from None
            sequence.append(parameters)
            previous_row = row
        return sequence

    def drifts(self, n_trials: int) -> list[dict]:
        """Every drift starting before ``n_trials``, sorted by onset.

        Each is {"label", "kind", "onset", "end"} in trials: ``end == onset`` for a step and
        for each switch of a cycle; a ramp's end is its ``end``; a random walk runs from its
        start to the last trial; a constant schedule has none.
        """
        drifts = [
            {"label": entry.name, "kind": drift.kind, "onset": drift.onset, "end": drift.end}
            for entry in self.perturbations
            if entry.perturbation.apply(NOMINAL, 1.0) != NOMINAL
            for drift in entry.schedule.drifts(n_trials)
        ]
        return sorted(drifts, key=lambda drift: (drift["onset"], drift["end"], drift["label"]))

    def nominal_until(self) -> int:
        """The first trial at which the plant may differ from nominal (``NEVER`` if none).

        Exact for deterministic schedules; for a random walk it is the first trial the walk
        can move (a walk clipped at 0 may stay nominal a little longer).
        """
        return min(
            (
                entry.schedule.first_nonzero()
                for entry in self.perturbations
                if entry.perturbation.apply(NOMINAL, 1.0) != NOMINAL
            ),
            default=NEVER,
        )
