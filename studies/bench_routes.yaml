# What the paper's procedure costs against the coated-contact route: the Monte Carlo study's windows
# (full 100 x 150 mm, Phi 0.35 and 0.40, DH 0, standard preset, 4/10/16 Hz, stress fields), 3 replicates
# per friction (6 windows) per route, two workers on two cores, each route in a fresh folder (no stage
# cache), side by side in one run, twice in turn (bare, coated, coated at 0886417, then again):
#   bare    = the default: stones dropped bare, coated afterwards, the 34 um contact layer
#   coated  = the stones' contact radius is the mortar film (they rest about two films apart)
#   coated at 0886417 = the same route run by the pfcmc of 0886417 (built in a temporary worktree),
#             when it was the default: the cost the paper's procedure was to stay within 1.5x of
# Rebuild: pfcmc bench studies/bench_routes.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: runner
study: studies/monte_carlo.yaml
preset: standard
replicates: 3
jobs: [2]
rounds: 2
cases:
  - {name: bare (default), set: {deposition.film: 0.0}}
  - {name: coated contact, set: {deposition.film: 0.06}}
  - {name: coated contact at 0886417, code: 0886417, set: {deposition.film: 0.06}}
