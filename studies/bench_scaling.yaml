# Cost of each stage against the particle count (goal no stage worse than n^1.3).
# Windows keep the paper's 2:3 aspect (100 x 150 mm gives ~560 stones); each is deposited in a box
# of its own width, the set sized by the deposition stage's rule (box width x (floor margin 10 +
# window height + allowance 20 mm) x 0.75). Widths chosen for about 250, 500, 1,000 and 2,000
# stones in the pile with the measured mean stone area of the paper mixture (23.5 mm^2 above the
# 1.18 mm cutoff): n ~ 0.75 w (30 + 1.5 w) / 23.5.
# Every stage runs in a fresh process on one BLAS thread: CPU seconds, wall seconds, peak memory above
# an idle process. Mesh + solve at the draft preset, one frequency; mesh and solve are skipped at a size
# whose extrapolated peak memory exceeds memory_limit_GiB (the row says so).
kind: benchmark
benchmark: scaling
windows: [[63, 94.5], [93, 139.5], [135, 202.5], [195, 292.5]]
seeds: [0]
cutoff: 1.18
friction: 0.4
drop_height: 0.0
stages: [generate, deposit, measure, mesh, solve]
preset: draft
frequency: 10.0
memory_limit_GiB: 6
parallel: 4              # cases side by side up to the mesh (wall time only); solves one at a time
# the mesher's sliver gate is off here (as in bench_fem): slivers are measured, not refused
mesh: {min_angle: 0.0}
cache: results/bench_scaling/cache
