# How big must a 2D window be? The between-window scatter of |E*| against the window width, at the
# realistic friction Phi 0.35, DH 0, with the default procedure (bare stones dropped, coated afterwards).
# Each width w drops its own sets into a box w wide and 300 mm tall and saws a w x 150 mm window, as the
# paper did for w = 100 mm (box as wide as the window). 12 windows per width, fine preset, 4/10/16 Hz,
# the top loaded by a rigid platen; the 100 and 200 mm windows also with a uniform traction on the top
# (the same meshes: only their solves are new).
# Run:   pfcmc run studies/window_size.yaml
# Table: pfcmc paper windows results/window_size --out results/window_size --plot results/window_size.png
name: window_size
description: between-window CoV of |E*| against the window width (50-200 mm), Phi 0.35, DH 0, 12 windows each
seed: 20180601
replicates: 12
mixture:
  gradation: fdot          # FDOT 2018
  cutoff: 1.18             # mm
deposition:
  friction: 0.35           # 1
  drop_height: 0.0         # mm
  box: [100.0, 300.0]      # mm, base (varied below)
  window: [100.0, 150.0]   # mm, base (varied below)
coating:
  thickness: 0.06          # mm
fem:
  preset: fine             # within 0.2 % of the converged |E*| (docs/performance.md); standard: 0.5 %
  plane: stress
  top: platen
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: false}
parameters:
  method: list
  sets:
    - {deposition.box: [50.0, 300.0], deposition.window: [50.0, 150.0]}
    - {deposition.box: [100.0, 300.0], deposition.window: [100.0, 150.0]}
    - {deposition.box: [150.0, 300.0], deposition.window: [150.0, 150.0]}
    - {deposition.box: [200.0, 300.0], deposition.window: [200.0, 150.0]}
    - {deposition.box: [100.0, 300.0], deposition.window: [100.0, 150.0], fem.top: traction}
    - {deposition.box: [200.0, 300.0], deposition.window: [200.0, 150.0], fem.top: traction}
