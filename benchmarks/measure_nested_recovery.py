"""The nested network's recovery from every drift of the shipped suites, against the MLP,
its own ``chop: false`` twin and the nested network of an earlier revision.

Each shipped suite with a drift (quick, paper, link-wear, camera-recalibration, joint-offset,
compound) is run with its own scenarios and trials but other learners and seeds: the nested
network, the same network with ``chop: false``, the single MLP and, from a ``git archive``
of ``--before`` (default c67db03~1, the detector before its quorum rule), the nested network
as it was then. Seeds come from base seed ``--seed`` (default 9001, used by no shipped suite
or test), so nothing here was seen while the defaults were chosen. Per drift: the median
T_rec to the common level with its interval over seeds (the report's), the final and
pre-drift e3, and the chops.

    python benchmarks/measure_nested_recovery.py --seeds 3 [--camera fast] [--markdown]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from measurements import REPOSITORY, add_markdown_option, command, write_markdown

SUITES = ("quick", "paper", "link-wear", "camera-recalibration", "joint-offset", "compound")


def label(revision: str) -> str:
    """The learner label (and results directory suffix) of the nested network at a revision."""
    return "nested-at-" + "".join(c if c.isalnum() else "-" for c in revision)


LEARNERS = (
    {"name": "nested"},
    {"name": "nested", "label": "nested-no-chop", "hyperparameters": {"chop": False}},
    {"name": "mlp"},
)


def study(name: str, seeds: int, seed: int, camera: str):
    """The shipped suite ``name`` with its drift scenarios, these learners and seeds."""
    from scenarios import LearnerSpec, load_suite

    suite = load_suite(name)
    scenarios = [s for s in suite.scenarios if s.drifts(suite.trials)]
    return dataclasses.replace(
        suite,
        name=f"recovery-{name}",
        seed=seed,
        seeds=seeds,
        camera=camera,
        scenarios=scenarios,
        learners=[LearnerSpec(**spec) for spec in LEARNERS],
    )


def run_before(revision: str, suite_yaml: str, out: Path, workers: int | None) -> None:
    """Run the nested network alone on the suite, from ``revision``'s source."""
    with tempfile.TemporaryDirectory(prefix="recovery-before-") as scratch:
        tree = Path(scratch)
        archive = subprocess.run(
            ["git", "archive", revision], cwd=REPOSITORY, capture_output=True, check=True
        )
        subprocess.run(["tar", "-x", "-C", scratch], input=archive.stdout, check=True)
        (tree / "suite.yaml").write_text(suite_yaml)
        script = (
            "import dataclasses, sys\n"
            "from scenarios import LearnerSpec, load_suite\n"
            "from testbed.runner import run_suite\n"
            "suite = load_suite('suite.yaml')\n"
            f"suite = dataclasses.replace(suite, learners=[LearnerSpec(name='nested', "
            f"label={label(revision)!r})])\n"
            f"run_suite(suite, {str(out)!r}, workers={workers!r}, quiet=True)\n"
        )
        env = dict(os.environ, PYTHONPATH=scratch)
        subprocess.run([sys.executable, "-c", script], cwd=scratch, env=env, check=True)


def figures(cells) -> dict:
    """{(scenario, drift): {learner: {figure: [per seed]}}} with the common levels of all
    the learners run (the report's definitions, ``reports.tables``)."""
    from reports.tables import cell_observations, common_levels

    window = 25
    levels = common_levels(cells, window)
    found = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    for cell in cells:
        rows = cell_observations(cell, levels=levels.get((cell.scenario, cell.seed), {}))
        for row in rows:
            if row.drift:
                key = (cell.scenario, row.drift)
                found[key][cell.learner][row.metric].append((row.value, row.censored))
        for row in rows:
            if row.metric in ("final_e3", "n_chops"):
                for key in [k for k in found if k[0] == cell.scenario]:
                    found[key][cell.learner][row.metric].append((row.value, False))
    return found


