"""testbed: run scenario suites on the OSCAR-6 plant and write adaptation reports.

Subcommands: run, report, validate, list, show. Exit codes: 0 success, 1 some cell failed,
2 user error (bad file or argument), 130 interrupted (finished cells are kept).
"""

from __future__ import annotations

import argparse
import sys

USER_ERROR = 2


def _load_or_fail(reference: str):
    from scenarios import SuiteError, load_suite

    try:
        return load_suite(reference)
    except SuiteError as error:
        print(f"error: {error}", file=sys.stderr)
        return None


def _cmd_validate(args) -> int:
    suite = _load_or_fail(args.suite)
    if suite is None:
        return USER_ERROR
    print(f"{args.suite}: valid suite {suite.name!r} ({suite.describe_size()})")
    return 0


def _cmd_list(args) -> int:
    from scenarios import describe

    section = None
    for heading, name, description in describe():
        if heading != section:
            print(f"\n{heading}:" if section is not None else f"{heading}:")
            section = heading
        print(f"  {name:<24} {description}")
    return 0


def _criterion_or_fail(values):
    """A RecoveryCriterion from --criterion W RHO DELTA (DELTA in mm), or None (printed)."""
    from reports import RecoveryCriterion

    if values is None:
        return RecoveryCriterion()
    window, rho, delta_mm = values
    if window != int(window) or window < 1:
        print(f"error: --criterion W must be a whole number of trials >= 1, got {window:g}",
              file=sys.stderr)  # fmt: skip
        return None
    if not (rho >= 0 and delta_mm >= 0):  # also rejects NaN
        print(f"error: --criterion RHO and DELTA must be >= 0, got {rho:g} and {delta_mm:g}",
              file=sys.stderr)  # fmt: skip
        return None
    return RecoveryCriterion(window=int(window), rho=rho, delta=delta_mm / 1000.0)


def _cmd_report(args) -> int:
    from reports import ReportError, build_report, load_results
    from reports.paper import KOHONEN, MLP, NESTED, NESTED_FF

    criterion = _criterion_or_fail(getattr(args, "criterion", None))
    if criterion is None:
        return USER_ERROR
    paper = True if getattr(args, "paper", False) else None
    try:
        if paper:
            needed = (NESTED, NESTED_FF, KOHONEN, MLP)
            present = [who for who in needed if who in load_results(args.results).learners()]
            if not present:
                print(f"error: --paper needs learners labelled {', '.join(needed)} in the "
                      "suite; this run has none of them", file=sys.stderr)  # fmt: skip
                return USER_ERROR
            absent = [who for who in needed if who not in present]
            if absent:
                print(f"note: no {', '.join(absent)} in this run: their claims are "
                      "'not measured'", file=sys.stderr)  # fmt: skip
        path = build_report(
            args.results, out=getattr(args, "out", None), paper=paper, criterion=criterion
        )
    except ReportError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    print(f"report: {path}")
    return 0


