# Validation of the paper (paper.md, "Calibration in the paper"): the (Phi, DH)
# pairs whose mean |E*| fell inside the laboratory band at 10 Hz in
# studies/paper_calibration.yaml, run again at 4, 10 and 16 Hz (lab: 1294 +- 118,
# 1579 +- 148, 1596 +- 176 MPa) with more replicates than the paper's three.
#
# Screen (03:56 UTC, 34 of the 36 calibration samples done, the last two being
# Phi 0.70 / DH 15 whose first replicate gave 565 MPa): one pair is inside the
# band at 10 Hz, Phi 0.35 / DH 0 (1549 +- 184 MPa over 3 microstructures);
# results/paper_calibration.md. It is the only set validated here.
# replicates: 12 = the calibration's 3 (same seed, mixture, box, window: same
# generate/deposit/mesh keys, so with the calibration's cache copied in only
# their 4 and 16 Hz solves are new) + 9 new microstructures, what fits in the
# ~12 minutes left before 04:10 at ~1-1.5 min per new full-window draft sample
# per worker (2 workers). Run (from the calibration's worktree, same code):
#   mkdir -p results/paper_validation && cp -r results/paper_calibration/cache results/paper_validation/
#   pfcmc run studies/paper_validation.yaml --out results/paper_validation --jobs 2
#   pfcmc paper band results/paper_validation --out results/paper_validation
# Same preset as the calibration (draft; see the comment in paper_calibration.yaml),
# so the 10 Hz values of replicates 0-2 are the calibration's, bit for bit.
name: paper_validation
description: the calibration's in-band (Phi, DH) pairs at 4, 10 and 16 Hz, more replicates (paper validation)
seed: 20180601
replicates: 12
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
  method: list             # the pairs inside the band at 10 Hz in the calibration
  sets:
    - {deposition.friction: 0.35, deposition.drop_height: 0.0}
