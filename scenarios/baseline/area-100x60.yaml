# An area the thesis never used, for the sweep baseline beside the learners (docs/results.md,
# "The sweep baseline"): 100 m x 60 m, five UAVs, a 10 x 16 γ-information map (160 cells,
# T_min = 191.55 s). Every other value is the thesis' (scenarios/paper/rc50.yaml).
seed: 1
area:
  width: 100
  height: 60
agents:
  count: 5
comm:
  radius: 50
