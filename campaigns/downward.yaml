# The downward wall, measured (issue 9, docs/downward.md): one poured packing per base variant,
# then the side wall moves down at two speeds over 0.1, 0.3, 1 and 3 d, stops, and the packing relaxes.
# Base variants: 'random' touching the wall (the base of granwall <= 0.2, complete at packing
# fraction 0.2), 'random' kept 1 d clear of the wall (base.wall_gap), and the dense 'lattice' base.
# 2,000 spheres in R = 4.5 d: a pile ~28 d (~6 R) tall over a 2 d base. dt = 4.14e-4 tau is
# t_c/dt = 12 (docs/accuracy.md: within about twice the one-packing scatter of dt = 1e-4 tau).
# About 25 CPU-minutes on the 2-core dev box, -j 1.
name: downward
description: >
  2,000 spheres poured into a cylinder of radius 4.5 d over three kinds of base; the side wall moves
  down by 0.1-3 d at -0.1 or -0.03 d/tau, then the packing relaxes to E_k <= 1e-8 mgd per particle.

particles: {count: 2000}
container: {radius: 4.5}
base: {thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 60.0, thickness: 20.0, volume_fraction: 0.3}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: -0.1, distance: 1.0}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 20.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 1.0}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 25.0

sweep:
  mode: zip
  axes:
    base.layout: [random, random, random, random, random, random, random, random, random, random, random, random, random, random, random, random, lattice, lattice, lattice, lattice, lattice, lattice, lattice, lattice]
    base.wall_gap: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    protocol.move_wall.wall_velocity: [-0.1, -0.1, -0.1, -0.1, -0.03, -0.03, -0.03, -0.03, -0.1, -0.1, -0.1, -0.1, -0.03, -0.03, -0.03, -0.03, -0.1, -0.1, -0.1, -0.1, -0.03, -0.03, -0.03, -0.03]
    protocol.move_wall.distance: [0.1, 0.3, 1.0, 3.0, 0.1, 0.3, 1.0, 3.0, 0.1, 0.3, 1.0, 3.0, 0.1, 0.3, 1.0, 3.0, 0.1, 0.3, 1.0, 3.0, 0.1, 0.3, 1.0, 3.0]
