# Calibration of the paper: 3 random aggregate sets x Phi {0, 0.35, 0.40, 0.70} x DH {0, 10, 15} mm
# = 36 microstructures of 100 x 150 mm, |E*| at 4, 10 and 16 Hz. Replicate r is the same aggregate set
# in every (Phi, DH) (common random numbers), as in the paper. The paper's procedure: bare stones dropped
# (deposition.film 0, the default), coated afterwards with the 60 um mortar film, a mortar layer of one
# binder film between stones that touch (coating.contact_gap, the default). Keep the (Phi, DH) whose mean
# |E*| at 10 Hz falls inside the laboratory mean +- std (1579 +- 148 MPa), then look at 4 and 16 Hz.
# Run:   pfcmc run studies/paper_calibration.yaml
# Table: pfcmc paper band results/paper_calibration --out results/paper_calibration
name: paper_calibration
description: 3 aggregate sets x 4 friction x 3 drop heights at 4/10/16 Hz (paper calibration)
seed: 20180601
replicates: 3
mixture:
  gradation: fdot          # FDOT 2018
  cutoff: 1.18             # mm, stones = retained on #16
  shape: {kind: polygon, v_min: 7, v_max: 15, r_min: 0.38, r_max: 0.6, elong: 2.6}
deposition:
  restitution: 0.3
  density: 1000.0          # kg/m^3
  box: [100.0, 300.0]      # mm, generation box
  window: [100.0, 150.0]   # mm, microstructure window
coating:
  thickness: 0.06          # mm, mortar film
fem:
  preset: fine             # within 0.2 % of the converged |E*| (docs/performance.md); standard: 0.5 %
  plane: stress
  thickness: 100.0         # mm
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: true}
parameters:
  method: grid
  values:
    deposition.friction: [0.0, 0.35, 0.40, 0.70]
    deposition.drop_height: [0.0, 10.0, 15.0]     # mm
