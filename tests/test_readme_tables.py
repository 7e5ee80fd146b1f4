"""README tables of defaults against the code: every learner's hyperparameters, the suite keys.

Parses the markdown: under each learner's ``###`` heading (named by its first backticked
registered name) the ``| hyperparameter | default | meaning |`` table must list exactly the
constructor's hyperparameters with its defaults; the suite-keys table must give ``Suite``'s
defaults. Rows may group names (``a``, ``b``) with defaults "1, 2".
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
from pathlib import Path

import pytest

import learners
from scenarios.suite import Suite

README = (Path(__file__).parent.parent / "README.md").read_text()
CONTRACT = {"low", "high", "n_outputs", "seed"}


def _sections(level: str) -> dict[str, str]:
    """Heading text -> body, for headings of exactly ``level`` (e.g. "###")."""
    parts = re.split(rf"^({level} .*)$", README, flags=re.MULTILINE)
    return {parts[k][len(level) + 1 :]: parts[k + 1] for k in range(1, len(parts) - 1, 2)}


def _table(body: str, header: str) -> list[list[str]]:
    """Rows (cells) of the first table in ``body`` whose header row starts with ``header``."""
    lines = body.splitlines()
    for index, line in enumerate(lines):
        if line.startswith(header):
            rows = []
            for row in lines[index + 2 :]:
                if not row.startswith("|"):
                    break
                rows.append([cell.strip() for cell in row.strip("|").split("|")])
            return rows
    return []


def _value(text: str):
    text = text.strip().strip("`")
    return ast.literal_eval(text)


def _documented_defaults(rows: list[list[str]]) -> dict[str, object]:
    documented = {}
    for row in rows:
        names = re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", row[0])
        values = row[1].split(", ")
        assert len(names) == len(values), f"README row {row}: names and defaults do not pair up"
        documented.update(zip(names, map(_value, values), strict=True))
    return documented


def _learner_tables() -> dict[str, list[list[str]]]:
    """Registered learner name -> its README table (every name in the table's heading)."""
    tables = {}
    for heading, body in _sections("###").items():
        rows = _table(body, "| hyperparameter | default |")
        if rows:
            named = [n for n in re.findall(r"`([^`]+)`", heading) if n in learners.registered()]
            assert named, f"README section {heading!r} names no registered learner"
            tables.update({name: rows for name in named})
    return tables


TABLES = _learner_tables()


def test_every_registered_learner_with_hyperparameters_has_a_readme_table():
    for name in learners.registered():
        own = set(inspect.signature(learners.resolve(name)).parameters) - CONTRACT
        assert not own or name in TABLES, f"{name} has hyperparameters {sorted(own)}, no table"


@pytest.mark.parametrize("name", sorted(TABLES))
def test_readme_hyperparameter_table_matches_the_constructor_defaults(name):
    parameters = inspect.signature(learners.resolve(name)).parameters
    code = {key: p.default for key, p in parameters.items() if key not in CONTRACT}
    assert _documented_defaults(TABLES[name]) == code


def test_readme_suite_keys_table_matches_the_suite_defaults():
    rows = _table(_sections("###")["Suite files"], "| key | default |")
    documented = {row[0].strip("`"): row[1] for row in rows}
    fields = {f.name: f for f in dataclasses.fields(Suite) if f.init}
    assert set(documented) == set(fields)
    for name, field in fields.items():
        if field.default is dataclasses.MISSING:
            continue  # name (the file name), scenarios and learners: described, not literal
        text = documented[name]
        expected = field.default
        shown = text.strip("`")
        if isinstance(expected, str):
            assert shown.strip('"') == expected, (name, text)
        else:
            assert _value(shown) == expected, (name, text)
