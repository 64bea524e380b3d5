# Every exchange arrives 1 s late: a neighbour's map, γ points and position as of 1 s
# earlier. docs/faults.md.
seed: 1
agents: {count: 3}
comm: {radius: 50}
faults:
  links:
    - {delay: 1}
