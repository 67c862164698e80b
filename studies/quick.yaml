# Quick look (under a minute on 2 cores): 2 random aggregate sets dropped with
# two friction coefficients into a narrow box, metrics and |E*| at 10 Hz on the
# draft mesh. Writes results/quick/quick.nc and results/quick/quick.png.
name: quick
description: 2 aggregate sets x 2 friction values, small window, draft preset
seed: 2026
replicates: 2
mixture:
  gradation: fdot          # FDOT 2018 (paper.md Table 1)
  cutoff: 4.75             # mm: only the 'typical' coarse stones, fewer particles
deposition:
  drop_height: 0.0         # mm
  box: [40.0, 120.0]       # mm (width, height) of the generation box
  window: [40.0, 30.0]     # mm (width, height) of the microstructure window
coating:
  thickness: 0.06          # mm
fem:
  preset: draft
  plane: stress
  frequencies: [10.0]      # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: false}
parameters:
  method: grid
  values:
    deposition.friction: [0.0, 0.4]
