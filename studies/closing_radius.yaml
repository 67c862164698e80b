# The two modelling choices |E*| is most sensitive to, side by side:
# * coating.closing: radius of the mortar meniscus the mesh stage fills where
#   two films meet (morphological closing of the film union, only inside the
#   bridge zones, so it never joins stones farther apart than 2 t):
#   0 = bare films that touch along a line (no meniscus), t/4, t/2 (default),
#   t (a meniscus as wide as the film is thick);
# * deposition.film: the engine's contact radius: 0 = bare stones touch in
#   the DEM (their films then overlap by 2 t: a bridge at every contact),
#   t/2, t = coated stones touch film-to-film (default).
# Quick-study windows (50 x 40 mm, cut-off 2.36 mm, draft P2 mesh, 10 Hz),
# Phi 0.4 (the paper's "close to real" friction), DH 0; 6 replicates, the same
# six aggregate sets in every cell (common random numbers).
# Neither value is chosen here to match the laboratory: see results/closing_radius.md.
# Table: pfcmc paper sets results/closing_radius --out results/closing_radius --mesh-areas \
#          --reference closing=0.03,deposition_film=0.06
name: closing_radius
description: closing radius {0, t/4, t/2, t} x contact radius {0, t/2, t}, quick windows, 6 replicates
seed: 5
replicates: 6
mixture:
  gradation: fdot          # FDOT 2018 (the paper's Table 1)
  cutoff: 2.36             # mm (as studies/quick.yaml)
deposition:
  friction: 0.4            # 1
  drop_height: 0.0         # mm
  box: [50.0, 150.0]       # mm (width, height) of the generation box
  window: [50.0, 40.0]     # mm (width, height) of the microstructure window
coating:
  thickness: 0.06          # mm, t
  closing: 0.03            # mm, base value t/2 (varied below)
fem:
  preset: draft
  plane: stress
  frequencies: [10.0]      # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: false}
parameters:
  method: grid
  values:
    coating.closing: [0.0, 0.015, 0.03, 0.06]   # mm: 0, t/4, t/2, t
    deposition.film: [0.0, 0.03, 0.06]          # mm: 0, t/2, t
