# Discretisation error of the presets on the model of record (bare stones dropped, coated afterwards,
# the 34 um contact layer between stones that touch): the 30 x 45 mm window of nine deposited piles
# (seeds 0-8; Phi 0.4, DH 0), each against its own reference (P3 on level L2) and the Richardson
# estimate of its P3 levels. "thin layers refined": the sizes of fine (the earlier standard) with the earlier rule that
# refined every bridge thinner than h_bridge down to its thickness (h_min = h_bridge / 4), which
# the presets no longer do.
# Rebuild: pfcmc bench studies/bench_fidelity_bare.yaml
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8]
friction: 0.4
drop_height: 0.0
film: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L0, h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0}
  - {name: L1, h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0}
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: [draft, standard, fine]
margins: []
extra:
  - {name: "standard, thin layers refined", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0,
     grading: 2.0, bridge_grading: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
cache: results/bench_fidelity_bare/cache
mesh: {min_angle: 0.0}