def _cmd_export(args) -> int:
    from reports import ReportError
    from reports.tidy import tidy_tables

    try:
        tidy = tidy_tables(args.results)
        out = args.out or f"{args.results}/export"
        paths = tidy.write(out, args.format)
    except (ReportError, ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    for path, (_, frame) in zip(paths, tidy.items(), strict=True):
        print(f"{path}: {len(frame)} rows x {len(frame.columns)} columns")
    return 0


def _cmd_compare(args) -> int:
    from reports import ReportError
    from reports.compare import build_comparison

    criterion = _criterion_or_fail(args.criterion)
    if criterion is None:
        return USER_ERROR
    try:
        path = build_comparison(args.run_a, args.run_b, out=args.out, criterion=criterion)
    except ReportError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    print(f"comparison: {path}")
    return 0


def _cmd_replay(args) -> int:
    from reports import ReportError, load_results
    from testbed.replay import ReplayError, default_out, default_trials, parse_trials, replay_cell

    try:
        results = load_results(args.results)
    except ReportError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    cells = {(c.scenario, c.learner, c.seed): c for c in results.cells}
    cell = cells.get((args.scenario, args.learner, args.seed))
    if cell is None:
        print(f"error: no completed cell ({args.scenario!r}, {args.learner!r}, seed "
              f"{args.seed}); completed scenarios {results.scenarios()}, learners "
              f"{results.learners()}, seeds {sorted({c.seed for c in results.cells})}",
              file=sys.stderr)  # fmt: skip
        return USER_ERROR
    try:
        trials = (parse_trials(args.trials, len(cell.trials)) if args.trials
                  else default_trials(cell))  # fmt: skip
        if not trials:
            raise ReplayError("the scenario has no drift: name the trials with --trials")
        replay = replay_cell(cell, trials, args.out or default_out(args.results),
                             images=not args.no_images)  # fmt: skip
    except ReplayError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    print(f"replay of trials {', '.join(map(str, trials))}: {replay.html}")
    if replay.mismatched:
        print(f"error: the re-run trials {replay.mismatched} differ from the stored records "
              "(the code changed since the run?)", file=sys.stderr)  # fmt: skip
        return 1
    print("the re-run trials equal the stored records bit for bit")
    return 0


def _cmd_run(args) -> int:
    from testbed.runner import run_suite

    suite = _load_or_fail(args.suite)
    if suite is None:
        return USER_ERROR
    if args.workers is not None and args.workers < 1:
        print("error: --workers must be >= 1", file=sys.stderr)
        return USER_ERROR
    out = args.out or f"results/{suite.name}"
    camera = "fast" if args.fast_camera else None
    if not args.quiet:
        print(f"suite {suite.name}: {suite.describe_size()}; results in {out}")
    summary = run_suite(suite, out, workers=args.workers, scheduler=args.scheduler,
                        force=args.force, quiet=args.quiet, camera=camera)  # fmt: skip
    print(f"{len(summary.computed)} cells computed, {len(summary.skipped)} already stored, "
          f"{len(summary.failed)} failed; results: {out}")  # fmt: skip
    for cell in summary.failed:
        print(f"  failed: {cell} (traceback in {out}/failures/{cell}.json)", file=sys.stderr)
    if summary.interrupted:
        print("interrupted: finished cells are stored; run again to resume", file=sys.stderr)
        return 130
    if not args.no_report:
        code = _cmd_report(argparse.Namespace(results=out))
        if code:
            return code
    return 1 if summary.failed else 0


def _cmd_show(args) -> int:
    import numpy as np

    from plants.parameters import NOMINAL
    from testbed.show import write_show_images

    params = NOMINAL
    if args.suite is not None:
        suite = _load_or_fail(args.suite)
        if suite is None:
            return USER_ERROR
        scenarios = {scenario.name: scenario for scenario in suite.scenarios}
        if args.scenario not in scenarios:
            print(f"error: --scenario must be one of {sorted(scenarios)}", file=sys.stderr)
            return USER_ERROR
        if not 0 <= args.trial < suite.trials:
            print(f"error: --trial must be in [0, {suite.trials})", file=sys.stderr)
            return USER_ERROR
        sequence = scenarios[args.scenario].parameters(args.trial + 1, suite.scenario_seed(0))
        params = sequence[args.trial]
    joints = None if args.q is None else np.radians(args.q)
    target = None
    if args.target is not None:
        from plants.model import TARGET_THICKNESS

        target = np.array([*args.target, TARGET_THICKNESS])
    try:
        paths = write_show_images(args.out, joint_positions=joints, params=params, target=target)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    for name, path in paths.items():
        print(f"{name}: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="testbed", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    run = commands.add_parser("run", help="run a suite's cells and build its report")
    run.add_argument("suite", help="suite YAML file or shipped suite name (see `testbed list`)")
    run.add_argument("--out", help="results directory (default: results/<suite name>)")
    run.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    run.add_argument(
        "--scheduler", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786 (dask extra)"
    )
    run.add_argument(
        "--fast-camera",
        action="store_true",
        help="analytic pinhole camera instead of rendering (~10x cheaper per step)",
    )
    run.add_argument("--force", action="store_true", help="recompute cells already stored")
    run.add_argument("--quiet", action="store_true", help="no progress bars")
    run.add_argument("--no-report", action="store_true", help="do not build the report")
    run.set_defaults(handler=_cmd_run)

    show = commands.add_parser("show", help="write the wrist image and a side view as PNG")
    show.add_argument("--out", default="show", help="output directory (default: show/)")
    show.add_argument(
        "--q", type=float, nargs=3, metavar=("T1", "T2", "T3"),
        help="true theta1..theta3 in degrees (default: 0.2 m above the target)",
    )  # fmt: skip
    show.add_argument(
        "--target", type=float, nargs=2, metavar=("X", "Y"),
        help="target position on the table, metres (default: 0.5 0)",
    )  # fmt: skip
    show.add_argument("--suite", help="take the plant parameters from this suite ...")
    show.add_argument("--scenario", help="... and this scenario of it ...")
    show.add_argument("--trial", type=int, default=0, help="... at this trial (default 0)")
    show.set_defaults(handler=_cmd_show)

    validate = commands.add_parser("validate", help="check a suite file; exit 0 or 2")
    validate.add_argument("suite", help="suite YAML file or shipped suite name")
    validate.set_defaults(handler=_cmd_validate)

    listing = commands.add_parser(
        "list", help="list perturbations, schedules, learners and shipped suites"
    )
    listing.set_defaults(handler=_cmd_list)

    report = commands.add_parser("report", help="build the adaptation report of a results dir")
    report.add_argument("results", help="results directory written by `testbed run`")
    report.add_argument("--out", help="report directory (default: RESULTS/report)")
    report.add_argument(
        "--criterion", type=float, nargs=3, metavar=("W", "RHO", "DELTA"),
        help="recovery criterion: window W in trials, relative tolerance RHO (0.25 = 25 %%), "
        "absolute tolerance DELTA in mm (default: 25 0.25 0.5)",
    )  # fmt: skip
    report.add_argument(
        "--paper", action="store_true",
        help="include the seed-paper comparison whatever the suite's name "
        "(needs learners labelled nested, nested-ff, kohonen and/or mlp)",
    )  # fmt: skip
    report.set_defaults(handler=_cmd_report)

    export = commands.add_parser("export", help="write the tidy tables of a results dir")
    export.add_argument("results", help="results directory written by `testbed run`")
    export.add_argument("--format", choices=("csv", "parquet"), default="csv",
                        help="file format (parquet needs the parquet extra: pyarrow)")  # fmt: skip
    export.add_argument("--out", help="directory for trials/cells/observations.<format> "
                        "(default: RESULTS/export)")  # fmt: skip
    export.set_defaults(handler=_cmd_export)

    compare = commands.add_parser(
        "compare", help="compare two results dirs cell by cell (paired by scenario, learner, seed)"
    )
    compare.add_argument("run_a", metavar="DIR_A", help="results directory A (the reference)")
    compare.add_argument("run_b", metavar="DIR_B", help="results directory B (differences B - A)")
    compare.add_argument("--out", help="comparison directory (default: DIR_B/comparison)")
    compare.add_argument(
        "--criterion", type=float, nargs=3, metavar=("W", "RHO", "DELTA"),
        help="recovery criterion as for `testbed report` (default: 25 0.25 0.5; DELTA in mm)",
    )  # fmt: skip
    compare.set_defaults(handler=_cmd_compare)

    replay = commands.add_parser(
        "replay", help="re-run some trials of a stored cell and write a 3-D HTML animation"
    )
    replay.add_argument("results", help="results directory written by `testbed run`")
    replay.add_argument("--scenario", required=True, help="scenario name")
    replay.add_argument("--learner", required=True, help="learner label")
    replay.add_argument("--seed", type=int, default=0, help="seed index (default 0)")
    replay.add_argument(
        "--trials", help="comma-separated trials, e.g. 149,150 "
        "(default: the trials just before and after each drift)",
    )  # fmt: skip
    replay.add_argument("--out", help="output directory (default: RESULTS/replays)")
    replay.add_argument(
        "--no-images", action="store_true", help="no wrist-camera images beside the animation"
    )
    replay.set_defaults(handler=_cmd_replay)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
