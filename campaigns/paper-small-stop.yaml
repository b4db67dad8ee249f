# Landry & Grest (2004) at reduced scale, second round (issue 10; REPRODUCTION.md, section 4.2).
#
# The scene of campaigns/paper-small.yaml (N = 7,500, R = 5 d, a pile ~87 d tall, the paper's contacts at
# dt = t_c/12 = 4.14e-4 tau), for three questions the first round left open:
#
# 1. How the wall stops (claim 36). The paper's Fig. 10(c): after relaxation at 1e-2 d/tau the peak of the wall's
#    P(zeta) stays at 1. paper-small stops the wall within one step and the peak moves to 0.66; the investigation
#    docs/investigations/wall_contacts.py found it stays when the wall decelerates over 1-10 tau. Here the tool
#    itself does it (move_wall.stop_time T: uniform deceleration to rest, a further v_s T / 2 of travel), beside the
#    instant stop, at the paper's Fig. 10(c) speed 1e-2 over 0.3 and 1.6 d, and at 0.1 over 1.6 d.
# 2. How much one pour decides (P and P*, paper-small's two original packings, differ by 27 % in the Vanel-Clement
#    kappa): the same pour with seeds 11 and 12, each with the 1e-2 x 0.3 d move stopped both ways.
# 3. Relaxations that ended above 1e-8 mgd at the 30 tau cap (flags F1-F4): the cap is 60 tau here.
# Second round (appended to the sweep after the first nine ran): 1e-2 over 5 d stopped over 1 tau, the travel of
# the paper's Fig. 10(b)-(c) (paper-small's instant stop there: P(zeta)'s peak at 0.28-0.32 after relaxation), and
# 0.1 over 1.6 d both ways on seeds 11 and 12 (on 58712 the 1 tau stop keeps 12.6 % of the wall contacts above
# zeta = 0.9 against 3.4 % for the instant stop: is that the pour's or the stop's?).
# Third round: 1e-2 over 5 d both ways on seed 11 (07:32-08:05 UTC, 3,837 run-seconds).
#
# The instant-stop run on seed 58712 repeats paper-small's U.01-0.3 with today's deck (its one shared ke/atom
# compute; the same dynamics), so its numbers must match the first round's.
#
# Cost (measured, first nine runs and three pours: 46 min of wall time with -j 2, sharing the 2 cores with two other
# campaigns; 5,371 run-seconds, 05:36:48-06:22:20 UTC): pours of 8-13 min, ~5 min per 0.3 d move with its relaxation, ~25 min for the
# 1.6 d move at 1e-2; the second round adds ~45 min for 1e-2 over 5 d and ~5 min per 0.1 x 1.6 d run. Run and analyse:
#   granwall run campaigns/paper-small-stop.yaml -j 2        (interrupted: the same command with --resume)
#   granwall analyze runs/paper-small-stop -o results/paper-small-stop
name: paper-small-stop
description: >
  Follow-up of paper-small (issue 10): the same scene, packing and contacts; the side wall stopped
  gradually (move_wall.stop_time) as well as at once, on three pours with different seeds, with the
  relaxation cap raised to 60 tau.

particles: {count: 7500}
container: {radius: 5.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 130.0, thickness: 20.0, volume_fraction: 0.3, max_time: 400.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: 1.0e-2, distance: 0.3, stop_time: 1.0}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 0.414, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 25.0

# Longest runs first, so that -j 2 keeps both cores busy.
sweep:
  mode: zip
  axes:
    seed:                             [58712,  58712, 58712,  58712,  58712,  11,     11,     12,     12,
                                       58712,  11,    11,     12,     12,     11,     11]
    protocol.move_wall.wall_velocity: [1.0e-2, 0.1,   1.0e-2, 1.0e-2, 1.0e-2, 1.0e-2, 1.0e-2, 1.0e-2, 1.0e-2,
                                       1.0e-2, 0.1,   0.1,    0.1,    0.1,    1.0e-2, 1.0e-2]
    protocol.move_wall.distance:      [1.6,    1.6,   0.3,    0.3,    0.3,    0.3,    0.3,    0.3,    0.3,
                                       5.0,    1.6,   1.6,    1.6,    1.6,    5.0,    5.0]
    protocol.move_wall.stop_time:     [1.0,    1.0,   1.0,    10.0,   0.0,    1.0,    0.0,    1.0,    0.0,
                                       1.0,    1.0,   0.0,    1.0,    0.0,    0.0,    1.0]
