# An area the thesis never used (issue 25, part 2; docs/results.md, "Keeping the best
# policy"): 80 m x 50 m, four UAVs from fixed starts, r_c = 30 m, seed 7. On it trained MI-Q's
# greedy test (175.5 s) is longer than the untrained episode (173.5 s). Every other value is
# the thesis' (scenarios/paper/rc50.yaml).
seed: 7
area:
  width: 80
  height: 50
agents:
  count: 4
  initial_positions: [[5, 5], [75, 45], [40, 25], [10, 40]]
sensing:
  radius: 4.5
comm:
  radius: 30
