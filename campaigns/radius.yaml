# The radius trend of the original packing's wall mobilisation (issue 17, REPRODUCTION.md section 4.4).
#
# One pour protocol at every radius, the paper's at R = 10 d scaled by the radius: the pile's aspect is the
# paper's, height H ~ 14 R (N = 50 R^3 grains: 0.59 pi R^2 14 R / (pi/6 d^3)), and the grains rain from a 20 d
# thick region whose top is H + 40 d, so the last grains fall ~40 d onto the pile, as the paper's (180 - 140 d).
# At R = 10 d this is campaigns/paper-r10.yaml's pour (50,000 grains from 180 d); the trend takes its packing from
# there. The paper's contacts at dt = t_c / 12 (as paper-r10), the schema's lattice base 2 d thick.
#
# The pile's middle, where wall zeta and the mobilisation are read, is 0.25-0.75 of the pile's height above the
# base (granwall's `regions.middle`), the same fraction at every radius.
#
# Softer springs are not used: the springs' cost is small here (the whole trend below R = 10 d is ~30 core-min),
# and kn = 2e4 hangs ~10-14 pp more of the weight on the wall (docs/accuracy.md, lammps-facts "Third look").
#
# Packings only (no move_wall), two pours (seeds 58712, 11) at R <= 5 d, one at 7 d. Run and analyse:
#   granwall run campaigns/radius.yaml -j 2
#   granwall analyze runs/radius -o results/radius
#   python -m granwall.study.radius runs/radius runs/paper-r10 --moves runs/paper-r10 runs/claim8-r5 -o results/radius
name: radius
description: >
  The original packing at R = 3, 4, 5 and 7 d, poured as the paper's at R = 10 d scaled by R (pile height
  ~14 R, the last grains falling ~40 d), the paper's contacts at dt = t_c/12: how the wall's mobilisation
  grows with the radius.

particles: {count: 1350}
container: {radius: 3.0}
base: {layout: lattice, thickness: 2.0}
contact: {model: hooke, kn: 2.0e5, gamma_n: 50.0, gamma_t: 0.0, mu: 0.5, mu_wall: 0.5}
timestep: 4.14e-4
seed: 58712

protocol:
  - {stage: fill, height: 82.0, thickness: 20.0, volume_fraction: 0.3, max_time: 600.0}
  - {stage: settle, ke_threshold: 1.0e-8, max_time: 80.0, check_every: 0.5}

observe:
  thermo_every: 0.5
  profiles: {slab: 1.0, every: 0.414, samples: 20}
  contacts: {at: [settle]}
  snapshots: true
  checkpoint_every: 10.0

# Largest first, so that -j 2 keeps both cores busy.
sweep:
  mode: zip
  axes:
    container.radius:     [7.0,   5.0,  5.0,  4.0,  4.0,  3.0,  3.0]
    particles.count:      [17150, 6250, 6250, 3200, 3200, 1350, 1350]
    protocol.fill.height: [138.0, 110.0, 110.0, 96.0, 96.0, 82.0, 82.0]
    seed:                 [58712, 58712, 11,   58712, 11,   58712, 11]
