# Link wear: the arm's geometry changes under the learner, abruptly and gradually.
# Fully recoverable by an adapting learner: the camera still looks straight down, only the
# map from joint angles to camera position changes.
# 3 scenarios x 5 learners x 8 seeds = 120 cells of 600 trials.
name: link-wear
description: "link lengths +5..8 %: step, slow ramp, and wear-then-repair cycle (120 cells)"
seed: 1
seeds: 8
trials: 600
babbling_samples: 500
babbling_move: 0.1          # radians
camera: fast               # analytic camera: rendering is not what this suite studies, and the
                           # plant tests hold it to the rendered one (8 seeds fit the time budget)
learners:
  - nested
  - {label: nested-frozen, name: nested, freeze_at_first_drift: true}
  - kohonen
  - mlp
  - oracle
scenarios:
  - name: forearm-step
    description: "forearm 8 % longer from trial 200"
    perturbations:
      - perturbation: {kind: link_wear, forearm: 1.08}
        schedule: {kind: step, at: 200}
        label: forearm
  - name: arm-ramp
    description: "upper arm and forearm wear linearly to +6 % between trials 150 and 450"
    perturbations:
      - perturbation: {kind: link_wear, upper_arm: 1.06, forearm: 1.06}
        schedule: {kind: ramp, start: 150, end: 450}
        label: wear
  - name: forearm-cycle
    description: "forearm alternates nominal / +7 % every 100 trials from trial 200"
    perturbations:
      - perturbation: {kind: link_wear, forearm: 1.07}
        schedule: {kind: cycle, start: 200, period: 200, duty: 0.5}
        label: forearm
