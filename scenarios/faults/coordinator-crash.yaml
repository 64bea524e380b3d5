# Training from the fixed start with a checkpoint every 10 episodes: the coordinator dies
# before episode 30. `launch --train --save DIR` stops with one line; `launch --train
# --resume DIR` continues from the checkpoint of 20 episodes and ends with the same
# Q-tables as a run that never crashed (the kill is not repeated in the resumed run).
seed: 1
area: {width: 50, height: 50}
agents:
  count: 3
  initial_positions: [[21.875, 9.375], [9.375, 15.625], [40.625, 40.625]]
comm: {radius: 50}
training: {checkpoint_every: 10}
faults:
  processes:
    - {role: coordinator, kill: {episode: 30}}
