# training.keep_best (docs/results.md, "Keeping the best policy"; not in the thesis;
# issue 25): per initial condition, train without and with it, on the thesis'
# area at every r_c, and on the held-out 80 m x 50 m area (fixed starts: MI-Q's 100 runs
# differ in their run seed, MC-Q has no random draw and runs once).
#   build/uavcov batch scenarios/batches/keep-best.yaml --out out/keep-best
#   build/uavcov compare out/keep-best:training.keep_best=true out/keep-best:training.keep_best=false \
#       --by part algo comm.radius
parts:
  paper-area:
    base: ../paper/rc50.yaml
    mode: train
    algos: [mcq, miq]
    inits: 100
    grid:
      comm.radius: [10, 20, 30, 40, 50, 60]
      training.keep_best: [false, true]
  heldout-miq:
    base: ../heldout/area-80x50.yaml
    mode: train
    algos: [miq]
    inits: 100
    grid:
      training.keep_best: [false, true]
  heldout-mcq:
    base: ../heldout/area-80x50.yaml
    mode: train
    algos: [mcq]
    inits: 1
    grid:
      training.keep_best: [false, true]
