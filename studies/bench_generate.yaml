# Time to generate and place aggregate sets (500 particles < 0.5 s on one core).
kind: benchmark
benchmark: generate
goal_s: 0.5
repeat: 3
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
cases:
  - name: 500 polygons, generate + place (100x300 box)
    n_particles: 500
  - name: 500 polygons, generate only
    n_particles: 500
    place: false
  - name: default target area 9750 mm2 (0.65 x 100x150 window)
    target_area: 9750.0
  - name: 500 disks, generate + place (100x300 box)
    n_particles: 500
    kind: disk
