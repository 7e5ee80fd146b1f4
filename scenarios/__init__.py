"""Scenarios: perturbations (what changes) on schedules (when), and suites of experiments.

from scenarios import load_suite
suite = load_suite("quick")                  # or a path to a YAML file
scenario = suite.scenarios[0]
plants = scenario.parameters(suite.trials, suite.scenario_seed(0))   # PlantParameters
scenario.drifts(suite.trials)                # [{"label", "kind", "onset", "end"}, ...]
"""

from scenarios.catalogue import describe
from scenarios.perturbations import (
    PERTURBATIONS,
    ActuatorGain,
    CameraRecalibration,
    JointOffset,
    LinkWear,
    Perturbation,
    SensorNoise,
    TargetSize,
)
from scenarios.scenario import Scenario, ScheduledPerturbation
from scenarios.schedules import (
    NEVER,
    SCHEDULES,
    Constant,
    Cycle,
    Ramp,
    RandomWalk,
    Schedule,
    Step,
)
from scenarios.schema import SuiteError
from scenarios.suite import (
    ORACLE,
    LearnerSpec,
    Suite,
    dump_suite,
    load_suite,
    load_suite_text,
    scenario_from_dict,
    shipped_suites,
)

__all__ = [
    "NEVER",
    "ORACLE",
    "PERTURBATIONS",
    "SCHEDULES",
    "ActuatorGain",
    "CameraRecalibration",
    "Constant",
    "Cycle",
    "JointOffset",
    "LearnerSpec",
    "LinkWear",
    "Perturbation",
    "Ramp",
    "RandomWalk",
    "Scenario",
    "Schedule",
    "ScheduledPerturbation",
    "SensorNoise",
    "Step",
    "Suite",
    "SuiteError",
    "TargetSize",
    "describe",
    "dump_suite",
    "load_suite",
    "load_suite_text",
    "scenario_from_dict",
    "shipped_suites",
]
