# Mesh-stage benchmark: wall/CPU time (CPU per part: geometry, gmsh setup +
# 1D, gmsh 2D, post-processing), elements and quality per 100 x 150 mm sample,
# and for the presets the solve of the full window at their order (DOFs, solve s,
# memory). Earlier tables (git history of results/bench_mesh.md) hold the P2-era
# comparisons of gmsh algorithms and sizings.
# Samples: a deposited window (pfcmc.deposition.engine.make_packing, default generator,
# friction 0.4; deposition time not counted) and a synthetic Voronoi stone
# skeleton (pfcmc.bench.mesh.voronoi_packing): ~330 stones after 15 % voids,
# neighbour gaps U(t, 4t), faces tilted +-4 degrees. The Voronoi skeleton has
# ~10x the bridge length of a deposited window (about 2100 vs 200 mm), a
# pessimistic case for the mesher.
kind: benchmark
benchmark: mesh
sources: [deposit, voronoi]
friction: 0.4
stones: 400
samples: 1
seed: 1
film: 0.06
frequencies: [4.0, 10.0, 16.0]
backend: auto          # PARDISO where the mkl package is installed, else SuperLU
# deposited piles cached with the fem/fidelity benchmarks' (same make_packing call)
cache: results/bench_fidelity/cache
# min_angle gate off in every case: the smallest angle is measured, not refused
cases:
  # pfcmc.fem.presets (P3; gmsh Delaunay (5) without smoothing)
  - {label: "draft", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, h_free: 1.0, algorithm: 5,
     smoothing: 0, min_angle: 0.0, sources: [deposit], solve: true}
  - {label: "standard", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, min_angle: 0.0, solve: true}
  - {label: "reference", h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0, algorithm: 5, smoothing: 0, min_angle: 0.0,
     sources: [deposit]}
  # the P2 standard used until P3 (0.04 / 0.25 / 4 mm, growth 1), solved at P2
  - {label: "P2 standard (until P3)", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, algorithm: 5,
     smoothing: 0, min_angle: 0.0, sources: [deposit], solve: true, order: 2}
  # standard + mortar only within 1 mm of the bridges and loaded edges
  - {label: "standard + film_margin 0.5", h_bridge: 0.08, h_mortar: 0.35, h_free: 0.5, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, algorithm: 5, smoothing: 0, film_margin: 0.5, min_angle: 0.0, sources: [deposit],
     solve: true}
