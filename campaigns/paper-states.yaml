# The paper's own states of motion (issue 18, item 4): its velocities for its durations, at R = 3 d.
#
# Scale. The paper's scene scaled by R with its aspect kept (campaigns/radius.yaml's R = 3 d pour, seed 58712):
# N = 50 R^3 = 1,350 spheres, a pile ~42 d = 14 R tall, the last grains falling ~40 d, the paper's contacts at
# dt = t_c/12. R = 3 d because the paper's durations are long: 1e3 tau is 2.4 M steps, ~10 core-min here at
# 1,350 grains against ~50 at R = 5 d (7,500 grains) and ~5.6 core-hours at R = 10 d. What R = 3 d costs in
# likeness (REPRODUCTION.md 4.4): the original wall zeta is 0.25 (0.49 at R = 10 d), so compare in scaled form
# (sigma / (rho g R), travel / R) and read every verdict with the radius trend beside it.
#
# Runs, the paper's (each stops at once and relaxes to E_k <= 1e-8 mgd per grain or 60 tau), in the order run:
#   -1e-4  for 1e3 tau (0.1 d)    Fig. 7
#   +1e-2  for 1e3 tau (10 d)     Fig. 8 (the second ring, settling on relaxation)
#   -1e-3  for 1e3 tau (1 d)      Fig. 7's other velocities, the same duration
#   -1e-2  for 1e3 tau (10 d)
#   +5e-4  for 1e3 tau (0.5 d)    the slow wall's height claim (Sec. II)
#   +5e-4  over 1.6 d (3.2e3 tau) Fig. 3(b)
#   +5e-4  over 5.7 d (1.14e4 tau) Figs. 9 and 10(d), +3.3 % in height (Sec. III); ~2 core-hours
#
# Run on 21 Dec 2026 (REPRODUCTION.md 5.4): all but the 5.7 d move; -1e-2 d/tau failed after 6.3 d (LAMMPS lost a
# grain pushed through the base: the downward wall jams the Hookean pile, overlaps 0.48 d).
#
# Profiles every 2.07 tau (5,000 steps), 20 samples each: a 1e3 tau move gives ~480 profiles.
#   granwall run campaigns/paper-states.yaml              (interrupted: the same with --resume)
#   granwall analyze runs/paper-states -o results/paper-states
name: paper-states
description: >
  The paper's wall velocities for its durations at R = 3 d (1,350 spheres, the paper's pour scaled by R):
  down at 1e-4, 1e-3 and 1e-2 d/tau for 1e3 tau, up at 1e-2 d/tau for 1e3 tau and at 5e-4 d/tau for 1e3 tau,
  over 1.6 d and over 5.7 d; each stops and relaxes to E_k <= 1e-8 mgd.

particles: {count: 1350}
container: {radius: 3.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 82.0, thickness: 20.0, volume_fraction: 0.3, max_time: 600.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 80.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: -1.0e-4, distance: 0.1}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}

observe:
  thermo_every: 2.0
  profiles: {slab: 1.0, every: 2.07, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 50.0

sweep:
  mode: zip
  axes:
    protocol.move_wall.wall_velocity: [-1.0e-4, 1.0e-2, -1.0e-3, -1.0e-2, 5.0e-4, 5.0e-4, 5.0e-4]
    protocol.move_wall.distance:      [0.1,     10.0,   1.0,     10.0,    0.5,    1.6,    5.7]
