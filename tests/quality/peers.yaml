# The learning-quality suite, peers part (docs/development/quality.md): every other learner
# of the reach task on nested.yaml's scenarios and seeds (seed k is the same plant, targets
# and babbling in both files; the oracle, the floor, runs there). River's HATR is left out: its cells cost half of the whole
# guard's CPU, its e3 stays above 4 mm, so its recovery is never measured, and its adapter
# is held by tests/learners/test_river_*.py.
name: quality-peers
description: "learning-quality guard: every other learner on the nested part's scenarios"
seed: 2027
seeds: 3
trials: 400
babbling_samples: 500
babbling_move: 0.1
camera: fast
learners:
  - nested-ff
  - kohonen
  - mlp
  - lwpr
  - ssgpr
  - xcsf
scenarios:
  - {file: nested.yaml, scenario: forearm-step}
  - {file: nested.yaml, scenario: camera-refocus}
  - {file: nested.yaml, scenario: encoder-slip}
  - {file: nested.yaml, scenario: no-drift}
