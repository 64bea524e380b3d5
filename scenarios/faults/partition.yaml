# From 20 s to 80 s of every episode agent 0 hears nobody and nobody hears it.
seed: 1
agents: {count: 3}
comm: {radius: 50}
faults:
  partitions:
    - {groups: [[0], [1, 2]], start: 20, end: 80}
