# Joint offsets: encoders slip, so measured = true + offset.
# The wrist follows the *measured* theta2 + theta3, so an offset on either tilts the camera
# by the sum of the two offsets, which leaves a grasp-error floor no visual servo can see
# (the goal is defined in the image): 1.8 mm per degree (h* x tilt plus the perspective of the
# 2 cm disc; benchmarks/measure_floors.py). Single
# offsets are therefore kept at 0.5-1 deg. Opposite offsets on theta2 and theta3 cancel in
# the wrist, so `counter-slip` is a large (3 deg) yet fully recoverable change of the
# learner's inputs; it and the actuator gain change come first. The gain change is learnable
# too: samples pair what was sensed with what was commanded, so an adapting learner learns the
# larger commands a weaker joint needs, while the frozen copy keeps falling short.
# (A theta1 offset alone is invisible to the learners: they neither see theta1 nor command
# it absolutely. It is therefore not a scenario here.)
# 4 scenarios x 5 learners x 8 seeds = 160 cells of 600 trials.
name: joint-offset
description: "encoder slips (3 deg opposite, <= 1 deg single) and actuator gain (160 cells)"
seed: 3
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
  - name: counter-slip
    description: "theta2 encoder +3 deg and theta3 -3 deg at trial 200 (camera stays level)"
    perturbations:
      - perturbation: {kind: joint_offset, theta2: 3.0, theta3: -3.0}
        schedule: {kind: step, at: 200}
        label: counter-offset
  - name: actuator-weakens
    description: "shoulder and elbow execute 85 % of each command from trial 200 (learnable)"
    perturbations:
      - perturbation: {kind: actuator_gain, theta2: 0.85, theta3: 0.85}
        schedule: {kind: step, at: 200}
        label: gain
  - name: elbow-slip-small
    description: "theta3 encoder slips 1 deg at trial 200 (tilts the camera: small floor)"
    perturbations:
      - perturbation: {kind: joint_offset, theta3: 1.0}
        schedule: {kind: step, at: 200}
        label: theta3-offset
  - name: shoulder-creep
    description: "theta2 encoder offset creeps to 0.5 deg between trials 150 and 450"
    perturbations:
      - perturbation: {kind: joint_offset, theta2: 0.5}
        schedule: {kind: ramp, start: 150, end: 450}
        label: theta2-offset
