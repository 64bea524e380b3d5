# Chapter 6 of the thesis in one batch: every table and figure.
#   build/uavcov batch scenarios/batches/paper.yaml --out out/paper
#   build/uavcov plot out/paper
# 10 minutes on the 2 cores of the development machine (docs/batches.md).
parts:
  # Figures 6.1 / 6.2: trajectories and covered area, untrained and trained, from the
  # fixed initial positions of §6.2.3 at r_c = 50 m.
  trajectories:
    base: ../paper/fixed-start.yaml
    mode: trajectory
    algos: [mcq, miq]
  # Figures 6.3 / 6.4 (dashed) and the untrained columns of the tables: T̄ and s² over the
  # 100 initial conditions of seed 1, r_c = 10 ... 60 m.
  # The classical sweep baseline (docs/model.md, not in the thesis) stands beside them.
  untrained:
    base: ../paper/rc50.yaml
    mode: episodes
    algos: [mcq, miq, sweep]
    inits: 100
    grid:
      comm.radius: [10, 20, 30, 40, 50, 60]
  # Figures 6.3 / 6.4 (solid): per initial condition, train (MC-Q until its stop rule,
  # MI-Q N_T episodes), then the greedy test. The thesis raises c1_T to 1.60 for MC-Q at
  # r_c = 10 m (§6.2.2).
  trained:
    base: ../paper/rc50.yaml
    mode: train
    algos: [mcq, miq]
    inits: 100
    grid:
      comm.radius: [10, 20, 30, 40, 50, 60]
    when:
      - {if: {algo: mcq, comm.radius: 10}, set: {reward.c1_T: 1.6}}
  # Figure 6.5 and §6.2.3: T per training episode from the fixed initial positions.
  convergence:
    base: ../paper/fixed-start.yaml
    mode: curve
    algos: [mcq, miq]
    grid:
      comm.radius: [20, 40, 60]
