# Where a full window's mesh time goes at the presets on the model of record: three deposited
# 100 x 150 mm piles (bare stones, Phi 0.35, DH 0, seeds 1-3), meshed at the standard preset, at the
# same sizes without the short-segment rule, and at fine (the earlier standard); the wall and CPU of each
# part (shapely geometry, gmsh setup + 1D, gmsh 2D, post), elements, smallest angle, and the solve of
# 4/10/16 Hz in a fresh process. Quality gate off, so every mesh is measured.
# Rebuild: pfcmc bench studies/bench_mesh_presets.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: mesh
sources: [deposit]
friction: 0.35
samples: 3
seed: 1
frequencies: [4.0, 10.0, 16.0]
backend: auto
cache: results/bench_mesh_presets/cache
cases:
  - {label: "standard", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0, grading: 2.0, h_min: 0.24,
     short_angle: 0.5, algorithm: 5, smoothing: 0, min_angle: 0.0, solve: true}
  - {label: "standard without the short-segment rule", h_bridge: 0.24, h_mortar: 0.7, h_free: 1.5, h_stone: 8.0,
     grading: 2.0, h_min: 0.24, algorithm: 5, smoothing: 0, min_angle: 0.0}
  - {label: "fine", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_min: 0.08, algorithm: 5, smoothing: 0, min_angle: 0.0, solve: true}
