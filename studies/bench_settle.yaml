# What settling costs (the deposition stage's accuracy-cost table): AV, CN, ACL and FA of full-window
# piles (Table 1 sets, 100 x 300 mm box, bare stones, DH 0) deposited to 0.5, 1, 2 and 4 s of simulated
# time with the settling rule off, and once with the rule (capped at 4 s); differences to the 4 s pile
# of the same seed. Frictionless piles (Phi 0) against the realistic friction (Phi 0.35).
# Rebuild: pfcmc bench studies/bench_settle.yaml
kind: benchmark
benchmark: settle
seeds: [0, 1, 2]
frictions: [0.0, 0.35]
times: [0.5, 1.0, 2.0, 4.0]
deposit: {drop_height: 0.0}
