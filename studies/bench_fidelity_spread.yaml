# Sample-to-sample spread of the discretisation error ("standard within
# 2 % of the reference"): the presets and the lean sizing on the 30 x 45 mm
# window of nine deposited piles (seeds 0-8; Phi 0.4, DH 0), each against
# its own reference (P3 on level L2) and the Richardson estimate of its P3
# levels; P2 on L2 (the reference until P3), the P2 standard used until P3
# and the first P3 standard (h_mortar 0.5) for comparison. Three piles did
# not bound the spread: the first P3 standard was +0.7..+0.9 % on piles 0-2
# and +2.28 % on pile 4 (H4's scan, studies/bench_fidelity_p3.yaml).
# The presets mesh with gmsh Delaunay without smoothing (pfcmc.fem.presets).
# Rebuild: .venv/bin/pfcmc bench studies/bench_fidelity_spread.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
friction: 0.4
drop_height: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L0, h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0}
  - {name: L1, h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0}
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: [draft, standard]
margins: []
extra:
  - {name: "P2 L2 (the reference until P3)", h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
  - {name: "P2 standard (until P3)", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, algorithm: 5,
     smoothing: 0}
  - {name: "P3 standard until hm0.35 (hm0.5)", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
cache: results/bench_fidelity/cache
mesh: {min_angle: 0.0}
