# The contact-zone model measured: what lies between two stones that touch after a bare-stone
# deposition (the paper's procedure: stones dropped bare, coated afterwards). The mesh stage leaves a
# mortar layer of thickness coating.contact_gap between them (pfcmc.microstructure.coating.contact_layer); its default,
# one binder film (34 um), is argued in pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM, not chosen from this table.
# Rows: the layer at half, one and two binder films; the meniscus radius (coating.closing) at 0 and t
# around its default t/2; for comparison, the coated-contact route (the engine's contact radius is
# the film: stones rest about 2 t apart) with its meniscus at t/2 and 0; and the default microstructure
# loaded by a uniform traction instead of the rigid platen.
# Six full 100 x 150 mm windows at the realistic friction Phi 0.35, DH 0, fine preset, 4/10/16 Hz;
# replicate r is the same aggregate set in every row (common random numbers): the ratios to the default
# row are paired.
# Run:   pfcmc run studies/contact_gap.yaml
# Table: pfcmc paper sets results/contact_gap --out results/contact_gap \
#          --reference deposition_film=0,coating_contact_gap=0.034,coating_closing=0.03,fem_top=platen \
#          --plot results/contact_gap.png
name: contact_gap
description: contact layer {17, 34, 68} um and meniscus {0, t/2, t} on bare-stone piles, and the coated-contact route
seed: 20180601
replicates: 6
mixture:
  gradation: fdot          # FDOT 2018
  cutoff: 1.18             # mm
deposition:
  friction: 0.35           # 1
  drop_height: 0.0         # mm
  box: [100.0, 300.0]      # mm
  window: [100.0, 150.0]   # mm
  film: 0.0                # mm, base: bare stones (varied below)
coating:
  thickness: 0.06          # mm, t
  contact_gap: 0.034       # mm, base (varied below)
  closing: 0.03            # mm, base t / 2 (varied below)
fem:
  preset: fine             # within 0.2 % of the converged |E*| (docs/performance.md); standard: 0.5 %
  plane: stress
  top: platen
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: false, pictures: false}
parameters:
  method: list
  sets:
    - {deposition.film: 0.0, coating.contact_gap: 0.017, coating.closing: 0.03}
    - {deposition.film: 0.0, coating.contact_gap: 0.034, coating.closing: 0.03}
    - {deposition.film: 0.0, coating.contact_gap: 0.068, coating.closing: 0.03}
    - {deposition.film: 0.0, coating.contact_gap: 0.034, coating.closing: 0.0}
    - {deposition.film: 0.0, coating.contact_gap: 0.034, coating.closing: 0.06}
    - {deposition.film: 0.06, coating.contact_gap: 0.034, coating.closing: 0.03}
    - {deposition.film: 0.06, coating.contact_gap: 0.034, coating.closing: 0.0}
    - {deposition.film: 0.0, coating.contact_gap: 0.034, coating.closing: 0.03, fem.top: traction}
