# Monte Carlo study: hundreds of random microstructures at the realistic
# inter-particle friction (Phi 0.35-0.40, Mitchell and Soga 2005) dropped from
# DH = 0, for the probability distribution of |E*| and of the microstructure
# metrics (reliability-based design). Each replicate is a fresh aggregate set;
# replicate r is the same set in both parameter sets (common random numbers,
# so the friction effect is estimated on paired samples).
name: monte_carlo
description: 200 replicates x 2 friction values, |E*| at 4, 10, 16 Hz, standard preset
seed: 424242
replicates: 200
mixture:
  gradation: fdot
  cutoff: 1.18             # mm
deposition:
  drop_height: 0.0         # mm
  box: [100.0, 300.0]      # mm
  window: [100.0, 150.0]   # mm
coating:
  thickness: 0.06          # mm
fem:
  preset: standard
  plane: stress
  frequencies: [4.0, 10.0, 16.0]   # Hz
outputs: {metrics: true, modulus: true, fields: true, pictures: false}
parameters:
  method: list
  sets:
    - {deposition.friction: 0.35}
    - {deposition.friction: 0.40}
