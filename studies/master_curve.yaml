# |E*| master curves from the microstructure: three full 100 x 150 mm windows at the realistic friction
# (Phi 0.35, DH 0: the calibration's windows of that cell, same seed and mixture, so its cache can be
# reused), at the AASHTO test temperatures and frequencies. The mortar's Prony series is given at 25 C;
# the shift factor is the example WLF law for asphalt binders (C1 = 19, C2 = 92 C, Christensen and
# Anderson 1992) referred to 25 C, an example, not a property of the paper's mortar. Every
# (temperature, frequency) is solved at its reduced frequency; each sample's sigmoid is fitted and
# stored; `pfcmc report` draws the curves and writes the design tables (CSV).
# Run:    mkdir -p results/master_curve && cp -r results/paper_calibration/cache results/master_curve/
#         pfcmc run studies/master_curve.yaml
#         pfcmc report results/master_curve
name: master_curve
description: master curves of three full windows (Phi 0.35, DH 0), AASHTO temperatures x frequencies
seed: 20180601
replicates: 3
mixture:
  gradation: fdot
  cutoff: 1.18             # mm
  shape: {kind: polygon, v_min: 7, v_max: 15, r_min: 0.38, r_max: 0.6, elong: 2.6}
deposition:
  friction: 0.35
  drop_height: 0.0         # mm
  restitution: 0.3
  density: 1000.0          # kg/m^3
  box: [100.0, 300.0]      # mm
  window: [100.0, 150.0]   # mm
coating:
  thickness: 0.06          # mm
fem:
  preset: fine             # within 0.2 % of the converged |E*| (docs/performance.md); standard: 0.5 %
  plane: stress
  thickness: 100.0         # mm
  frequencies: [0.1, 0.5, 1.0, 5.0, 10.0, 25.0]   # Hz
  temperatures: aashto     # -10, 4.4, 21.1, 37.8, 54.4 C
  shift: {model: wlf, C1: 19.0, C2: 92.0, T_ref: 25.0}
outputs: {metrics: true, modulus: true, fields: false, pictures: false}
