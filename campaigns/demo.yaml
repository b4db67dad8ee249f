# granwall demo: a small version of Landry & Grest's study that runs in minutes on 2 cores.
# One poured packing (1,000 spheres in R = 3 d, a pile ~35 d tall, the paper's contacts and time step), then
# the side wall moves up or down by 1 d at two speeds, stops, and the packing relaxes.
name: demo
description: >
  1,000 spheres poured into a cylinder of radius 3 d; the side wall moves 1 d up or down at
  0.1 or 0.05 d/tau, then the packing relaxes to E_k <= 1e-8 mgd per particle.

particles: {count: 1000}
container: {radius: 3.0}
base: {thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 1.0e-4
seed: 58712

protocol:
  - {stage: fill, height: 70.0, thickness: 16.0, volume_fraction: 0.3}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 40.0}
  - {stage: move_wall, wall_velocity: 0.1, distance: 1.0}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 30.0}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 2.0}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 5.0

sweep:
  mode: product
  axes:
    protocol.move_wall.wall_velocity: [0.1, -0.1, 0.05, -0.05]
