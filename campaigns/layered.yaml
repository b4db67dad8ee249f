# A pour slow enough for each layer to settle before the next lands (issue 10; REPRODUCTION.md, section 4.1 (c)).
#
# The original packing's wall zeta = Ft/(mu_w Fn) is 0.24-0.34 here at every scale, pour height, rate and time step
# tried, ~0.9 in the paper's Fig. 10(a). What was left: a pour in which each layer settles under its own weight
# before the next one lands (every continuous rain tried, fix pour vol 0.05-0.5, lands on a pile that is still
# moving). fill.layers pours the 2,000 grains in 10 or in 40 equal layers (~20 d or ~5 d of pile each), each
# settled to E_k <= 1e-6 mgd per grain (at most 60 tau) before the next is poured. The scene is otherwise that of
# campaigns/tangential.yaml's paper-contact run (kt = 2/7 kn, gamma_t = 0): compare with
# tangential_ktdefault_gammat0 there, the same pile poured in one continuous rain. Each packing's wall is then
# moved up at 1e-2 d/tau over 0.3 d and the packing relaxed, as there.
#
# Cost (granwall check): ~5 and ~15 core-min for the two pours, ~2 core-min per motion.
#   granwall run campaigns/layered.yaml -j 2
#   granwall analyze runs/layered -o results/layered
name: layered
description: >
  The deep, narrow pile of campaigns/tangential.yaml (N = 2,000, R = 3 d, the paper's contacts) poured in 10 or
  40 layers, each settled before the next lands, then moved up at 1e-2 d/tau over 0.3 d and relaxed: does a
  layer-by-layer pour leave the wall contacts nearer the Coulomb limit than one continuous rain?

particles: {count: 2000}
container: {radius: 3.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 2.0e-4
seed: 58712

protocol:
  - {stage: fill, height: 130.0, thickness: 20.0, volume_fraction: 0.3, max_time: 400.0, layer_ke: 1.0e-6,
     layer_max_time: 60.0}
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
  axes:
    protocol.fill.layers: [40, 10]
