# Wall and CPU time per gravimetric deposit (issue 3: goal 250 stones <= 1 s, 500 stones <= 3 s on one core),
# with the overlap and settling figures at the time step the scene chooses. Sets from the generator
# (Table 1 gradation, calibrated shapes, 100 x 300 mm box). The window is kept low (20 mm) so that every
# case yields a packing; the timing covers the whole run (fall + settling).
# Before/after (issue 9), same sets, same seeds, same process:
#   before  = Hertel-Mehlhorn pieces ("hm") + Chipmunk's default bounding-box tree ("tree")
#   after   = Hertel-Mehlhorn pieces + spatial hash (the defaults now)
#   min     = fewest diagonal pieces ("min") + spatial hash (measured, not adopted: no gain)
# The Hertel-Mehlhorn merge itself is the new plain-Python one in every case (same pieces as the old numpy one).
kind: benchmark
benchmark: deposit
seeds: [0, 1, 2]
deposit:
  friction: 0.4
  restitution: 0.3
  drop_height: 0.0
  window: [100.0, 20.0]
cases:
  - name: 250 stones, before (hm, tree)
    n_particles: 250
    decomposition: hm
    broadphase: tree
  - name: 250 stones, after (hm, hash)
    n_particles: 250
  - name: 250 stones, min + hash
    n_particles: 250
    decomposition: min
  - name: 500 stones, before (hm, tree)
    n_particles: 500
    decomposition: hm
    broadphase: tree
  - name: 500 stones, after (hm, hash)
    n_particles: 500
  - name: 500 stones, min + hash
    n_particles: 500
    decomposition: min
  - name: 500 stones, hulls, hash
    n_particles: 500
    shape_model: hull
  - name: 500 stones, frictionless, before (hm, tree)
    n_particles: 500
    friction: 0.0
    decomposition: hm
    broadphase: tree
  - name: 500 stones, frictionless, after (hm, hash)
    n_particles: 500
    friction: 0.0
