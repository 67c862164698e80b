# The mortar triangulated outside gmsh on full windows: three deposited 100 x 150 mm piles (bare stones,
# Phi 0.35, DH 0, seeds 1-3, the piles of studies/bench_mesh_presets.yaml) meshed at the standard
# preset's sizes with gmsh's mortar and with the mortar as the constrained Delaunay triangulation of its
# 1D nodes (mesh.mesher.mortar "cdt", the stones still by gmsh), and at fine (the reference |E*|); the
# wall and CPU of each part, elements, smallest angle, and the solve of 4/10/16 Hz in a fresh process.
# Every case names its sizes. Quality gate off, so every mesh is measured.
# Rebuild: pfcmc bench studies/bench_mesh_mortar.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: mesh
sources: [deposit]
friction: 0.35
samples: 3
seed: 1
frequencies: [4.0, 10.0, 16.0]
backend: auto
cache: results/bench_mesh_mortar/cache
cases:
  - {label: "standard sizes, gmsh mortar", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.24, short_angle: 0.5, algorithm: 5, smoothing: 0, mortar: gmsh, min_angle: 0.0, solve: true}
  - {label: "standard sizes, mortar cdt", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0,
     h_min: 0.24, short_angle: 0.5, algorithm: 5, smoothing: 0, mortar: cdt, min_angle: 0.0, solve: true}
  - {label: "fine (gmsh mortar)", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, h_min: 0.08, algorithm: 5, smoothing: 0, mortar: gmsh, min_angle: 0.0, solve: true}
