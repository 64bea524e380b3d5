# Convergence (Figures 6.4 / 6.5 of §6.2.3): T per training episode from the fixed initial
# positions at r_c = 20, 40, 60 m; each row carries its history.
base: ../paper/fixed-start.yaml
mode: curve
algos: [mcq, miq]
grid:
  comm.radius: [20, 40, 60]
