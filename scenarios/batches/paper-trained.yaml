# Chapter 6, trained: per initial condition, train (MC-Q until its stop rule, MI-Q N_T
# episodes), then the greedy test; 100 initial conditions, r_c = 10 ... 60 m (Figures 6.3 /
# 6.4, solid curves). tools/reproduce.sh also raises c1_T to 1.6 for MC-Q at 10 m (§6.2.2),
# which a grid cannot say for one learner only: run that cell alone with
#   --set reward.c1_T=1.6 (see docs/batches.md).
base: ../paper/rc50.yaml
mode: train
algos: [mcq, miq]
inits: 100
grid:
  comm.radius: [10, 20, 30, 40, 50, 60]
