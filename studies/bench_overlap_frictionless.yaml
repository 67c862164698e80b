# The known limitation of frictionless bare piles: how deep their stones overlap, and whether more solver
# sweeps remove it. 6 full 100 x 150 mm windows per case (Table 1 sets sized by the stage, bare stones,
# DH 0, Phi 0, seeds 0-5): the scene rule's sweeps (about 56 here) against 100, the rule's cap. The
# column max_overlap_mm is each pile's deepest core overlap (the engine reports the same penetration).
# Rebuild: pfcmc bench studies/bench_overlap_frictionless.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: packing_ks
seeds: 6
jobs: 2
deposit: {friction: 0.0}
cases:
  - {name: default sweeps}
  - {name: 100 sweeps, deposit: {engine: {iterations: 100}}}
