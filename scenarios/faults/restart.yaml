# Training from the fixed start: agent 1 is lost 30 s into episode 5 and is started again
# (a new process, an empty Q-table) for episode 8; in episodes 6 and 7 the others fly alone.
seed: 1
area: {width: 50, height: 50}
agents:
  count: 3
  initial_positions: [[21.875, 9.375], [9.375, 15.625], [40.625, 40.625]]
comm: {radius: 50}
faults:
  processes:
    - {agent: 1, kill: {episode: 5, time: 30}}
    - {agent: 1, restart: {episode: 8}}
