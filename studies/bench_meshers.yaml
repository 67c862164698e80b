# gmsh against two other conforming 2D meshers on the mesh stage's own geometry and 1D mesh: three
# deposited 100 x 150 mm piles (bare stones, Phi 0.35, DH 0, seeds 1-3) at the standard preset's sizes.
# Each mesher gets the same cut planar graph and the same uniform division of every segment, and the
# stage's connectivity filter after it (pfcmc.bench.meshers):
#   gmsh      the stage (Delaunay, background field)
#   triangle  Shewchuk's Triangle through MeshPy (not free software: measured, not adoptable), sized by
#             the background field's law as a maximum area per triangle; with no angle bound (as gmsh's
#             Delaunay) and with a 10 deg bound
#   cgal      CGAL Mesh_2 through the official bindings (GPL-3.0-or-later): their only criteria are a
#             shape bound (its default, 20.6 deg) and one size bound for the whole domain (h_stone)
# Each standard-size mesh is solved at 4/10/16 Hz in a fresh process; fine (gmsh) is the reference |E*|.
# Quality gate off, so every mesh is measured. Needs `pip install meshpy cgal` beside pfcmc.
# Rebuild: pfcmc bench studies/bench_meshers.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: mesh
sources: [deposit]
friction: 0.35
samples: 3
seed: 1
frequencies: [4.0, 10.0, 16.0]
backend: auto
cache: results/bench_meshers/cache
cases:
  - {label: "gmsh, standard", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0, h_min: 0.24,
     short_angle: 0.5, algorithm: 5, smoothing: 0, min_angle: 0.0, solve: true}
  - {label: "triangle, standard sizes", mesher: triangle, h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0,
     grading: 2.0, h_min: 0.24, short_angle: 0.5, min_angle: 0.0, solve: true}
  - {label: "triangle, standard sizes, 10 deg bound", mesher: triangle, mesher_options: {min_angle: 10.0},
     h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0, h_min: 0.24, short_angle: 0.5,
     min_angle: 0.0, solve: true}
  - {label: "cgal, shape bound 0.125, size bound h_stone", mesher: cgal, h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5,
     h_stone: 8.0, grading: 2.0, h_min: 0.24, short_angle: 0.5, min_angle: 0.0}
  - {label: "gmsh, fine (reference)", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, h_min: 0.08, algorithm: 5, smoothing: 0, min_angle: 0.0, solve: true}
