# The thesis' simulation settings (§6.1.1, Tables 6.1-6.3) at r_c = 60 m.
# Every value but comm.radius equals uavcov's default (the default r_c is 50 m); it is spelled
# out so the file documents the experiment. `uavcov keys` lists every key.
seed: 1
area:
  width: 50         # m
  height: 50        # n; with r_s = 4.5 this gives the 8 x 8 γ-information map (3.13)
agents:
  count: 3          # N
  # initial_positions absent: drawn uniformly from the seed (see scenarios/paper/fixed-start.yaml)
sensing:
  radius: 4.5       # r_s
comm:
  radius: 60        # r_c
motion:             # Table 6.1
  dt: 0.5
  v_max: 1.0
  d: 7
  h: 0.1
  c_alpha: 0.5
  c1_gamma: 0.5
  c2_gamma: 0.8
  epsilon: 0.2
reward:             # Table 6.2 and §6.2.1
  r_ref: 64
  c_r: 1.0
  c1_T: 1.30
  c2_T: 1.07
