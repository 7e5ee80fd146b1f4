"""What can be named in a suite file: perturbations, schedules, learners, shipped suites."""

from __future__ import annotations

import yaml

from scenarios.perturbations import PERTURBATIONS
from scenarios.schedules import SCHEDULES
from scenarios.suite import ORACLE, shipped_suites

ORACLE_DESCRIPTION = "reference: inverse kinematics of the true plant (the lower bound on moves)"


def _summary(cls) -> str:
    return " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split())


def _suite_summary(path) -> str:
    # Read only the description: listing must work even if a suite names a learner that
    # is not installed (validation is `testbed validate`'s job).
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        return f"(unreadable: {error})"
    if isinstance(data, dict) and isinstance(data.get("description"), str):
        return data["description"]
    return ""


def describe() -> list[tuple[str, str, str]]:
    """(section heading, name, one-line description) of everything a suite can name."""
    import learners  # registers the built-in learners

    rows = [("Perturbations", kind, _summary(cls)) for kind, cls in PERTURBATIONS.items()]
    rows += [("Schedules", kind, _summary(cls)) for kind, cls in SCHEDULES.items()]
    entries = learners.registered()
    rows += [("Learners", name, entries[name].description) for name in sorted(entries)]
    rows.append(("Learners", ORACLE, ORACLE_DESCRIPTION))
    rows += [
        ("Shipped suites", name, _suite_summary(path)) for name, path in shipped_suites().items()
    ]
    return rows
