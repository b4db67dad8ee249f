# Base campaign of `granwall study accuracy` (granwall/study.py, docs/accuracy.md): the reference
# settings every variant of the study changes one at a time. Small enough that the whole study
# (about a dozen variants) runs in ~half an hour of one core: 500 spheres poured over time into
# R = 3 d (pile ~15 d, height/radius ~5), the paper's contacts and time step (t_c/dt = 50),
# settle to E_k <= 1e-8 mgd, the wall moves up 1 d at 0.1 d/tau, stops, and the pile relaxes.
name: accuracy
description: >
  Reference settings of the accuracy study: 500 spheres poured into R = 3 d, paper contacts
  (kn = 2e5 mg/d, gamma_n = 50/tau, mu = mu_wall = 0.5), dt = 1e-4 tau, quiescence 1e-8 mgd;
  the side wall moves up 1 d at 0.1 d/tau, then the packing relaxes.

particles: {count: 500}
container: {radius: 3.0}
base: {thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 1.0e-4
seed: 58712

protocol:
  - {stage: fill, height: 34.0, thickness: 8.0, volume_fraction: 0.3}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 40.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: 0.1, distance: 1.0}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 20.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 2.0}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 10.0
