# The fault experiments of docs/faults.md as a batch: untrained episodes of both learners over
# 30 initial conditions at r_c = 50 m under link loss and delay (a list of faults.links values:
# each is one whole faults.links list), a partition and a lost UAV.
base: ../paper/rc50.yaml
mode: episodes
algos: [mcq, miq]
inits: 30
grid:
  faults.links: [[], [{loss: 0.1}], [{loss: 0.3}], [{loss: 0.5}], [{loss: 0.7}],
                 [{delay: 0.5}], [{delay: 1}], [{delay: 2}], [{delay: 5}]]