def _median(pairs) -> str:
    from reports.statistics import summarize

    if not pairs:
        return "-"
    summary = summarize([v for v, _ in pairs], [c for _, c in pairs])
    median = "never" if math.isinf(summary.median) else f"{summary.median:.0f}"
    low = "never" if math.isinf(summary.ci_low) else f"{summary.ci_low:.0f}"
    high = "never" if math.isinf(summary.ci_high) else f"{summary.ci_high:.0f}"
    return f"{median} [{low}, {high}]"


def _mean(pairs, digits=2) -> str:
    return f"{sum(v for v, _ in pairs) / len(pairs):.{digits}f}" if pairs else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=9001)
    parser.add_argument("--camera", default="fast", choices=("fast", "rendered"))
    parser.add_argument(
        "--before", nargs="*", default=["c67db03~1"], help="earlier revisions to run beside"
    )
    parser.add_argument("--suites", nargs="+", default=list(SUITES), choices=SUITES)
    parser.add_argument("--workers", type=int)
    parser.add_argument("--out", help="keep the results here (default: a temporary directory)")
    add_markdown_option(parser, "nested-recovery")
    args = parser.parse_args()

    from reports.load import load_results
    from scenarios import dump_suite
    from testbed.runner import run_suite

    rows = []
    with tempfile.TemporaryDirectory(prefix="recovery-") as scratch:
        out = Path(args.out or scratch)
        for name in args.suites:
            suite = study(name, args.seeds, args.seed + SUITES.index(name), args.camera)
            run_suite(suite, out / suite.name, workers=args.workers, quiet=True)
            cells = load_results(out / suite.name).cells
            for revision in args.before:
                before_dir = out / f"{suite.name}-{label(revision)}"
                run_before(revision, dump_suite(suite), before_dir, args.workers)
                cells += load_results(before_dir).cells
            for (scenario, drift), learners in sorted(figures(cells).items()):
                nested = learners["nested"]
                row = {
                    "suite": name,
                    "scenario / drift": f"{scenario} / {drift}",
                    "nested": _median(nested["t_rec_common"]),
                    "no-chop twin": _median(learners["nested-no-chop"]["t_rec_common"]),
                    "MLP": _median(learners["mlp"]["t_rec_common"]),
                    **{
                        f"nested at {revision}": _median(
                            learners.get(label(revision), {}).get("t_rec_common", [])
                        )
                        for revision in args.before
                    },
                    "nested final / pre-drift e3 (mm)": (
                        f"{_mean(nested['final_e3'])} / {_mean(nested['baseline_e3'])}"
                    ),
                    "MLP final e3 (mm)": _mean(learners["mlp"]["final_e3"]),
                    "chops per cell": _mean(nested["n_chops"], 1),
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
    if args.markdown:
        write_markdown(
            args.markdown,
            "The nested network's recovery from the shipped suites' drifts",
            rows,
            command(),
            "Medians over the seeds with the report's interval of the median (with 3 seeds "
            "the range over them); T_rec (common) in trials, 'never' = not recovered before "
            "the drift's horizon. Every cell is deterministic (same seeds, same numbers); the "
            "spread over seeds is the noise.",
            notes=(
                "Each shipped suite's drift scenarios and trials, with base seed "
                f"{args.seed} + the suite's position in {', '.join(SUITES)} (held out: no "
                f"shipped suite or test uses these seeds), camera `{args.camera}`. T_rec is "
                "measured "
                "against the common level of the learners shown (the report's definition), "
                "so the columns compare directly. `nested at ...` is the nested network of "
                "that revision run on the same cells. The final e3 is the median over the "
                "last 100 trials, the pre-drift e3 the median over the 25 trials before the "
                "drift (means over seeds here)."
            ),
        )
        print(f"wrote {args.markdown}")


if __name__ == "__main__":
    main()
