# The manual: `make docs` builds it into site/ (offline, --strict); open site/index.html.
site_name: OSCAR adaptation testbed
site_description: A Drake testbed for online learners under non-stationarity in eye-in-hand hand-eye coordination.
docs_dir: docs
site_dir: site
# Pages open from disk (file://) as well as from a server.
use_directory_urls: false
strict: true
exclude_docs: |
  hooks/

theme:
  name: material
  # No web fonts: the site is built and read offline.
  font: false
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - search.highlight
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo

plugins:
  # Material's search builds its index at build time; the offline plugin also writes it as
  # a script (search/search_index.js), so search works on pages opened from disk. Nothing is
  # fetched from the network at build time or when reading.
  - search
  - offline
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            docstring_options:
              # "low, high: the input box" documents two parameters in one Args entry.
              warn_unknown_params: false
              warn_missing_types: false

extra:
  # On pages opened from disk, search runs its worker in an iframe (docs/javascripts/
  # iframe-worker.js); naming it here keeps the offline plugin from adding a CDN copy.
  polyfills:
    - javascripts/iframe-worker.js

hooks:
  # Generates reference/cli.md, learners.md, perturbations.md, schedules.md and
  # suite-files.md from the argument parser, the registries and the signatures.
  - docs/hooks/reference.py

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  # `--8<-- "examples/my_learner.py"` includes a file verbatim (paths from the repository root).
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
  - pymdownx.highlight:
      use_pygments: true

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - User guide:
      - Concepts: guide/concepts.md
      - The plant and the reach task: guide/plant-and-task.md
      - Learners: guide/learners.md
      - The nested network: guide/nested-network.md
      - Scenarios and suites: guide/scenarios-and-suites.md
      - Validation before a run: guide/validation.md
      - Running locally or on a Dask cluster: guide/running.md
      - Reports: guide/reports.md
      - Metrics, ranking and learner CPU: guide/reports-metrics.md
      - Results as data: guide/results-as-data.md
      - Comparing runs: guide/comparing-runs.md
      - Replays: guide/replays.md
      - River estimators: guide/river.md
      - Gymnasium environment: guide/gymnasium.md
  - Peer learners:
      - LWPR: learners/lwpr.md
      - I-SSGPR: learners/ssgpr.md
      - XCSF: learners/xcsf.md
  - Reference:
      - Command line: reference/cli.md
      - Learners: reference/learners.md
      - Perturbations: reference/perturbations.md
      - Schedules: reference/schedules.md
      - Suite files: reference/suite-files.md
      - Metrics: reference/metrics.md
      - Python API: reference/api.md
  - The seed-paper comparison: paper.md
  - Measurements:
      - measurements/index.md
      - Plant observation cost: measurements/plant.md
      - Reach-loop throughput: measurements/task.md
      - Runner throughput: measurements/runner.md
      - The task's samples: measurements/samples.md
      - Fast camera against rendered: measurements/camera.md
      - Servo floors: measurements/floors.md
      - The step limit: measurements/step-limit.md
      - Interval coverage: measurements/coverage.md
      - FriedmanDrift: measurements/friedman.md
      - Nested network speed: measurements/nested.md
      - Chop-down on a global change: measurements/detection.md
      - The nested network's recovery: measurements/nested-recovery.md
      - The peers suite: measurements/peers.md
      - Peer learners on streams: measurements/peers-bench.md
      - LWPR against the authors' C library: measurements/lwpr-speed.md
      - Learning-quality reference: measurements/quality.md
      - What the quality guard catches: measurements/quality-breaks.md
  - Development:
      - Design: development/design.md
      - Tests: development/tests.md
      - Mutation testing: development/mutation-testing.md
      - The learning-quality guard: development/quality.md
      - Adding a learner or a perturbation: development/extending.md
      - Decisions and what was tried: development/decisions.md
