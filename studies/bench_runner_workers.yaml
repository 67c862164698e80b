# Whether a third worker on the two cores raises the samples per hour: while one worker's stage waits
# (process start, store, the file system), another could use the core. The Monte Carlo study's full
# 100 x 150 mm windows as in studies/bench_runner.yaml (standard preset, 4/10/16 Hz with stress fields),
# 3 replicates of each of its two parameter sets (6 samples per case), two and three workers, each as
# `pfcmc run` in a fresh process and folder, twice in turn.
# Rebuild: pfcmc bench studies/bench_runner_workers.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: runner
study: studies/monte_carlo.yaml
preset: standard
replicates: 3          # per parameter set
jobs: [2, 3]           # worker processes
rounds: 2
cases:
  - {name: this version}
