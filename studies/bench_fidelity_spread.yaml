# Sample-to-sample spread of the discretisation error (issue 5: "standard within
# 2 % of the reference"): the presets and the lean sizing on the 30 x 45 mm
# window of three deposited piles (seeds 0, 1, 2; Phi 0.4, DH 0), each against
# its own reference (P3 on level L2) and the Richardson estimate of its P3
# levels; the P2 levels and the P2 presets used until P3 for comparison.
# The presets mesh with gmsh Delaunay without smoothing (pfcmc.presets).
# Rebuild: .venv/bin/pfcmc bench studies/bench_fidelity_spread.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2]
friction: 0.4
drop_height: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L0, h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0}
  - {name: L1, h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0}
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [2, 3]
reference_order: 3
presets: [draft, standard]
margins: []
extra:
  - {name: "P2 draft (until P3)", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 1.0, algorithm: 5, smoothing: 0}
  - {name: "P2 standard (until P3)", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, algorithm: 5,
     smoothing: 0}
  - {name: "P3 L0 g2", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, algorithm: 5, smoothing: 0,
     orders: [3]}
cache: results/bench_fidelity/cache
mesh: {min_angle: 0.0}
