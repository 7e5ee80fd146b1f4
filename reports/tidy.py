"""Results as data: tidy pandas tables of a results directory.

``tidy_tables(DIR)`` returns three DataFrames, one observation per row:

- ``trials``: one row per trial of every completed cell (suite, scenario, learner, seed,
  trial, the grasp error after k moves ``e1_mm`` .. ``e21_mm``, moves made, moves to 1 mm,
  success, lost steps, failure, samples learned, learner CPU, the learner's stats as
  ``stat_<name>`` and the true plant parameters flattened as ``param_<name>`` (vectors as
  ``param_<name>_<i>``));
- ``cells``: one row per completed cell (its identity, trials, babbling samples, wall time,
  learner hyperparameters as ``hp_<name>``, and every whole-run metric of ``reports.tables``
  as a column in its display unit);
- ``observations``: one row per cell x drift x metric (``drift`` is "" for whole-run
  metrics), with ``unit`` and ``censored``: exactly the numbers behind every median and
  interval in the report (``reports.tables.all_observations``), so a metric added there
  appears here too.

Errors are in millimetres (``e<k>_mm``); ``e<k>_mm`` is the error after ``k`` moves, the
last error when the trial stopped sooner (the arm stays where it stopped), NaN when no move
was made: the definition ``reports.metrics`` uses for e3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from reports import metrics, tables
from reports.load import ReportError, Results, load_results
from testbed.records import CellResult

#: Export formats of ``TidyTables.write`` (Parquet needs the ``parquet`` extra: pyarrow).
FORMATS = ("csv", "parquet")

IDENTITY = ("suite", "scenario", "learner", "seed")


@dataclass(frozen=True)
class TidyTables:
    """The tidy tables of one results directory (see the module docstring)."""

    trials: pd.DataFrame
    cells: pd.DataFrame
    observations: pd.DataFrame

    def items(self) -> list[tuple[str, pd.DataFrame]]:
        return [("trials", self.trials), ("cells", self.cells), ("observations", self.observations)]

    def write(self, directory: str | Path, fmt: str = "csv") -> list[Path]:
        """Write ``trials``, ``cells`` and ``observations`` as ``<name>.<fmt>`` files.

        Raises:
            ValueError: unknown format, or Parquet without pyarrow installed.
        """
        if fmt not in FORMATS:
            raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
        if fmt == "parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError as error:
                raise ValueError(
                    "Parquet needs pyarrow: pip install 'oscar-testbed[parquet]'"
                ) from error
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, frame in self.items():
            path = directory / f"{name}.{fmt}"
            if fmt == "csv":
                frame.to_csv(path, index=False)
            else:
                frame.to_parquet(path, index=False)
            paths.append(path)
        return paths


def _flatten(prefix: str, value, into: dict) -> None:
    """``prefix`` = value for scalars; ``prefix_<i>`` / ``prefix_<key>`` for containers."""
    if isinstance(value, dict):
        for key, item in value.items():
            _flatten(f"{prefix}_{key}", item, into)
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            _flatten(f"{prefix}_{index}", item, into)
    else:
        into[prefix] = value


def trial_rows(cell: CellResult) -> list[dict]:
    """The ``trials`` rows of one cell."""
    rows = []
    for record in cell.trials:
        row = {
            "suite": cell.suite,
            "scenario": cell.scenario,
            "learner": cell.learner,
            "seed": cell.seed,
            "trial": record.trial,
        }
        for k in range(1, metrics.MAX_MOVES + 1):
            row[f"e{k}_mm"] = tables.MM * record.error_after(k)
        moves = record.moves_to_precision
        row.update(
            moves=len(record.errors),
            moves_to_1mm=math.nan if moves is None else moves,
            success=moves is not None and moves <= metrics.MAX_MOVES,
            sensed_success=record.sensed_success,
            lost_steps=record.lost_steps,
            failure=record.failure,
            samples_learned=record.samples_learned,
            total_samples=record.total_samples,
            learner_cpu_s=record.learner_cpu_s,
            events=len(record.events),
            chops=sum(metrics.is_chop(event) for event in record.events),
        )
        for key, value in record.stats.items():
            row[f"stat_{key}"] = value
        _flatten("param", record.parameters, row)
        rows.append(row)
    return rows


def _cell_row(cell: CellResult, observations: list[tables.Observation]) -> dict:
    row = {
        "suite": cell.suite,
        "scenario": cell.scenario,
        "learner": cell.learner,
        "seed": cell.seed,
        "cell_id": cell.cell_id,
        "config_hash": cell.config_hash,
        "trials": len(cell.trials),
        "babbling_samples": cell.babbling_samples,
        "drifts": len(cell.drifts),
        "wall_s": cell.wall_s,
    }
    learner = cell.config.get("learner")
    if isinstance(learner, dict):
        row["learner_name"] = learner.get("name")
        _flatten("hp", learner.get("hyperparameters") or {}, row)
    for observation in observations:
        if not observation.drift:
            row[observation.metric] = observation.value
    return row


def tidy_tables(
    results: str | Path | Results, criterion: metrics.RecoveryCriterion | None = None
) -> TidyTables:
    """The tidy tables of a results directory (or of already loaded ``Results``).

    Args:
        results: a directory written by `testbed run` (a partial run is fine).
        criterion: recovery criterion for the drift metrics; default W = 25, rho = 0.25,
            delta = 0.5 mm (the report's).

    Raises:
        ReportError: not a results directory, or no completed cell.
    """
    if not isinstance(results, Results):
        results = load_results(results)
    criterion = criterion or metrics.RecoveryCriterion()
    by_cell: dict[tuple, list[tables.Observation]] = {}
    for observation in tables.all_observations(results, criterion):
        key = (observation.scenario, observation.learner, observation.seed)
        by_cell.setdefault(key, []).append(observation)
    trial_table, cell_table, observation_table = [], [], []
    for cell in results.cells:
        observations = by_cell.get((cell.scenario, cell.learner, cell.seed), [])
        trial_table += trial_rows(cell)
        cell_table.append(_cell_row(cell, observations))
        observation_table += [
            {
                "suite": cell.suite,
                "scenario": o.scenario,
                "learner": o.learner,
                "seed": o.seed,
                "drift": o.drift,
                "metric": o.metric,
                "unit": tables.METRICS[o.metric].unit,
                "value": o.value,
                "censored": o.censored,
            }
            for o in observations
        ]
    if not trial_table:
        raise ReportError(f"{results.directory}: the completed cells hold no trial")
    observation_columns = [*IDENTITY, "drift", "metric", "unit", "value", "censored"]
    return TidyTables(
        trials=pd.DataFrame(trial_table),
        cells=pd.DataFrame(cell_table),
        observations=pd.DataFrame(observation_table, columns=observation_columns),
    )
