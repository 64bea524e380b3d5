# The route planner --algo route (docs/model.md, not in the thesis; issue 25) on the areas of
# scenarios/batches/baseline.yaml, on the same initial conditions (100 of seed 1):
#   build/uavcov batch scenarios/batches/planner.yaml --out out/planner
#   build/uavcov compare out/planner docs/results-data/paper --by comm.radius
# The paper's area at every r_c, with and without the safety layer; the 100 m x 60 m area at
# r_c = 20 and 50 m; and the planner's paths (initial condition 0) on both areas at r_c = 50 m.
parts:
  paper-area:
    base: ../paper/rc50.yaml
    mode: episodes
    algos: [route]
    inits: 100
    grid:
      comm.radius: [10, 20, 30, 40, 50, 60]
      safety.enabled: [false, true]
  new-area:
    base: ../baseline/area-100x60.yaml
    mode: episodes
    algos: [route]
    inits: 100
    grid:
      comm.radius: [20, 50]
  paths:
    base: ../paper/rc50.yaml
    mode: trajectory
    algos: [route]
  new-area-paths:
    base: ../baseline/area-100x60.yaml
    mode: trajectory
    algos: [route]
    set:
      comm.radius: 50
