# Whether Box2D 3 (pyb2d3, pfcmc/bench/box2d3_scene.py) makes the stage's piles: 20 full 100 x 150 mm
# windows per case (Table 1 sets sized and retried by the stage's rule, bare stones, DH 0, Phi 0.35,
# seeds 0-19), AV, CN and ACL of each Box2D 3 case against pymunk (the stage) by two-sample KS tests,
# and the deposit's CPU time in its worker. The Box2D 3 cases are the two of
# studies/bench_engines_box2d3.yaml with 8 sub-steps per step (damping ratio 10, Box2D's default,
# and 1, critical), the ones whose core overlaps came near the stage's.
# Rebuild: pfcmc bench studies/bench_packing_ks_box2d3.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: packing_ks
seeds: 20
jobs: 2
deposit: {friction: 0.35}
cases:
  - {name: pymunk (the stage)}
  - {name: "box2d3, 8 sub-steps, damping 10", engine: box2d3, engine_options: {substeps: 8, damping_ratio: 10.0}}
  - {name: "box2d3, 8 sub-steps, damping 1", engine: box2d3, engine_options: {substeps: 8, damping_ratio: 1.0}}
