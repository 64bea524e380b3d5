# The classical baseline --algo sweep (docs/model.md, not in the thesis) beside the learners:
#   build/uavcov batch scenarios/batches/baseline.yaml --out out/baseline
#   build/uavcov plot out/baseline
# The paper's area at every r_c, with and without the safety layer; and an area the thesis
# never used (100 m x 60 m, five UAVs) with both learners untrained and trained. 100 initial
# conditions of seed 1 everywhere; and the planner's paths (initial condition 0) on both areas
# at r_c = 50 m. (The learners on the paper's area: scenarios/batches/paper.yaml.)
parts:
  paper-area:
    base: ../paper/rc50.yaml
    mode: episodes
    algos: [sweep]
    inits: 100
    grid:
      comm.radius: [10, 20, 30, 40, 50, 60]
      safety.enabled: [false, true]
  new-area:
    base: ../baseline/area-100x60.yaml
    mode: episodes
    algos: [mcq, miq, sweep]
    inits: 100
    grid:
      comm.radius: [20, 50]
  new-area-trained:
    base: ../baseline/area-100x60.yaml
    mode: train
    algos: [mcq, miq]
    inits: 100
    grid:
      comm.radius: [20, 50]
  paths:
    base: ../paper/rc50.yaml
    mode: trajectory
    algos: [sweep]
  new-area-paths:
    base: ../baseline/area-100x60.yaml
    mode: trajectory
    algos: [sweep]
    set:
      comm.radius: 50
