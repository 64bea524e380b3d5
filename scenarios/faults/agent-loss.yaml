# Agent 1 is lost 40 s into episode 0 (its process ends itself; in-process the world drops
# it): the other two complete the coverage. The cells only agent 1 knew must be covered
# again (faults.lost_cells: recover). docs/faults.md.
seed: 1
agents: {count: 3}
comm: {radius: 50}
faults:
  processes:
    - {agent: 1, kill: {episode: 0, time: 40}}
