# Several perturbations at once, gradual and recurring, on one plant: slow forearm wear,
# a camera remounted back and forth every 150 trials, an actuator gain that wanders, and
# some sensor noise from the start. Magnitudes are of the recoverable kinds; the encoder
# offset is kept at 0.5 deg because it tilts the camera (a small floor, see joint-offset).
# 2 scenarios x 4 learners x 8 seeds = 64 cells of 800 trials.
name: compound
description: "wear ramp + recurring remount + wandering gain + noise, all at once (64 cells)"
seed: 4
seeds: 8
trials: 800
babbling_samples: 500
babbling_move: 0.1          # radians
camera: fast               # analytic camera: rendering is not what this suite studies, and the
                           # plant tests hold it to the rendered one (8 seeds fit the time budget)
learners:
  - nested
  - kohonen
  - mlp
  - oracle
scenarios:
  - name: everything
    description: "wear ramp, remount cycle, gain random walk, encoder creep, noise"
    perturbations:
      - perturbation: {kind: link_wear, forearm: 1.06, upper_arm: 1.04}
        schedule: {kind: ramp, start: 100, end: 600}
        label: wear
      - perturbation: {kind: camera_recalibration, offset_mm: [6.0, -4.0, 0.0], focal_factor: 0.95}
        schedule: {kind: cycle, start: 200, period: 300, duty: 0.5}
        label: remount
      - perturbation: {kind: actuator_gain, theta1: 0.9, theta2: 0.9, theta3: 0.9}
        schedule: {kind: random_walk, start: 150, std: 0.05, low: 0.0, high: 1.0}
        label: gain
      - perturbation: {kind: joint_offset, theta2: 0.5}
        schedule: {kind: ramp, start: 300, end: 700}
        label: shoulder-creep
      - perturbation: {kind: sensor_noise, pixel: 0.2, encoder_deg: 0.02}
        schedule: {kind: constant}
        label: noise
  - name: noise-only
    description: "the same sensor noise and nothing else (the stationary reference)"
    perturbations:
      - perturbation: {kind: sensor_noise, pixel: 0.2, encoder_deg: 0.02}
        schedule: {kind: constant}
        label: noise
