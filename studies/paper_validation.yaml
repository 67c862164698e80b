# Validation of the paper: the calibration grid at 4, 10 and 16 Hz (lab: 1294, 1579, 1596 MPa).
# The paper confirmed only the (Phi, DH) pairs that passed at 10 Hz; replace the
# grid by `method: list` with those pairs once the calibration is in. Same seed
# and mixture as paper_calibration.yaml, so the aggregate sets are the same; run
# it with `--out results/paper_calibration` to reuse that study's deposits and
# meshes from its stage cache (only the 4 and 16 Hz solves are new).
name: paper_validation
description: 3 aggregate sets x 4 friction x 3 drop heights at 4, 10 and 16 Hz (paper validation)
seed: 20180601
replicates: 3
mixture:
  gradation: fdot          # FDOT 2018 table of paper.md
  cutoff: 1.18             # mm, stones = retained on #16
  shape: {kind: polygon, v_min: 7, v_max: 15, r_min: 0.38, r_max: 0.6, elong: 2.6}
deposition:
  restitution: 0.3
  density: 1000.0          # kg/m^3
  box: [100.0, 300.0]      # mm, generation box
  window: [100.0, 150.0]   # mm, microstructure window
  film: 0.06               # mm, contact radius
coating:
  thickness: 0.06          # mm, mortar film
fem:
  preset: standard
  plane: stress
  thickness: 100.0         # mm
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: true}
parameters:
  method: grid
  values:
    deposition.friction: [0.0, 0.35, 0.40, 0.70]
    deposition.drop_height: [0.0, 10.0, 15.0]     # mm
