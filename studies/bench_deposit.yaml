# Wall and CPU time per gravimetric deposit (goal 250 stones <= 1 s, 500 stones <= 3 s on one core),
# with the overlap and settling figures. Sets from the generator (Table 1 gradation, calibrated shapes,
# 100 x 300 mm box). The window is kept low (20 mm) so that every case yields a packing; the timing covers
# the whole run (fall + settling).
# Before/after, same sets, same seeds, same process:
#   fixed dt    = one time step for the whole run from the impact speed of a fall from the top of the set
#                 (the default; Hertel-Mehlhorn pieces, spatial hash)
#   adaptive dt = deposit.engine.adaptive_dt: the step re-chosen after each speed sample from the measured
#                 fastest point speed ((1 + e) v_max + g x sample period), same displacement bound
#                 (courant x smallest width), never below the fixed step, never above sqrt(slop / g)
# Frictionless piles (the case that needs the most solver effort, and creeps to the 2 s cap) check that
# the larger steps do not let stones sink into each other: they do (core overlaps 0.06-0.12 mm against the
# 0.03 mm tolerance), so adaptive_dt is now refused for friction 0 and this last case no longer runs
# (its row in results/bench_deposit.md was measured before the guard).
# The earlier before/after (bounding-box tree -> spatial hash, Hertel-Mehlhorn vs fewest pieces) is
# in git history (commit ebff5d5, results/bench_deposit.md of that commit).
kind: benchmark
benchmark: deposit
seeds: [0, 1, 2]
deposit:
  friction: 0.4
  restitution: 0.3
  drop_height: 0.0
  box: {window: [100.0, 20.0]}
cases:
  - {name: "250 stones, fixed dt", n_particles: 250}
  - {name: "250 stones, adaptive dt", n_particles: 250, deposit: {engine: {adaptive_dt: true}}}
  - {name: "500 stones, fixed dt", n_particles: 500}
  - {name: "500 stones, adaptive dt", n_particles: 500, deposit: {engine: {adaptive_dt: true}}}
  - {name: "500 stones, frictionless, fixed dt", n_particles: 500, deposit: {friction: 0.0}}
