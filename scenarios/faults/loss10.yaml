# Every link loses 10 % of its exchanges (decision views and positions for the repulsion),
# drawn per link, per decision or tick, from the seed. docs/faults.md.
seed: 1
agents: {count: 3}
comm: {radius: 50}
faults:
  links:
    - {loss: 0.1}
