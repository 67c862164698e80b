# Samples per hour of the Monte Carlo study on this machine (2 cores), standard preset: full
# 100 x 150 mm windows, bare stones coated afterwards (the default), 4/10/16 Hz with stress fields.
# Runs `replicates` replicates of each parameter set of the study (not its hundreds): 2 sets x 2 = 4
# samples per case, every case as `pfcmc run` in a fresh process and folder (no stage cache).
# Side by side in one run, twice in turn: this checkout against earlier versions of pfcmc (`code`:
# a git revision, built in a temporary worktree):
#   b2f582d = main when bare stones coated afterwards became the default (the model of record), before
#             the throughput work: the rigid platen tied every top vertical DOF to one master in scalar
#             CSR, and the standard preset had 0.08 mm bridges (now the fine preset)
#   0886417 = main before the paper's procedure: stones dropped with their film (the coated-contact
#             route, a cheaper model with shorter bridges), run as it ran then
# Rebuild: pfcmc bench studies/bench_runner.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: runner
study: studies/monte_carlo.yaml
preset: standard
replicates: 2          # per parameter set
jobs: [2]              # worker processes
rounds: 2
cases:
  - {name: main at b2f582d, code: b2f582d}
  - {name: main at 0886417 (coated contact), code: 0886417, set: {deposition.film: 0.06}}
  - {name: this version}
