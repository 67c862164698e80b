# Deposition levers for throughput, judged by the piles they make: 20 full 100 x 150 mm windows per case
# (Table 1 sets sized by the stage, bare stones, DH 0, Phi 0.35, seeds 0-19), AV, CN and ACL of each
# case against the default by two-sample KS tests, and the deposit's CPU time in its worker:
#   iterations 25  = half the solver sweeps the scene rule gives a full pile (about 50)
#   hull           = each stone collides as its convex hull (mass and moment of the true outline)
#   sleeping       = Chipmunk's sleeping: a group of touching stones idle for 0.05 s (the settling
#                    window) is no longer integrated until a moving stone touches it
# Rebuild: pfcmc bench studies/bench_packing_ks_engine.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: packing_ks
seeds: 20
jobs: 2
deposit: {friction: 0.35}
cases:
  - {name: default}
  - {name: iterations 25, deposit: {engine: {iterations: 25}}}
  - {name: hull, deposit: {engine: {shape_model: hull}}}
  - {name: sleeping 0.05 s, deposit: {engine: {sleep_time: 0.05}}}
