# Validation of the paper's calibration with more windows: at 4, 10 and 16 Hz (laboratory 1294 +- 118,
# 1579 +- 148, 1596 +- 176 MPa), 12 windows for each (Phi, DH) kept. The paper keeps the pairs inside the
# laboratory band at 10 Hz; with the default procedure (bare stones dropped, coated afterwards, platen)
# none of the 36 calibration windows' pairs is inside (results/paper_calibration.md), so this study takes
# the pair closest to the band, Phi 0.70 / DH 10 mm, and the paper's realistic friction at rest,
# Phi 0.35 / DH 0.
# Same seed, mixture, box and window as studies/paper_calibration.yaml: replicates 0-2 are the
# calibration's windows (copy its cache/ into this study's folder to reuse their deposits and meshes).
# Run:   mkdir -p results/paper_validation && cp -r results/paper_calibration/cache results/paper_validation/
#        pfcmc run studies/paper_validation.yaml
# Table: pfcmc paper band results/paper_validation --out results/paper_validation
name: paper_validation
description: the pair closest to the laboratory band and Phi 0.35 / DH 0, 12 windows each, 4/10/16 Hz
seed: 20180601
replicates: 12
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
  method: list
  sets:
    - {deposition.friction: 0.70, deposition.drop_height: 10.0}
    - {deposition.friction: 0.35, deposition.drop_height: 0.0}
