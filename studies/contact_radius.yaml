# How the engine's contact radius decides |E*|: the quick
# study's two aggregate sets and two friction values, deposited with three
# contact radii: bare stones (0), half the film (0.03 mm) and the default
# coated contact (0.06 mm = the mortar film t). Coating, mesh and FEM identical.
name: contact_radius
description: quick-study samples deposited with contact radius 0, t/2 and t
seed: 5
replicates: 2
mixture:
  gradation: fdot          # FDOT 2018 (the paper's Table 1)
  cutoff: 2.36             # mm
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
    deposition.film: [0.0, 0.03, 0.06]   # mm, contact radius in the engine
