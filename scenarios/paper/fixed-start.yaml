# The convergence experiment of §6.2.3: the three fixed initial positions, at r_c = 50 m.
# The thesis runs it at r_c = 20, 40 and 60 m: add --set comm.radius=20 (40, 60).
seed: 1
area: {width: 50, height: 50}
agents:
  count: 3
  initial_positions: [[21.875, 9.375], [9.375, 15.625], [40.625, 40.625]]
sensing: {radius: 4.5}
comm: {radius: 50}
