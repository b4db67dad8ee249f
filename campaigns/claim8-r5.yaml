# The lead on claim 8 at R = 5 d (issue 17, REPRODUCTION.md section 4.5): paper-small's packing (the same scene,
# seed and pour, so the same packing folder hash and bit-identical dumps) and its two upward moves to the minimum
# of the saturation stress, +0.1 and +1e-2 d/tau over 0.3 d, run again because their atom dumps (the wall's
# normal and tangential forces per grain) are not committed. granwall.study.mobilisation reads them.
#   granwall run campaigns/claim8-r5.yaml --mpi 2
name: claim8-r5
description: >
  paper-small's packing and its two upward moves over 0.3 d, for the wall mobilisation at the minimum (claim 8).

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
    protocol.move_wall.wall_velocity: [1.0e-2, 0.1]
    protocol.move_wall.distance:      [0.3,    0.3]
