# The full study of Landry & Grest, PRE 69, 031303 (2004): one packing of 50,000 spheres poured
# from 180 d into R = 10 d, then the side wall moves up or down at 1e-1 ... 1e-5 d/tau for
# t_s = 1e3 tau (5e-4 d/tau for 1.14e4 tau, as in Figs. 3b, 5b, 6, 9), stops, and the packing
# relaxes to E_k <= 1e-8 mgd per particle. Far beyond a laptop: see README "On a cluster".
name: vsweep
description: Wall-velocity sweep of the paper, up and down, from one poured packing.

particles: {count: 50000}
container: {radius: 10.0}
base: {thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 1.0e-4

protocol:
  - {stage: fill, height: 180.0, thickness: 10.0, volume_fraction: 0.3, max_time: 5000}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 500}
  - {stage: move_wall, wall_velocity: 1.0e-2, time: 1000}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 200}

observe:
  thermo_every: 5.0
  profiles: {slab: 1.0, every: 100.0}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 100.0

sweep:
  mode: zip
  axes:
    protocol.move_wall.wall_velocity: [1.0e-1, 1.0e-2, 1.0e-3, 5.0e-4, 1.0e-4, 1.0e-5,
                                       -1.0e-1, -1.0e-2, -1.0e-3, -1.0e-4, -1.0e-5]
    protocol.move_wall.time: [1000, 1000, 1000, 11400, 1000, 1000,
                              1000, 1000, 1000, 1000, 1000]
