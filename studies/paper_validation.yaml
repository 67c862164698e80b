# Validation of the paper (paper.md, "Calibration in the paper"): the (Phi, DH)
# pairs whose mean |E*| fell inside the laboratory band at 10 Hz in
# studies/paper_calibration.yaml, run again at 4, 10 and 16 Hz (lab: 1294 +- 118,
# 1579 +- 148, 1596 +- 176 MPa) with more replicates than the paper's three.
#
# State when this file was written (03:15 UTC, engineer P): the calibration was
# still running (1 of 36 samples done; ~3-4 min wall per full-window draft sample
# with PARDISO on the shared 2-core machine, ~2 h for the 36), so no pair had
# been screened yet and this file still lists the whole grid. To use it:
#   1. pfcmc paper band results/paper_calibration --out results/paper_calibration
#      lists the pairs "inside" at 10 Hz (or, if none is, the closest one,
#      marked "closest": then say so wherever the validation is quoted);
#   2. replace the grid below by `method: list` with those pairs, e.g.
#        parameters: {method: list, sets: [{deposition.friction: 0.35, deposition.drop_height: 10.0}]}
#   3. raise `replicates` to what fits: replicates 0-2 are the calibration's
#      own microstructures (same seed, mixture, box and window: same generate,
#      deposit and mesh keys, so with the calibration's cache copied in
#      (`mkdir -p results/paper_validation && cp -rl results/paper_calibration/cache results/paper_validation/`)
#      only their 4 and 16 Hz solves are new); every further replicate costs a
#      deposit (~100 s), a mesh (~55 s) and three solves (draft, ~1 M DOFs);
#   4. pfcmc run studies/paper_validation.yaml --jobs 2   (from a clean worktree of a commit)
#      pfcmc paper band results/paper_validation --out results/paper_validation
# Same preset as the calibration (draft; see the comment in paper_calibration.yaml),
# so the 10 Hz values of replicates 0-2 are the calibration's, bit for bit.
name: paper_validation
description: the calibration's in-band (Phi, DH) pairs at 4, 10 and 16 Hz, more replicates (paper validation)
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
  preset: draft            # as paper_calibration.yaml
  plane: stress
  thickness: 100.0         # mm
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: true}
parameters:
  method: grid             # to be replaced by the in-band pairs (step 2 above)
  values:
    deposition.friction: [0.0, 0.35, 0.40, 0.70]
    deposition.drop_height: [0.0, 10.0, 15.0]     # mm
