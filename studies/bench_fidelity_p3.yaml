# P3 sizing study (5 s goal): the error-vs-DOF front of P3 sizings
# on the 30 x 45 mm window of three deposited piles (seeds 0, 1, 2; Phi 0.4,
# DH 0), each against its own reference (P3 on level L2), max over 4/10/16 Hz.
# Target: the fewest DOFs at <= 1.0 % on all three piles (half of the 2 %
# goal kept for the sample spread, as the presets do). Every extra case meshes
# with gmsh Delaunay without smoothing (as the presets) and solves at P3.
# Rebuild: .venv/bin/pfcmc bench studies/bench_fidelity_p3.yaml
#
# Findings (results/bench_fidelity_p3.md; DOFs: mean over the three piles):
# * The front at <= 1 % on piles 0-2: hm0.35 hf0.8 bg1.1 102.6k (max +0.93 %),
#   hm0.35 hf0.7 bg1.1 104.3k (+0.81 %), hm0.35 hf0.7 bg1 109.0k (+0.79 %),
#   hm0.35 hf0.5 bg1 115.0k (+0.75 %); the standard preset 114.5k (+0.93 %).
#   bridge_grading above 1.1 falls off a cliff on pile 0 (1.15: +1.19 %,
#   1.2: +1.97 %); grading 2 with bg 1.5-2 stays at 1.2-2.0 % (86-103k).
# * h_mortar is also the piece length of the segment split, and a piece is
#   meshed at bridge size if any part of it is within 2 t of another stone:
#   it sets how far the bridge refinement reaches past each bridge end
#   (bridge-classed boundary on pile 0: 41 / 59 / 70 / 91 mm at h_mortar
#   0.125 / 0.25 / 0.35 / 0.5). Hence the error is not monotonic in it:
#   0.25 is worse than 0.35 at fewer DOFs (too little past the bridge ends).
# * No effect: h_bridge 0.16 (= 0.08: the bridge size is the gap, <= 2 t =
#   0.12 mm, rounded down the ladder h_bridge / 2^k), h_stone 16 (= 8: growth
#   2 never reaches 8 mm in these stones). h_bridge 0.12 refines (its ladder
#   puts 0.06 on gaps 0.08-0.12 mm): more DOFs.
# * Held-out piles (same study, seeds 3-8, L2 and a few cases, not in this
#   table): the standard preset is +0.73 / +2.28 / +1.24 / +0.90 / +0.54 /
#   +0.66 %; hm0.35 hf0.5 bg1 (the standard's DOFs) max +1.27 %; hm0.35
#   hf0.7 bg1.1 max +1.65 % (-8 % DOFs); hm0.35 bg1 max +1.13 % (+8 % DOFs).
#   The only sizing measured at <= 1 % on all nine piles: hb0.12 hm0.35 bg1
#   (h_free = h_mortar), max +0.96 % (pile 4), +21 % DOFs over the standard.
#   Three piles do not bound the spread: the sizing is chosen on them, so
#   their errors are optimistic.
kind: benchmark
benchmark: fidelity
seeds: [0, 1, 2]
friction: 0.4
drop_height: 0.0
window: [30.0, 45.0]
frequencies: [4.0, 10.0, 16.0]
levels:
  - {name: L0, h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0}
  - {name: L1, h_bridge: 0.04, h_mortar: 0.25, h_stone: 4.0}
  - {name: L2, h_bridge: 0.02, h_mortar: 0.125, h_stone: 2.0}
