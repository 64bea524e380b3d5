# A faulted 3-agent run for recordings (docs/recording.md, tests/test_record.cpp): a lossy
# link, a delayed one, a partition and a scripted kill, all in episode 0.
seed: 1
agents: {count: 3}
comm: {radius: 50}
faults:
  links:
    - {from: 0, to: 1, loss: 0.3}
    - {from: 2, to: 0, delay: 2.0, start: 5, end: 60}
  partitions:
    - {groups: [[0], [1, 2]], start: 30, end: 70}
  processes:
    - {agent: 2, kill: {episode: 0, time: 90}}
