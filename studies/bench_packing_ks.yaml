# Whether the engine's adaptive time step (deposition engine.adaptive_dt) changes the piles: 20 full
# 100 x 150 mm windows per case (Table 1 sets sized by the stage, 100 x 300 mm box, bare stones, DH 0,
# Phi 0.35), AV, CN and ACL of each case against the default (fixed step) by two-sample KS tests, and
# the deposit's CPU time in its worker. Same sets and seeds for every case.
# Rebuild: pfcmc bench studies/bench_packing_ks.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: packing_ks
seeds: 20
jobs: 2
deposit: {friction: 0.35}
cases:
  - {name: fixed dt (default)}
  - {name: adaptive dt, deposit: {engine: {adaptive_dt: true}}}
