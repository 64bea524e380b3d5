# How T and run cost grow with the fleet and the area: N = 3, 5, 10, 20 UAVs on 50 ... 200 m
# squares (zipped: one area per N), untrained episodes of both learners, 20 initial
# conditions. The rows' wall_s is the cost.
base: ../paper/rc50.yaml
mode: episodes
algos: [mcq, miq]
inits: 20
zip:
  agents.count: [3, 5, 10, 20]
  area.width: [50, 100, 150, 200]
  area.height: [50, 100, 150, 200]
