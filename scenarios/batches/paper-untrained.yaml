# Chapter 6, untrained: T̄ and s² over 100 initial conditions of seed 1 for r_c = 10 ... 60 m,
# both learners' untrained policies (Figures 6.3 / 6.4, dashed curves).
#   build/uavcov batch scenarios/batches/paper-untrained.yaml --out out/paper-untrained
base: ../paper/rc50.yaml
mode: episodes
algos: [mcq, miq]
inits: 100
grid:
  comm.radius: [10, 20, 30, 40, 50, 60]
