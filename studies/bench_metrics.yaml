# Time to measure a window (pfcmc.microstructure.metrics.measure_polygons): AV, contacts,
# bridges, CN/FA network, fabric. Goal: 500 aggregates in < 0.1 s.
# Synthetic Voronoi windows (pfcmc/bench/metrics.py): void 0 is a dense
# worst case (every neighbour within reach of a contact), void 0.2 leaves
# a fifth of the cells empty (AV about 20 %, as in PFC).
kind: benchmark
benchmark: metrics
n_aggregates: [100, 250, 500, 1000]
void: [0.0, 0.2]
repeats: 7
seed: 0
film: 0.06
contact_tol: 0.0
window: [0.0, 0.0, 100.0, 150.0]
# real windows: default generator + deposition (100 x 150 mm), a few minutes each
deposited_seeds: [0]
