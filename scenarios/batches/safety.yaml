# The safety layer (docs/model.md, not in the thesis): min separation, near-miss ticks and
# T̄ with and without it, both learners untrained and trained (trained with the layer on
# when it is on), 100 initial conditions of seed 1, r_c = 10 and 50 m.
#   build/uavcov batch scenarios/batches/safety.yaml --out out/safety
parts:
  untrained:
    base: ../paper/rc50.yaml
    mode: episodes
    algos: [mcq, miq]
    inits: 100
    grid:
      comm.radius: [10, 50]
      safety.enabled: [false, true]
  trained:
    base: ../paper/rc50.yaml
    mode: train
    algos: [mcq, miq]
    inits: 100
    grid:
      comm.radius: [10, 50]
      safety.enabled: [false, true]
    when:
      - {if: {algo: mcq, comm.radius: 10}, set: {reward.c1_T: 1.6}}
