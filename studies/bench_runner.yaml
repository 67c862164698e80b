# Samples per hour of the Monte Carlo study on this machine (2 cores), standard preset.
# Runs `replicates` replicates of each parameter set of the study (not its hundreds),
# in a fresh folder per case, so nothing comes from the stage cache.
kind: benchmark
benchmark: runner
study: studies/monte_carlo.yaml
preset: standard
replicates: 2          # per parameter set: 2 sets x 2 = 4 samples
jobs: [2]              # worker processes
