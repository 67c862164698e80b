# The paper's section-2 experiment (the paper, "The motivating experiment"):
# 3D frictionless spheres vs six planar cuts of them vs ten 2D frictionless
# disk packings. Run:  pfcmc section2 studies/section2.yaml
kind: section2
description: 3D spheres vs 2D cuts vs 2D gravimetric disks, CN and FA vs contact tolerance
seed: 2021
spheres:
  n_spheres: 406          # paper
  box: [60.0, 60.0]       # mm, paper
  # Coarse cut-off 4.75 mm, the paper's "typical" coarse aggregates: with the
  # 1.18 mm cut-off 406 spheres make a layer about 10 mm thick (one largest
  # stone), not the paper's ~70 mm tall 3D packing; with 4.75 mm they reach
  # a pile top about 60 mm (results/section2.md).
  cutoff: 4.75            # mm
  density: 1000.0         # kg/m^3, paper
  film: 0.06              # mm, contact radius (as the 2D deposition stage)
  timestep: 2.0e-4        # s
offsets: [-10.0, 0.0, 10.0]   # mm from the box centre; cuts normal to X and to Y
min_section_diameter: 0.0     # mm, every section counts
surface_margin: null          # mm below the pile top; null = largest diameter
contact_tol: [0.0, 0.01, 0.12, 0.5, 1.0]   # mm, added to 2 t; 0.01 = a few engine slops
replicates_3d: 3              # 3D packings (paper: 1); each cut six times
disks:
  n_packings: 10
  box: [60.0, 100.0]      # mm, paper's placement box
  window_height: 40.0     # mm, measured from the floor (floor_margin 0, as in 3D)
  floor_margin: 0.0
  friction: 0.0
  restitution: 0.3        # paper's DEM value
  max_time: 5.0           # s, deposition cap (frictionless piles creep)
