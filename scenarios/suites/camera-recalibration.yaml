# Camera recalibration: the wrist camera is remounted, refocused or swapped.
# Focal length and mount offsets are recoverable: the goal is physical and the robot
# knows its focal length and the target size, so the goal area A* follows the camera.
# A mount rotation tilts the optical axis and a principal point shift moves the image
# centre: the goal is defined in the image, so both leave a grasp-error floor that no
# visual servo can see (about h* x angle: 0.10 m x 0.75 deg = 1.3 mm; 1 px of shift
# = 0.9 mm). They are kept small here and placed after the recoverable changes.
# 4 scenarios x 5 learners x 8 seeds = 160 cells of 600 trials.
name: camera-recalibration
description: "refocus, mount shift, resolution change, small tilt (160 cells)"
seed: 2
seeds: 8
trials: 600
babbling_samples: 500
babbling_move: 0.1          # radians
camera: rendered
learners:
  - nested
  - {label: nested-frozen, name: nested, freeze_at_first_drift: true}
  - kohonen
  - mlp
  - oracle
scenarios:
  - name: refocus
    description: "focal length +10 % from trial 200"
    perturbations:
      - perturbation: {kind: camera_recalibration, focal_factor: 1.1}
        schedule: {kind: step, at: 200}
        label: focal
  - name: mount-shift
    description: "camera 8 mm right and 5 mm down the image on its mount from trial 200"
    perturbations:
      - perturbation: {kind: camera_recalibration, offset_mm: [8.0, 5.0, 0.0]}
        schedule: {kind: step, at: 200}
        label: mount-offset
  - name: resolution-change
    description: "128x128 -> 160x160 px camera at trial 200 (same field of view)"
    perturbations:
      - perturbation: {kind: camera_recalibration, resolution: [160, 160]}
        schedule: {kind: step, at: 200}
        label: resolution
  - name: mount-tilt-small
    description: "camera tilted 0.75 deg and principal point 0.5 px off from trial 200 (floor)"
    perturbations:
      - perturbation:
          kind: camera_recalibration
          rotation_deg: [0.75, 0.0, 0.0]
          principal_point_shift_px: [0.5, 0.0]
        schedule: {kind: step, at: 200}
        label: tilt
