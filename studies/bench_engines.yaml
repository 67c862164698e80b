# Deposition in two 2D rigid-body engines on the same scenes: pymunk 7 (Chipmunk 7, the
# stage) and Box2D 2.3.10 (pybox2d, pfcmc/bench/box2d_scene.py). Same sets (generator, Table 1
# gradation, calibrated shapes, 100 x 300 mm box), same convex pieces, masses, pair friction and
# restitution, gravity, walls, drop, time step, velocity iterations and settling criterion; the
# film is Chipmunk's Poly radius in pymunk and built into grown fixtures in Box2D (see the module).
# Same window as studies/bench_deposit.yaml (100 x 20 mm, every case yields a packing).
# Last cases: both engines at 8 velocity iterations (Box2D's usual setting) instead of the
# scene's layer count, to separate engine cost from solver effort.
kind: benchmark
benchmark: deposit
seeds: [0, 1, 2]
deposit:
  friction: 0.4
  restitution: 0.3
  drop_height: 0.0
  box: {window: [100.0, 20.0]}
cases:
  - {name: "250 stones, pymunk", n_particles: 250, engine: pymunk}
  - {name: "250 stones, box2d", n_particles: 250, engine: box2d}
  - {name: "500 stones, pymunk", n_particles: 500, engine: pymunk}
  - {name: "500 stones, box2d", n_particles: 500, engine: box2d}
  - {name: "500 stones, pymunk, 8 iterations", n_particles: 500, engine: pymunk, deposit: {engine: {iterations: 8}}}
  - {name: "500 stones, box2d, 8 iterations", n_particles: 500, engine: box2d, deposit: {engine: {iterations: 8}}}
