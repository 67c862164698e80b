# What accuracy costs in time: the same microstructure meshed at
# halving element sizes, P1, P2 and P3, film margin (every level, read at L2);
# |E*| error against P3 on the finest level (the `reference` preset) and the
# Richardson estimate of the P3 levels (P2's own sequence is in the P2 rows:
# its finest level is 0.4-0.6 % stiff against the P3 reference although its
# own Richardson estimate puts it within 0.1 %, a pre-asymptotic sequence).
# A 30 x 45 mm sub-window (bottom-left of the sawn 100 x 150 window) of the
# paper's pile (Phi 0.4, DH 0) keeps the finest P2 level affordable on 2 cores.
kind: benchmark
benchmark: fidelity
seeds: [0]
friction: 0.4
drop_height: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
# the halving sequence (default size growth 0.5): the reference and Richardson
levels:
  - {name: L0, h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0}
  - {name: L1, h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0}
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [1, 2, 3]
reference_order: 3
presets: [draft, standard]   # reference = level L2 at P3
margins: [0.5]
# the film-margin cases run at every level: the margin's effect on |E*| is
# read at the reference level (L2) and its convergence across levels
margin_levels: [L0, L1, L2]
# off the sequence (P2 unless orders say otherwise): what each mesh choice costs and buys
extra:
  # the previous standard (sizes of L1 / sqrt 2, growth 0.5) with the previous
  # bridge rule (gap at segment midpoints: bridge ends left coarse), then the new rule
  - {name: "old std, midpoint gap", h_bridge: 0.028, h_mortar: 0.18, h_stone: 2.8, bridge_gap: midpoint}
  - {name: "old std sizes", h_bridge: 0.028, h_mortar: 0.18, h_stone: 2.8}
  - {name: "old std sizes, g1", h_bridge: 0.028, h_mortar: 0.18, h_stone: 2.8, grading: 1.0}
  - {name: "L1.4 g1", h_bridge: 0.056, h_mortar: 0.35, h_stone: 5.6, grading: 1.0}
  # standard + coarse free stone faces / neck refinement / film margin
  - {name: "std + h_free 0.5", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, h_free: 0.5}
  - {name: "std + neck 0.25", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, neck: 0.25}
  - {name: "std + margin 0.5", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, film_margin: 0.5}
  # sizing study (M1): growth away from the bridges (bridge_grading)
  # separate from the stone-interior growth (grading), coarse free faces
  - {name: "std + g2", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 2.0}
  - {name: "std + h_free 1", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, h_free: 1.0}
  - {name: "std + g2 bg0.5", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 2.0, bridge_grading: 0.5}
  - {name: "hb0.12 g2 bg0.2 hf1", h_bridge: 0.12, h_mortar: 0.25, h_stone: 4.0, grading: 2.0, bridge_grading: 0.2,
     h_free: 1.0}
  - {name: "hb0.08 g2 bg0.25 hf1", h_bridge: 0.08, h_mortar: 0.25, h_stone: 4.0, grading: 2.0, bridge_grading: 0.25,
     h_free: 1.0}
  # the proposed lean standard, with neck refinement, and with gmsh Delaunay without smoothing
  - {name: "lean: hb0.08 g2 bg0.5 hf1", h_bridge: 0.08, h_mortar: 0.25, h_stone: 4.0, grading: 2.0,
     bridge_grading: 0.5, h_free: 1.0}
  - {name: "lean + neck 0.125", h_bridge: 0.08, h_mortar: 0.25, h_stone: 4.0, grading: 2.0, bridge_grading: 0.5,
     h_free: 1.0, neck: 0.125}
  - {name: "lean, Delaunay no smoothing", h_bridge: 0.08, h_mortar: 0.25, h_stone: 4.0, grading: 2.0,
     bridge_grading: 0.5, h_free: 1.0, algorithm: 5, smoothing: 0}
  - {name: "std, Delaunay no smoothing", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, algorithm: 5,
     smoothing: 0}
  # film margin 1 mm at standard sizes: what the free coating beyond 1 mm of a bridge changes
  - {name: "std + margin 1", h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0, grading: 1.0, film_margin: 1.0}
  # P3 sizings (the presets since P3): level L0 sizes with growths 1 and 2, the
  # growth near bridges (bridge_grading), coarse free stone faces; previous P2 presets
  - {name: "P3 L0 g1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 1.0, algorithm: 5, smoothing: 0,
     orders: [3]}
  - {name: "P3 L0 g2", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, algorithm: 5, smoothing: 0,
     orders: [3]}
  - {name: "P3 L0 g2 bg1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "P3 L0 g2 hf1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, h_free: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "P3 L0 g1 hf1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 1.0, h_free: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "P3 hm0.35 g2 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "P3 L0 g2 bg1 margin 1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, film_margin: 1.0, orders: [3]}
  - {name: "P2 draft (until P3)", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 1.0, algorithm: 5,
     smoothing: 0}
cache: results/bench_fidelity/cache
# the mesher's sliver gate is off here: slivers are measured, not refused
mesh: {min_angle: 0.0}
