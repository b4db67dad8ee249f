# Landry & Grest, PRE 69, 031303 (2004) at the paper's own scale (issue 17): 50,000 spheres in R = 10 d.
#
# Scale. N = 50,000 monodisperse spheres (d = m = 1) in a cylinder of radius R = 10 d over the 2 d rough frozen
# base (the schema's lattice base). The pile is ~140 d tall (50,000 pi/6 d^3 / (0.59 pi 100 d^2) = 141 d), as the
# paper's. Nothing is scaled: compare every number with the paper's as it stands.
#
# Pour. As the paper: grains rain from height 180 d. fix pour inserts batches at volume fraction 0.3 into
# z = 160-180 d, so the first grains fall ~175 d onto the base (~19 d/tau) and the last ~35-40 d onto the pile's
# top. Then settle to the paper's quiescence, E_k <= 1e-8 mgd per grain.
#
# Contacts. The paper's (Hooke, kn = 2e5 mg/d, kt = 2/7 kn, gamma_n = 50/tau, gamma_t = 0, mu = mu_wall = 0.5).
# Time step dt = 4.14e-4 tau = t_c / 12 instead of the paper's 1e-4 tau: docs/accuracy.md's recommendation (1).
# What it costs in accuracy (docs/accuracy.md, four packings at R = 3-5 d against dt = 1e-4 tau): the relaxed base
# stress within +2.5 +/- 6.7 % and kappa within -8 +/- 12 %; what it saves: 4.14x fewer steps (2.7x less CPU,
# the neighbour list being rebuilt more often per step). At dt = 1e-4 tau the packing alone would take ~4 h of wall
# time on these 2 cores. The springs are NOT softened (kn = 2e4 changes the wall's share of the weight, notes).
#
# Runs, in this order (the paper's first landmarks of upward motion, then its relaxation and a slow downward wall):
#   +0.1   over 0.3 d    the minimum of Figs. 2-3 at the fast wall (~11 mg/d^2 at R = 10 d in the paper's Fig. 2)
#   +1e-2  over 0.3 d    the same landmark at the paper's Fig. 10(b)-(c) speed
#   +0.1   over 1.6 d    then relaxation: kappa against Fig. 5(a) (0.44)
#   -1e-3  for 100 tau   downward, 0.1 d of travel (Fig. 7's travel)
# Each move stops at once (the paper's stop) and relaxes to E_k <= 1e-8 mgd per grain or 60 tau.
# The sweep lists them in the order run on 21 Dec 2026 (2 ranks, -j 1): +0.1 over 0.3 d again first (the
# cheapest: so that one analysis holds the new pour and its moves), then the two whose relaxations were missing,
# then the downward wall, the longest (100 tau: ~50 min on 2 ranks here). A run's name and results do not depend
# on its place in the list.
#
# Cost (`granwall check`, 4 M atom-steps/s per core; this machine calibrates ~6.9 M and 2 ranks give ~1.9x at
# 8,000 grains): the packing ~1 h of wall time on 2 ranks, each short move ~10 min. Run and analyse, on 2 ranks:
#   granwall run campaigns/paper-r10.yaml --mpi 2          (interrupted: the same command with --resume)
#   granwall analyze runs/paper-r10 -o results/paper-r10
name: paper-r10
description: >
  Landry & Grest (2004) at the paper's size: 50,000 spheres poured from 180 d into R = 10 d, the paper's contacts
  at dt = t_c/12; the side wall moves up at 0.1 and 1e-2 d/tau over 0.3 d (the minimum of Figs. 2-3), up at
  0.1 d/tau over 1.6 d, and down at 1e-3 d/tau for 100 tau, stops, and the packing relaxes to E_k <= 1e-8 mgd.

particles: {count: 50000}
container: {radius: 10.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 180.0, thickness: 20.0, volume_fraction: 0.3, max_time: 600.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 80.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: 0.1, distance: 0.3}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 0.414, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 10.0

sweep:
  mode: zip
  axes:
    protocol.move_wall.wall_velocity: [0.1, 0.1, 1.0e-2, -1.0e-3]
    protocol.move_wall.distance:      [0.3, 1.6, 0.3,    0.1]
