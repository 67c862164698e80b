# What the 2 % accuracy budget buys on the model of record (bare stones dropped, coated afterwards,
# the 34 um contact layer between stones that touch): sizings and orders cheaper than `standard` on
# the 30 x 45 mm window of the nine piles of studies/bench_fidelity_bare.yaml (seeds 0-8; Phi 0.4,
# DH 0), each against its own reference (P3 on level L2). On these piles the standard preset is
# within 0.11 % and draft within 0.29 % of the reference (results/bench_fidelity_bare.md): the
# bare route's short bridges are one contact layer thick and carry a smooth field, so the budget is
# mostly unspent. Cases: P2 on the earlier preset sizes, and P3/P2 with coarser bridges (h_bridge),
# boundary pieces (h_mortar, h_free) and growth 2 everywhere; the presets standard (h_bridge 0.24,
# h_mortar 0.7, h_free 1.5) and draft (0.32, 1, 2) are two of these sizings with the short-segment
# rule (mesh.sizes.short_angle 0.5), which the extra cases run without; fine is the earlier standard. Every case meshes with gmsh Delaunay without smoothing (as the
# presets), no element below h_bridge (h_min = h_bridge, as the presets).
# Rebuild: pfcmc bench studies/bench_fidelity_bare_lean.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
friction: 0.4
drop_height: 0.0
film: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: [draft, standard, fine]
margins: []
extra:
  - {name: "draft sizes P2", h_bridge: 0.08, h_mortar: 0.5, h_free: 1.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.08, algorithm: 5, smoothing: 0, orders: [2]}
  - {name: "standard sizes P2", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, h_min: 0.08, algorithm: 5, smoothing: 0, orders: [2]}
  - {name: "hm0.7 hf1.5", h_bridge: 0.08, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.08, algorithm: 5, smoothing: 0, orders: [3, 2]}
  - {name: "hm1 hf2", h_bridge: 0.08, h_mortar: 1.0, h_free: 2.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.08, algorithm: 5, smoothing: 0, orders: [3, 2]}
  - {name: "hb0.12 hm0.7 hf1.5", h_bridge: 0.12, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.12, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.12 hm0.5 hf1", h_bridge: 0.12, h_mortar: 0.5, h_free: 1.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.12, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.16 hm0.7 hf1.5", h_bridge: 0.16, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.16, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.16 hm1 hf2", h_bridge: 0.16, h_mortar: 1.0, h_free: 2.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.16, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm1.5 hf3", h_bridge: 0.08, h_mortar: 1.5, h_free: 3.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.08, algorithm: 5, smoothing: 0, orders: [3]}
cache: results/bench_fidelity_bare_lean/cache
mesh: {min_angle: 0.0}
