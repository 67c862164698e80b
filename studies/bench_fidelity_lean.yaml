# What the 2 % accuracy budget of `standard` buys in cost: P3 sizings
# cheaper than `standard`, with and without the film margin (mortar kept only
# within 0.5 mm of bridges and loaded edges), on the 30 x 45 mm window of the
# nine piles of studies/bench_fidelity_spread.yaml, each against its own
# reference (P3 on level L2 with the whole film). err_ref_pct of a margin case is
# discretisation and modelling error together (the margin makes |E*| smaller,
# the discretisation larger). Meshes: gmsh Delaunay without smoothing, growth 2
# in the stones, as the presets.
# Rebuild: .venv/bin/pfcmc bench studies/bench_fidelity_lean.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
friction: 0.4
drop_height: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: [standard]
margins: []
extra:
  - {name: "hf0.7", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.7, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hf0.7 bg1.1", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.7, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.1, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hf1", h_bridge: 0.08, h_mortar: 0.35, h_free: 1.0, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.1 hf0.7", h_bridge: 0.1, h_mortar: 0.35, h_free: 0.7, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "standard + margin 0.5", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, film_margin: 0.5, orders: [3]}
  - {name: "hf0.7 bg1.1 + margin 0.5", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.7, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.1, algorithm: 5, smoothing: 0, film_margin: 0.5, orders: [3]}
  - {name: "hf1 + margin 0.5", h_bridge: 0.08, h_mortar: 0.35, h_free: 1.0, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, film_margin: 0.5, orders: [3]}
  - {name: "hb0.1 hf1 + margin 0.5", h_bridge: 0.1, h_mortar: 0.35, h_free: 1.0, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, film_margin: 0.5, orders: [3]}
cache: results/bench_fidelity/cache
mesh: {min_angle: 0.0}
