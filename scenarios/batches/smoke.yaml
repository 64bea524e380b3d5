# A small batch (tests, and a first try): untrained episodes of both learners at three
# communication radii, 5 initial conditions each, in-process.
base: ../paper/rc50.yaml
mode: episodes
runner: inprocess
algos: [mcq, miq]
inits: 5
grid:
  comm.radius: [10, 30, 50]
