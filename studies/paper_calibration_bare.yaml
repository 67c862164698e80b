# Sensitivity of the calibration to the engine's contact radius (issue 8): the
# same 36 microstructures as paper_calibration.yaml (same seed, aggregate sets,
# Phi, DH, coating, closing t/2, draft) deposited with contact radius 0: bare
# stones touch, and the 60 um film is added afterwards, which is the paper's own
# procedure (LMGC90 dropped bare aggregates). Chosen before running it, on the
# physical argument of results/closing_radius.md (a contact radius of t assumes
# films that never thin at a contact); not a fit: the default stays t until a
# study of both radii on full windows decides. Started 2026-12-14 and stopped (README: 2 of the first 3
# frictionless windows failed the mesh quality gate; 8-9 min per window). Runs at the current mesh
# (cache version 3), so compare it with paper_calibration.md knowing that
# draft changed (+2.2 % from reference now, about +9 % then).
# Calibration of the paper (paper.md, "Calibration in the paper"):
# 3 random aggregate sets x Phi {0, 0.35, 0.40, 0.70} x DH {0, 10, 15} mm = 36
# microstructures of 100 x 150 mm, |E*| at 10 Hz. Replicate r is the same
# aggregate set in every (Phi, DH) (common random numbers), as in the paper.
# Keep the (Phi, DH) whose |E*| falls inside the lab mean +- std (1579 +- 148 MPa).
name: paper_calibration_bare
description: the paper calibration with bare-stone deposition (contact radius 0, the paper's own DEM procedure)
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
  film: 0.0                # mm, contact radius: bare stones (paper: LMGC90 dropped bare aggregates, film added afterwards)
coating:
  thickness: 0.06          # mm, mortar film
fem:
  # draft: a full-window standard sample (1.5 M DOFs) takes > 10 min on the shared
  # 2-core machine; draft is +8.5 % above standard on the full window at 10 Hz
  # (results/bench_fem.md: 330.8 vs 304.9 MPa), small against the gap to the lab.
  preset: draft
  plane: stress
  thickness: 100.0         # mm
  frequencies: [10.0]      # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: true}
parameters:
  method: grid
  values:
    deposition.friction: [0.0, 0.35, 0.40, 0.70]
    deposition.drop_height: [0.0, 10.0, 15.0]     # mm
