# Landry & Grest, PRE 69, 031303 (2004) at reduced scale (issue 10; REPRODUCTION.md says what each run is for).
#
# Scale. N = 7,500 spheres in R = 5 d (the paper: 50,000 in R = 10 d). The pile is ~85 d tall over the 2 d base
# (7,500 pi/6 d^3 / (0.59 pi 25 d^2); the paper's is ~140 d): with the Vanel-Clement hydrostatic length
# a ~ 16 d seen at R = 5 d (issue 10) and a Janssen length l = R / (2 kappa mu_w) ~ 11 d for the paper's kappa = 0.44,
# that is ~5 a or ~7 l deep, so the middle of the pile lies below the hydrostatic top layer. Stresses and lengths
# scale with R (sigma_sat ~ rho g l, l ~ R): compare sigma_sat / (rho g R), a / R, l / R and kappa with the paper.
#
# Pour. Over time, as the paper does: fix pour inserts batches at volume fraction 0.3 into z = 110-130 d, so the
# first grains fall ~128 d onto the base (16 d/tau; the paper's 180 d pour: 19 d/tau) and the last ~40 d onto the
# pile's top (the paper: 180 - 140 = 40 d). Then settle to the paper's quiescence, E_k <= 1e-8 mgd per grain.
#
# Contacts. The paper's (Hooke, kn = 2e5 mg/d, kt = 2/7 kn, gamma_n = 50/tau, gamma_t = 0, mu = mu_wall = 0.5) at
# dt = 4.14e-4 tau = t_c / 12: docs/accuracy.md's recommendation (1): 2.7x less CPU than dt = 1e-4 tau; over four
# packings the relaxed base stress was within +2.5 +/- 6.7 % and kappa within -8 +/- 12 % of dt = 1e-4 tau. The
# springs are NOT softened (recommendation 2: kn = 2e4 shifts kappa by +21 +/- 8 % and the wall load by +10 pp).
# `granwall check` warns "only 12 steps per contact"; docs/accuracy.md measured that 12 is enough for these
# observables. One state point runs at the paper's dt = 1e-4 tau (t_c/dt = 50), the last of the sweep.
#
# Base. The schema's default lattice base, 2 d thick, its rim ring touching the wall as the paper's base does, and
# no gap (docs/downward.md, issue 9: a base.wall_gap puts a third of the weight on the flat floor; the downward
# wall's extra load comes from the wall's friction and the contact stiffness, not from the base). Expect the
# downward runs to be flagged (overlaps > 1 % of d there at R = 4.5 d). A change of the base changes the packing.
#
# Runs (zip sweep below; velocities in d/tau, travels in d; the paper's landmarks are dz = 0.3 d, the minimum of the
# saturation stress, 1.6 d, where it rises again, and 5-5.7 d, Figs. 3(b) and 10(b)):
#   up   +0.1    over 0.3, 1.6, 5      fast wall; Figs. 2, 4(a), 5(a), 8
#   up   +1e-2   over 0.3, 1.6, 5      the paper's Fig. 10(b)-(c) speed; 5 d is Fig. 10(b)'s travel
#   up   +5e-4   over 0.3              the paper's Fig. 10(d) speed (and Figs. 3(b), 5(b), 9), as far as the budget goes
#   up   +1e-3   over 0.3              the paper's boundary between fast and slow walls (Fig. 4: v_s >= 1e-3 rearranges)
#   down -0.1, -1e-2 over 1.6; -1e-3 over 0.1 (the paper's Fig. 7 travel: -1e-4 d/tau for 1e3 tau = 0.1 d)
#   up   +0.1    over 1.6 at dt = 1e-4 tau: the paper's time step (its own packing: granwall keys a packing by its
#                timestep; the same seed and pour, so it is also the original packing at the paper's dt)
# Every run at dt = 4.14e-4 tau starts from the one shared packing. Profiles during the movement every 0.414 tau
# (0.04 d of travel at 0.1 d/tau), each the mean of 20 evaluations spread over its whole interval
# (observe.profiles.samples): 0.414 tau is 1,000 steps of 4.14e-4 tau (20 x 50) and 4,140 of 1e-4 tau (20 x 207).
# (granwall spaces the samples by a divisor of the interval's steps: 0.5 tau = 1,208 steps would average only the
# last 160 steps, 8 apart.)
#
# Cost (granwall's cost model at 4 M atom-steps/s per core, benchmarks/README.md; N + 10 % for the base): ~5 s per
# tau for 8,250 atoms at dt = 4.14e-4 tau (2,415 steps per tau), ~21 s per tau at dt = 1e-4 tau. `check` counts quiescence stages at their caps;
# with ~20 tau of relaxation (not the 30 tau cap) and ~30 tau of settling the expected times are:
#   packing (dt 4.14e-4): ~105 tau pour + ~30 tau settle ~ 11 min       packing (dt 1e-4): ~46 min, on the other core
#   +5e-4 x 0.3: ~52 min   +1e-2 x 5: ~43 min   +1e-2 x 1.6, -1e-2 x 1.6: ~15 min each   -1e-3 x 0.1: ~10 min
#   +0.1 x 5: ~6 min   +1e-2 x 0.3: ~4 min   +0.1 x 1.6, -0.1 x 1.6: ~3 min each   +0.1 x 0.3: ~2 min
#   +0.1 x 1.6 at dt 1e-4: ~12 min
# ~3.7 core-hours in all; with -j 2 the two packings run side by side and the motions (in this sweep's order, longest first) fill both
# cores: ~1 h 50 min of wall time on 2 otherwise idle cores. Run and analyse:
#   granwall run campaigns/paper-small.yaml -j 2        (interrupted: the same command with --resume)
#   granwall analyze runs/paper-small
name: paper-small
description: >
  Landry & Grest (2004) at reduced scale: 7,500 spheres poured over time into R = 5 d (a pile ~85 d tall), the
  paper's contacts at dt = t_c/12; the side wall moves up at 0.1, 1e-2 and 5e-4 d/tau over the paper's landmark
  travels 0.3, 1.6 and 5 d, or down at -0.1, -1e-2 and -1e-3 d/tau, stops, and the packing relaxes to
  E_k <= 1e-8 mgd per particle; one state point at the paper's dt = 1e-4 tau.

particles: {count: 7500}
container: {radius: 5.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 130.0, thickness: 20.0, volume_fraction: 0.3, max_time: 400.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: 0.1, distance: 1.6}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 30.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 0.414, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 25.0

# Longest runs first, so that -j 2 keeps both cores busy; the dt = 1e-4 tau run third, when its packing is done.
sweep:
  mode: zip
  axes:
    protocol.move_wall.wall_velocity: [5.0e-4, 1.0e-2, 0.1, 1.0e-3, 1.0e-2, -1.0e-2, -1.0e-3, 0.1, 1.0e-2, 0.1, -0.1, 0.1]
    protocol.move_wall.distance:      [0.3,    5.0,    1.6, 0.3,    1.6,    1.6,     0.1,     5.0, 0.3,    1.6, 1.6,  0.3]
    timestep:                         [4.14e-4, 4.14e-4, 1.0e-4, 4.14e-4, 4.14e-4, 4.14e-4, 4.14e-4, 4.14e-4, 4.14e-4,
                                       4.14e-4, 4.14e-4, 4.14e-4]
