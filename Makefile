# Each target creates .venv and installs the project when missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test quality quality-reference quality-breaks bench docs lint format clean mutation

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/testbed run quick --out results/quick

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -m "not slow and not quality" -q -n 2

# The learning-quality guard (docs/development/quality.md): every learner on the quality
# suite, compared with tests/quality/reference.json; a few minutes on 2 cores.
quality: $(STAMP)
	$(BIN)/python -m pytest -m quality -q tests/quality

# Rewrite the reference (and docs/measurements/quality.md) from a run of this source;
# commit both with the change that moved them.
quality-reference: $(STAMP)
	$(BIN)/python -m tests.quality reference

# Apply each deliberate bug of tests/quality/breaks.py to a copy and run the guard there
# (docs/measurements/quality-breaks.md; about half an hour).
quality-breaks: $(STAMP)
	$(BIN)/python -m tests.quality breaks

# Benchmarks that can write their table as a page under docs/measurements/ do (--markdown).
bench: $(STAMP)
	for script in benchmarks/bench_*.py; do echo "== $$script"; \
	  if grep -q add_markdown_option $$script; then page=--markdown; else page=; fi; \
	  $(BIN)/python $$script $$page || exit 1; done

# The manual, offline and strict (a broken link or reference fails); open site/index.html.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict
	@echo "manual: site/index.html"

# Mutation testing (not part of `make test`; long: see docs/development/mutation-testing.md). MUTANTS narrows the
# run to mutant names (fnmatch), e.g. MUTANTS='reports.metrics*'; MUTATION_JOBS parallel runs.
MUTANTS ?=
MUTATION_JOBS ?= 2
mutation: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,mutation]'
	HYPOTHESIS_PROFILE=mutation $(BIN)/mutmut run --max-children $(MUTATION_JOBS) $(MUTANTS)
	$(BIN)/mutmut export-cicd-stats
	$(BIN)/python -c "import json; s = json.load(open('mutants/mutmut-cicd-stats.json')); \
	killed = s['killed'] + s['timeout']; tested = killed + s['survived'] + s['no_tests'] + s['suspicious']; \
	print(f'mutation score: {killed} of {tested} killed ({100 * killed / max(tested, 1):.1f} %)', s)"
	@echo "survivors (mutmut show NAME for the diff):"
	$(BIN)/mutmut results

lint: $(STAMP)
	$(BIN)/ruff check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis results site dist
