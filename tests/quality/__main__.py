"""``python -m tests.quality {check,reference,breaks}``: the learning-quality guard's commands.

* ``check``: run the quality suite and compare it with ``tests/quality/reference.json``;
  exit 1 listing every figure out of tolerance (``make quality`` runs it through pytest).
* ``reference``: run the whole suite and write the reference file and its manual page
  (``make quality-reference``); commit both with the change that moved them.
* ``breaks``: apply each deliberate bug of ``tests.quality.breaks`` to a copy of the source,
  run the guard there and write what it caught (``make quality-breaks``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from tests.quality import breaks, guard, pages


def check(args) -> int:
    reference = guard.load_reference()
    with tempfile.TemporaryDirectory(prefix="quality-") as scratch:
        out = Path(args.out) if args.out else Path(scratch)
        cells = guard.run(out, learners=args.learners, workers=args.workers, quiet=False)
    measured = guard.measure(cells, reference["levels"])
    expected = reference
    if args.learners:  # only the learners run are expected
        expected = dict(reference, figures={
            scenario: {k: v for k, v in learners.items() if k in args.learners}
            for scenario, learners in reference["figures"].items()
        })  # fmt: skip
    exact = guard.is_exact(reference)
    findings = guard.compare(measured, expected, exact=exact)
    mode = "bit for bit (same source and packages)" if exact else "within tolerances"
    print(f"quality guard: compared {mode} with {guard.REFERENCE.relative_to(guard.ROOT)}")
    for finding in findings:
        print(f"  {finding}")
    print(f"{len(findings)} finding(s)")
    if args.json:
        Path(args.json).write_text(json.dumps({"findings": [str(f) for f in findings]}))
    return 1 if findings else 0


def reference(args) -> int:
    with tempfile.TemporaryDirectory(prefix="quality-") as scratch:
        out = Path(args.out) if args.out else Path(scratch)
        cells = guard.run(out, workers=args.workers, quiet=False)
    content = guard.build_reference(cells)
    guard.REFERENCE.write_text(json.dumps(content, indent=1, sort_keys=False) + "\n")
    pages.REFERENCE_PAGE.write_text(pages.reference_page(content))
    print(f"wrote {guard.REFERENCE} and {pages.REFERENCE_PAGE}")
    return 0


def run_breaks(args) -> int:
    chosen = [b for b in breaks.BREAKS if not args.only or b.name in args.only]
    outcomes = []
    for item in chosen:
        print(f"break {item.name}: running {', '.join(item.learners)}", flush=True)
        try:
            findings = breaks.run_break(item, args.workers)
        except RuntimeError as error:  # the guard did not run: a broken break, say so
            print(f"  {error}")
            return 2
        print(f"  {len(findings)} finding(s)" + "".join(f"\n    {f}" for f in findings[:8]))
        outcomes.append({"name": item.name, "description": item.description,
                         "learners": list(item.learners), "findings": findings})  # fmt: skip
    if not args.only:
        pages.BREAKS_PAGE.write_text(pages.breaks_page(outcomes, guard.git_commit()))
        print(f"wrote {pages.BREAKS_PAGE}")
    missed = [o["name"] for o in outcomes if not o["findings"]]
    if missed:
        print(f"not caught: {', '.join(missed)}")
    return 1 if missed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tests.quality",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="command", required=True)
    helps = {
        "check": "run and compare",
        "reference": "run and rewrite the reference",
        "breaks": "apply each deliberate bug and run the guard",
    }
    for name, help_text in helps.items():
        sub = commands.add_parser(name, help=help_text)
        sub.add_argument("--workers", type=int, help="worker processes (default: one per core)")
        if name != "breaks":
            sub.add_argument("--out", help="keep the results here (default: a temporary dir)")
        if name == "check":
            sub.add_argument("--learners", nargs="+", help="run only these learner labels")
            sub.add_argument("--json", help="also write the findings to this JSON file")
        if name == "breaks":
            sub.add_argument("--only", nargs="+", help="run only these breaks (no page)")
    args = parser.parse_args(argv)
    return {"check": check, "reference": reference, "breaks": run_breaks}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
