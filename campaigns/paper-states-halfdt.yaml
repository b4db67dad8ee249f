# Is the downward wall's overlap numerical or physical? (issue 18, item 4; REPRODUCTION.md 5.4)
#
# At -1e-3 d/tau for 1e3 tau (1 d) in paper-states the largest overlap reached 0.122 d (12 % of d), flagged, and
# claims 26-29 stay "not decided" on that flag. Section 5.4 argues from the speeds (0.135 and 0.122 d of overlap per
# d of travel at speeds 10x apart) that the overlap is the Hookean contact's answer to the jam, not the time step's.
# The direct test is the same run at half the time step: a numerical artefact changes with dt, a physical overlap
# does not. The time step changes the pour, so this campaign pours its own packing at dt/2 (the same scene, seed
# and protocol as paper-states) and moves the wall down at -1e-3 d/tau for 1e3 tau, then relaxes.
#
# Compare: largest overlap (validity), sigma_bottom before / end of move / relaxed, base load, the pile's drop
# against paper-states_v-0.001_dz1 (dt = 4.14e-4 tau). Cost: the packing ~2x paper-states' (~20 core-min) and the
# move 4.8 M steps of 1,350 grains (~30 core-min on a quiet core).
#   granwall run campaigns/paper-states-halfdt.yaml        (interrupted: the same with --resume)
#   granwall analyze runs/paper-states-halfdt -o results/paper-states-halfdt
name: paper-states-halfdt
description: >
  paper-states' downward wall at -1e-3 d/tau for 1e3 tau (1 d) at half the time step (dt = 2.07e-4 tau, t_c/24),
  from its own packing poured at that step: whether the flagged overlaps depend on dt.

particles: {count: 1350}
container: {radius: 3.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 2.07e-4
seed: 58712

protocol:
  - {stage: fill, height: 82.0, thickness: 20.0, volume_fraction: 0.3, max_time: 600.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 80.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: -1.0e-3, distance: 1.0}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}

observe:
  thermo_every: 2.0
  profiles: {slab: 1.0, every: 2.07, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 50.0
