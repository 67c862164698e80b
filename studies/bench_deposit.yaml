# Wall and CPU time per gravimetric deposit (issue 3: goal 250 stones <= 1 s, 500 stones <= 3 s on one core),
# with the overlap and settling figures at the time step the scene chooses. Sets from the generator
# (Table 1 gradation, calibrated shapes, 100 x 300 mm box). The window is kept low (20 mm) so that every
# case yields a packing; the timing covers the whole run (fall + settling).
kind: benchmark
benchmark: deposit
seeds: [0, 1]
deposit:
  friction: 0.4
  restitution: 0.3
  drop_height: 0.0
  window: [100.0, 20.0]
cases:
  - name: 250 stones, convex pieces
    n_particles: 250
  - name: 500 stones, convex pieces
    n_particles: 500
  - name: 250 stones, hulls
    n_particles: 250
    shape_model: hull
  - name: 500 stones, hulls
    n_particles: 500
    shape_model: hull
  - name: 500 stones, hulls, frictionless
    n_particles: 500
    shape_model: hull
    friction: 0.0
