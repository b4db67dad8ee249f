# The tangential contact law where the paper leaves room (issue 10; REPRODUCTION.md, section 4.3).
#
# The paper gives kt = 2/7 kn and gamma_t = 0 for grain contacts and only mu_w for the wall. Two questions
# the reduced-scale reproduction left open may depend on the tangential spring and its damping:
#   - the original packing's wall zeta = Ft/(mu_w Fn): 0.24-0.34 here at every scale tried, ~0.9 in Fig. 10(a);
#   - the wall contacts leaving the Coulomb limit within a fraction of a tau of an instant stop (Fig. 10(c)).
# This sweep pours one deep, narrow pile four ways: gamma_t in {0, gamma_n / 2 = 25 /tau} (LAMMPS' examples
# damp the tangential spring at half the normal rate) times kt in {2/7 kn, kn}, and moves each wall up at
# 1e-2 d/tau over 0.3 d (the paper's Fig. 10(c) speed), stopped at once, then relaxes it.
#
# Scale: R = 3 d, N = 2,000 (a pile ~67 d tall, the issue's "deep pile": wall zeta mean 0.29 there with the
# paper's contacts). kt = kn makes the tangential spring 1.87x stiffer in frequency (omega_t = sqrt(3.5 kt /
# (2 m_eff)) with the grains' rotation), so all four share dt = 2e-4 tau, 12 steps per kt = kn contact.
#
# Cost (granwall check): ~4 packings of ~5 core-min and 4 motions of ~2 core-min; ~20 min on 2 idle cores.
#   granwall run campaigns/tangential.yaml -j 2
#   granwall analyze runs/tangential -o results/tangential
name: tangential
description: >
  One deep, narrow pile (N = 2,000, R = 3 d) poured four ways, the tangential spring kt = 2/7 kn or kn and its
  damping gamma_t = 0 or gamma_n / 2, each moved up at 1e-2 d/tau over 0.3 d and relaxed: does the wall's
  zeta before and after the movement depend on the tangential contact law?

particles: {count: 2000}
container: {radius: 3.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 2.0e-4
seed: 58712

protocol:
  - {stage: fill, height: 130.0, thickness: 20.0, volume_fraction: 0.3, max_time: 400.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 60.0, check_every: 0.5}
  - {stage: move_wall, wall_velocity: 1.0e-2, distance: 0.3}
  - {stage: relax, ke_threshold: 1.0e-8, max_time: 30.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 0.4, samples: 20}
  contacts: {at: [settle, move_wall, relax]}
  snapshots: true
  checkpoint_every: 25.0

sweep:
  mode: product
  axes:
    contact.kt: [null, 2.0e5]
    contact.gamma_t: [0.0, 25.0]
