# Mesh-stage geometry ("meshing seconds or less per sample"): CPU per
# stage of what pfcmc.meshing.mesher.mesh takes from pfcmc.meshing.graph before gmsh starts
# (build_geometry; face areas; face_segments + connected_faces + subgraph;
# split_segments at h_mortar), current code against the frozen previous
# implementation (tests/reference/mesh_geometry_v0.py, commit 4872a7d), with a
# bit-identity check of every output and, since the zone-by-zone closing
# (not bit-identical), the tolerance comparison of
# pfcmc.bench.meshgeom.tolerance_failures (within_tolerance) and its measures:
# points in one graph only, max vertex displacement, linework (Hausdorff)
# distance, mortar / stone symmetric-difference areas, gap mismatches. Samples: the deposited piles 0 and 1 of
# the fem/fidelity benchmarks (friction 0.4, drop height 0; full 100 x 150 mm
# window and the fidelity study's 30 x 45 mm sub-window) and a 400-cell
# Voronoi skeleton (pfcmc.bench.mesh.voronoi_packing). One core, CPU seconds;
# the machine is shared (load_1min column). Element sizes do not enter the
# geometry, only the split: the standard preset's h_mortar 0.25 mm.
kind: benchmark
benchmark: meshgeom
sources: [deposit, voronoi]
seeds: [0, 1]
friction: 0.4
windows: [null, [30.0, 45.0]]
stones: 400
cache: results/bench_fidelity/cache
reference: tests/reference/mesh_geometry_v0.py
cases:
  - {label: "standard", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0}
  - {label: "standard + film_margin 0.5", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, film_margin: 0.5}
