# Mesh-stage benchmark: wall/CPU time, elements and quality per 100 x 150 mm sample.
# Samples: a deposited window (pfcmc.deposit.make_packing, default generator,
# friction 0.4; deposition time not counted) and a synthetic Voronoi stone
# skeleton (pfcmc.bench.mesh.voronoi_packing): ~330 stones after 15 % voids,
# neighbour gaps U(t, 4t), faces tilted +-4 degrees. The Voronoi skeleton has
# ~10x the bridge length of a deposited window (about 2100 vs 200 mm), a
# pessimistic case for the mesher.
kind: benchmark
benchmark: mesh
sources: [deposit, voronoi]
friction: 0.4
stones: 400
samples: 1
seed: 1
film: 0.06
# deposited piles cached with the fem/fidelity benchmarks' (same make_packing call)
cache: results/bench_fidelity/cache
# min_angle gate off in every case: the smallest angle is measured, not
# refused (film_margin cuts films at grazing angles: ~0.09 deg on the deposit;
# the Voronoi skeleton reaches 0.01 deg); compare with the default gate 0.1
cases:
  - {h_bridge: 0.06, h_mortar: 0.5, h_stone: 5.0, grading: 1.0, film_margin: 0.5, min_angle: 0.0}
  - {h_bridge: 0.06, h_mortar: 0.5, h_stone: 5.0, grading: 1.0, min_angle: 0.0}
  - {h_bridge: 0.12, h_mortar: 0.5, h_stone: 5.0, grading: 1.0, bridge_layers: 1, h_min: 0.03, film_margin: 0.5, min_angle: 0.0}
  # pfcmc.presets "standard" mesh sizes (D2), default grading
  - {h_bridge: 0.028, h_mortar: 0.18, h_stone: 2.8, min_angle: 0.0}
