# Deposition of the study's full-window scene in pymunk 7 (Chipmunk 7, the stage) and in Box2D 3.1
# (pyb2d3, pfcmc/bench/box2d3_scene.py): does Box2D 3's sub-stepped soft-contact solver, built for
# large stacks, deposit the pile faster at the stage's accuracy? Same sets (generator, Table 1
# gradation, calibrated shapes, 560 bare stones in a 100 mm wide box, as a 100 x 150 mm window of
# studies/monte_carlo.yaml draws), friction 0.35, drop height 0, same convex pieces, masses,
# time step and settling rule. The Box2D 3 cases vary its two solver settings: sub-steps per step
# (its default 4, and 8) and the contact damping ratio (its default 10, and 1, critical damping).
# The window is 100 x 120 mm so that no pile is short; the window does not enter the deposit.
# Rebuild: pfcmc bench studies/bench_engines_box2d3.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: deposit
seeds: [0, 1, 2, 3, 4]
deposit:
  friction: 0.35
  drop_height: 0.0
  box: {window: [100.0, 120.0]}
cases:
  - {name: "pymunk (the stage)", n_particles: 560, engine: pymunk}
  - {name: "box2d3, 4 sub-steps, damping 10", n_particles: 560, engine: box2d3, engine_options: {substeps: 4, damping_ratio: 10.0}}
  - {name: "box2d3, 4 sub-steps, damping 1", n_particles: 560, engine: box2d3, engine_options: {substeps: 4, damping_ratio: 1.0}}
  - {name: "box2d3, 8 sub-steps, damping 10", n_particles: 560, engine: box2d3, engine_options: {substeps: 8, damping_ratio: 10.0}}
  - {name: "box2d3, 8 sub-steps, damping 1", n_particles: 560, engine: box2d3, engine_options: {substeps: 8, damping_ratio: 1.0}}
