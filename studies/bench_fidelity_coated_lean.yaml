# The coated-contact route (stones dropped with their 0.06 mm film, deposition.film: 0.06) at the
# presets chosen on studies/bench_fidelity_bare_lean.yaml: the same nine seeds and window, each pile against its
# own reference (P3 on level L2). On this route the bridges are a film thick and carry the load
# through necks, so the discretisation error of a sizing is larger than on the bare route: which
# preset keeps a coated-contact study within the 2 % budget.
# Rebuild: pfcmc bench studies/bench_fidelity_coated_lean.yaml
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
presets: [draft, standard, fine]
margins: []
extra: []
cache: results/bench_fidelity_coated_lean/cache
mesh: {min_angle: 0.0}
