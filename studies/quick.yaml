# Quick look (under a minute on 2 cores): 2 random aggregate sets dropped with
# two friction coefficients into a narrow box, metrics and |E*| at 10 Hz on the
# draft mesh. Writes results/quick/quick.nc and results/quick/quick.png.
name: quick
description: 2 aggregate sets x 2 friction values, small window, draft preset
seed: 5
replicates: 2
mixture:
  gradation: fdot          # FDOT 2018 (the paper's Table 1)
  cutoff: 2.36             # mm: stones retained on #8 (fewer, coarser particles than 1.18)
deposition:
  drop_height: 0.0         # mm
  box: [50.0, 150.0]       # mm (width, height) of the generation box
  window: [50.0, 40.0]     # mm (width, height) of the microstructure window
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
