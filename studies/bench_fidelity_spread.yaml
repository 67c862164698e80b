# Sample-to-sample spread of the discretisation error (issue 5: "standard within
# 2 % of the reference"): the presets and the lean sizing on the 30 x 45 mm
# window of three deposited piles (seeds 0, 1, 2; Phi 0.4, DH 0), each against
# its own P2 reference (level L2) and the Richardson estimate of its P2 sequence.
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
orders: [2]
presets: [draft, standard]
margins: []
extra:
  - {name: "lean: hb0.08 g2 bg0.5 hf1, Delaunay no smoothing", h_bridge: 0.08, h_mortar: 0.25, h_stone: 4.0,
     grading: 2.0, bridge_grading: 0.5, h_free: 1.0, algorithm: 5, smoothing: 0}
cache: results/bench_fidelity/cache
mesh: {min_angle: 0.0}
