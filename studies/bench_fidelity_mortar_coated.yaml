# The mortar triangulated outside gmsh (mesh.mesher.mortar "cdt": each mortar face the constrained
# Delaunay triangulation of its 1D nodes, the stones still meshed by gmsh) against gmsh's mortar, at the
# standard preset's sizes, on the 30 x 45 mm window of the nine coated-contact piles (stones dropped with their 0.06 mm film) of
# studies/bench_fidelity_coated_lean.yaml (seeds 0-8; Phi 0.4, DH 0), each against its own reference (P3 on
# level L2, gmsh). Every case names its sizes, so the table does not depend on what the presets hold.
# Rebuild: pfcmc bench studies/bench_fidelity_mortar_coated.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
friction: 0.4
drop_height: 0.0
film: 0.06
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: []
margins: []
extra:
  - {name: "standard sizes, gmsh mortar", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.24, short_angle: 0.5, algorithm: 5, smoothing: 0, mortar: gmsh, orders: [3]}
  - {name: "standard sizes, mortar cdt", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.24, short_angle: 0.5, algorithm: 5, smoothing: 0, mortar: cdt, orders: [3]}
  - {name: "draft sizes, mortar cdt", h_bridge: 0.32, h_mortar: 1.0, h_free: 2.0, h_stone: 8.0, grading: 2.0,
     h_min: 0.32, short_angle: 0.5, algorithm: 5, smoothing: 0, mortar: cdt, orders: [3]}
cache: results/bench_fidelity_coated_lean/cache
mesh: {min_angle: 0.0}
