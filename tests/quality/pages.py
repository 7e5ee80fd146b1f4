"""The manual's generated pages of the quality guard: the reference table
(``make quality-reference``) and what each deliberate break does (``make quality-breaks``)."""

from __future__ import annotations

import math

from tests.quality.guard import BY_NAME, COMMAND, FIGURES, ROOT

REFERENCE_PAGE = ROOT / "docs" / "measurements" / "quality.md"
BREAKS_PAGE = ROOT / "docs" / "measurements" / "quality-breaks.md"
BREAKS_COMMAND = "make quality-breaks"


def _number(value: float) -> str:
    if not math.isfinite(value):
        return "-"
    if value == 0:
        return "0"
    return f"{value:.3g}" if abs(value) >= 0.01 else f"{value:.1e}"


def _entry(entry: dict) -> str:
    text = f"{_number(entry['mean'])} ± {_number(entry['tolerance'])}"
    censored = sum(entry["censored"])
    return text + (f" ({censored} cens.)" if censored else "")


def reference_page(reference: dict) -> str:
    """The reference table as a Markdown page."""
    names = [figure.name for figure in FIGURES]
    header = " | ".join(f"{name} ({BY_NAME[name].unit})" for name in names)
    lines = [
        "# Learning-quality reference",
        "",
        f"Written by `{COMMAND}` (`python -m tests.quality reference`) at commit "
        f"`{reference['commit']}`; the same numbers are in `tests/quality/reference.json`, "
        "which `make quality` compares every run with. How the guard works, what each "
        "scenario catches and how the tolerances are derived: "
        "[the learning-quality guard](../development/quality.md).",
        "",
        "Each entry is the mean over the suite's seeds (8 for the nested network and its "
        "frozen copy, and the oracle; 3 for the others) and the tolerance a run's mean may "
        "differ by; `cens.` counts the seeds whose T_rec is censored (not recovered before "
        "the end: the value is then the lower bound). e3 is the grasp error after three "
        "moves, in mm; T_rec in trials after the drift at trial 150, with W = "
        f"{reference['window']} trials. The no-drift control's T_rec is undefined; its "
        "pre- and post-drift e3 are taken at the same trial as the drift scenarios'.",
        "",
        "Packages: " + ", ".join(f"{k} {v}" for k, v in reference["versions"].items()) + ".",
        "",
    ]
    for scenario, learners in reference["figures"].items():
        lines += [f"## {scenario}", "", f"| learner | {header} |", "|---" * (len(names) + 1) + "|"]
        for learner, figures in learners.items():
            row = [_entry(figures[name]) if name in figures else "" for name in names]
            lines.append(f"| {learner} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


def breaks_page(outcomes: list[dict], commit: str) -> str:
    """What each deliberate break did to the guard, as a Markdown page."""
    lines = [
        "# What the learning-quality guard catches",
        "",
        f"Written by `{BREAKS_COMMAND}` (`python -m tests.quality breaks`) at commit "
        f"`{commit}`. Each break is a realistic bug applied to a copy of the committed source "
        "(`tests/quality/breaks.py` holds the exact edit); the guard then runs the learners "
        "the break can affect and compares them with `tests/quality/reference.json`. A break "
        "is caught when at least one figure leaves its tolerance; the findings are listed as "
        "`make quality` prints them (at most eight per break, the worst first).",
        "",
        "| break | learners run | caught | findings |",
        "|---|---|---|---|",
    ]
    for outcome in outcomes:
        findings = outcome["findings"]
        caught = "**yes**" if findings else "no"
        shown = "<br>".join(findings[:8]) + (
            f"<br>... and {len(findings) - 8} more" if len(findings) > 8 else ""
        )
        lines.append(
            f"| {outcome['name']}: {outcome['description']} | {', '.join(outcome['learners'])} "
            f"| {caught} ({len(findings)}) | {shown or '-'} |"
        )
    lines.append("")
    return "\n".join(lines)
