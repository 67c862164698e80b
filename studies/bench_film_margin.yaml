# What the film margin (mortar kept only within film_margin of the bridge zones
# and the loaded edges) saves and changes, at P3, on the 30 x 45 mm window of
# three deposited piles (seeds 0, 1, 2; Phi 0.4, DH 0): the standard sizing
# without margin and with margins 0.5 / 1 / 2 mm (elements, DOFs, |E*|), and
# the same margins on the finest level L2 (the margin's modelling effect with
# little discretisation error). The margin's |E*| change is a modelling
# approximation (the free coating far from the bridges dropped), not a
# discretisation error. Reference: P3 on level L2 without margin.
# Rebuild: .venv/bin/pfcmc bench studies/bench_film_margin.yaml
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
orders: [3]
reference_order: 3
presets: [standard]
margins: [0.5, 1.0, 2.0]
margin_levels: [L2]
# the standard preset's sizing (pfcmc.fem.presets) with the margins
extra:
  - {name: "standard + margin 0.5", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, film_margin: 0.5, orders: [3]}
  - {name: "standard + margin 1", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, film_margin: 1.0, orders: [3]}
  - {name: "standard + margin 2", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, film_margin: 2.0, orders: [3]}
cache: results/bench_fidelity/cache
mesh: {min_angle: 0.0}
