# The learning-quality suite, nested part (docs/development/quality.md): the seed's learner
# and its frozen copy on four small scenarios, fast camera, fixed seeds; peers.yaml runs the
# other learners on the same scenarios and seeds. `make quality` runs both and compares each
# learner x scenario figure with tests/quality/reference.json. The nested network gets more
# seeds than the peers: it is the learner whose detector this guard was built for, its
# T_rec spreads widely over seeds, and its cells are among the cheapest.
name: quality-nested
description: "learning-quality guard: the nested network on a link step, a camera change, an encoder slip and no drift"
seed: 2027
seeds: 8
trials: 400
babbling_samples: 500
babbling_move: 0.1
camera: fast
learners:
  - nested
  - {label: nested-frozen, name: nested, freeze_at_first_drift: true}
  - oracle
scenarios:
  - name: forearm-step
    description: "forearm 8 % longer at trial 150: a change of the map that grows with the reach"
    perturbations:
      - perturbation: {kind: link_wear, forearm: 1.08}
        schedule: {kind: step, at: 150}
        label: forearm
  - name: camera-refocus
    description: "focal length -10 % and the camera 6 mm sideways at trial 150: a change of the whole map"
    perturbations:
      - perturbation: {kind: camera_recalibration, focal_factor: 0.9, offset_mm: [6.0, 0.0, 0.0]}
        schedule: {kind: step, at: 150}
        label: refocus
  - name: encoder-slip
    description: "theta2 encoder +3 deg and theta3 -3 deg at trial 150: the learner's inputs shift"
    perturbations:
      - perturbation: {kind: joint_offset, theta2: 3.0, theta3: -3.0}
        schedule: {kind: step, at: 150}
        label: encoder
  - name: no-drift
    description: "the unperturbed plant: no chop, no loss of what was learnt"
    perturbations: []
