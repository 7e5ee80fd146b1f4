"""testbed: run scenario suites on the OSCAR-6 plant and write adaptation reports.

Subcommands: run, report, validate, list, show. Exit code 2 means a user error (bad file,
bad argument); 1 means some cell failed.
"""

from __future__ import annotations

import argparse
import sys

USER_ERROR = 2


def _cmd_validate(args) -> int:
    from scenarios import SuiteError, load_suite

    try:
        suite = load_suite(args.suite)
    except SuiteError as error:
        print(f"error: {error}", file=sys.stderr)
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


def _cmd_report(args) -> int:
    from reports import ReportError, build_report

    try:
        path = build_report(args.results)
    except ReportError as error:
        print(f"error: {error}", file=sys.stderr)
        return USER_ERROR
    print(f"report: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="testbed", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    validate = commands.add_parser("validate", help="check a suite file; exit 0 or 2")
    validate.add_argument("suite", help="suite YAML file or shipped suite name")
    validate.set_defaults(handler=_cmd_validate)

    listing = commands.add_parser(
        "list", help="list perturbations, schedules, learners and shipped suites"
    )
    listing.set_defaults(handler=_cmd_list)

    report = commands.add_parser("report", help="build the adaptation report of a results dir")
    report.add_argument("results", help="results directory written by `testbed run`")
    report.set_defaults(handler=_cmd_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