orders: [3]
reference_order: 3
presets: [standard]
margins: []
extra:
  # growth near the bridges between the standard (1) and the stone growth (2)
  - {name: "bg1.5", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.5,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "bg2", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 2.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  # coarser bridges (film t = 0.06: a bridge is <= 2 t = 0.12 thick)
  - {name: "hb0.12 bg1", h_bridge: 0.12, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.16 bg1", h_bridge: 0.16, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.12 bg0.75", h_bridge: 0.12, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 0.75,
     algorithm: 5, smoothing: 0, orders: [3]}
  # finer mortar near the bridges, free faces at 0.5 or coarser
  - {name: "hm0.35 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.5 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.5, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.7 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 bg1.5", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.5,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.5 bg1.5", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.5,
     h_free: 0.5, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 bg2", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 2.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.25 bg2", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 2.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.25 hf0.5 bg2", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 2.0,
     h_free: 0.5, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.12 hm0.35 bg1", h_bridge: 0.12, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.12 hm0.35 hf0.5 bg1", h_bridge: 0.12, h_mortar: 0.35, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, h_free: 0.5, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hb0.12 hm0.25 hf0.5 bg2", h_bridge: 0.12, h_mortar: 0.25, h_stone: 8.0, grading: 2.0,
     bridge_grading: 2.0, h_free: 0.5, algorithm: 5, smoothing: 0, orders: [3]}
  # stone interiors: coarser cap (stones are stiff and their field smooth)
  - {name: "std hs16", h_bridge: 0.08, h_mortar: 0.5, h_stone: 16.0, grading: 2.0, bridge_grading: 1.0,
     algorithm: 5, smoothing: 0, orders: [3]}
  # free faces coarser than the standard (h_free 0.7) at the standard growth
  - {name: "std hf0.7", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  # round 2 (after the coarse scan): h_mortar (near-bridge boundary pieces and
  # the loaded edges) finer, free faces (h_free) coarser, growth near bridges 1-1.25
  - {name: "hm0.25 hf0.7 bg1", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.3 hf0.7 bg1", h_bridge: 0.08, h_mortar: 0.3, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.85 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.85, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf1 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.25 hf1 bg1", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "std hf1", h_bridge: 0.08, h_mortar: 0.5, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.7 bg1.25", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.25,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.25 hf0.7 bg1.25", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 1.25,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.25 hf1 bg1.25", h_bridge: 0.08, h_mortar: 0.25, h_stone: 8.0, grading: 2.0, bridge_grading: 1.25,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.2 hf1 bg1.25", h_bridge: 0.08, h_mortar: 0.2, h_stone: 8.0, grading: 2.0, bridge_grading: 1.25,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  # round 3: around the front (h_mortar 0.3-0.45, h_free 0.7-1, growth 0.9-1.1)
  - {name: "hm0.4 hf0.7 bg1", h_bridge: 0.08, h_mortar: 0.4, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.4 hf0.85 bg1", h_bridge: 0.08, h_mortar: 0.4, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.85, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.4 hf1 bg1", h_bridge: 0.08, h_mortar: 0.4, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.45 hf0.7 bg1", h_bridge: 0.08, h_mortar: 0.45, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.3 hf0.85 bg1", h_bridge: 0.08, h_mortar: 0.3, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.85, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.75 bg1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.0,
     h_free: 0.75, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.7 bg1.1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.1,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.85 bg0.9", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 0.9,
     h_free: 0.85, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf1 bg1 g1.5", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 1.5, bridge_grading: 1.0,
     h_free: 1.0, algorithm: 5, smoothing: 0, orders: [3]}
  # the same sizing meshed by Frontal-Delaunay with one smoothing pass (gmsh default): fewer elements
  - {name: "hm0.35 hf0.85 bg1 alg6", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0,
     bridge_grading: 1.0, h_free: 0.85, algorithm: 6, smoothing: 1, orders: [3]}
  # round 4: growth near the bridges 1.1-1.2 at h_mortar 0.35-0.4, h_free 0.6-0.8
  - {name: "hm0.35 hf0.7 bg1.15", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.15,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.7 bg1.2", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.2,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.8 bg1.1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.1,
     h_free: 0.8, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.4 hf0.7 bg1.1", h_bridge: 0.08, h_mortar: 0.4, h_stone: 8.0, grading: 2.0, bridge_grading: 1.1,
     h_free: 0.7, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.6 bg1.2", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.2,
     h_free: 0.6, algorithm: 5, smoothing: 0, orders: [3]}
  - {name: "hm0.35 hf0.6 bg1.1", h_bridge: 0.08, h_mortar: 0.35, h_stone: 8.0, grading: 2.0, bridge_grading: 1.1,
     h_free: 0.6, algorithm: 5, smoothing: 0, orders: [3]}
cache: /tmp/h4/cache
# the mesher's sliver gate is off here: slivers are measured, not refused
mesh: {min_angle: 0.0}
