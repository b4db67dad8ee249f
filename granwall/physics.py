"""Contact mechanics of the spring-dashpot model: contact time, restitution, stable time step.

Units are LAMMPS ``lj`` with d = m = g = 1: lengths in d, masses in m, times in
tau = sqrt(d/g), stiffness in mg/d, damping gamma in 1/tau (LAMMPS multiplies it by
the effective mass: F_damp = -m_eff gamma_n v_n).

The normal motion of a Hookean contact obeys m_eff x'' + m_eff gamma_n x' + k_n x = 0,
so omega_0^2 = k_n / m_eff, the contact lasts t_c = pi / sqrt(omega_0^2 - gamma_n^2 / 4)
and the coefficient of restitution is e = exp(-gamma_n t_c / 2). For the paper's constants
(k_n = 2e5, gamma_n = 50, m = 1) a particle pair gives e = 0.88, t_c = 4.97e-3 tau.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Velocity-Verlet is stable for an undamped oscillator while omega_0 dt < 2; granwall keeps
#: a margin because contacts overlap in dense packings (several springs act on one grain).
STABILITY_MARGIN = 0.5
#: Fewer steps than this per contact and the collision is integrated inaccurately.
MIN_STEPS_PER_CONTACT = 20


@dataclass(frozen=True)
class ContactTimes:
    """Time scales of one kind of contact (particle-particle or particle-wall)."""

    kind: str
    effective_mass: float  # m
    omega_0: float  # 1/tau, undamped angular frequency
    contact_time: float  # tau
    restitution: float  # dimensionless
    critical_timestep: float  # tau, the velocity-Verlet limit with STABILITY_MARGIN applied

    def steps_per_contact(self, timestep: float) -> float:
        return self.contact_time / timestep


def particle_mass(diameter: float, density: float) -> float:
    """Mass (m) of a sphere of ``diameter`` (d) and material ``density`` (m/d^3)."""
    return density * math.pi / 6.0 * diameter**3


def hooke_times(kn: float, gamma_n: float, effective_mass: float, kind: str) -> ContactTimes:
    """Contact time, restitution and stable step of a linear spring-dashpot contact."""
    omega0_sq = kn / effective_mass
    beta = gamma_n / 2.0
    if beta**2 >= omega0_sq:
        raise ValueError(
            f"contact is overdamped: gamma_n = {gamma_n} /tau must be below "
            f"2 sqrt(kn/m_eff) = {2 * math.sqrt(omega0_sq):.4g} /tau for a bouncing contact"
        )
    omega_d = math.sqrt(omega0_sq - beta**2)
    t_c = math.pi / omega_d
    omega0 = math.sqrt(omega0_sq)
    return ContactTimes(
        kind=kind,
        effective_mass=effective_mass,
        omega_0=omega0,
        contact_time=t_c,
        restitution=math.exp(-beta * t_c),
        critical_timestep=STABILITY_MARGIN * 2.0 / omega0,
    )


def hertz_max_overlap(kn: float, effective_mass: float, radius_eff: float, velocity: float) -> float:
    """Largest overlap (d) of an undamped Hertzian impact at ``velocity`` (d/tau).

    LAMMPS' gran/hertz force is F = kn sqrt(R_eff delta) delta, so the elastic energy at
    overlap delta is (2/5) kn sqrt(R_eff) delta^(5/2) = m_eff v^2 / 2.
    """
    return (5.0 * effective_mass * velocity**2 / (4.0 * kn * math.sqrt(radius_eff))) ** 0.4


def hertz_times(kn: float, gamma_n: float, effective_mass: float, radius_eff: float,
                velocity: float, kind: str) -> ContactTimes:
    """Time scales of a Hertzian contact at its stiffest, the largest overlap at ``velocity``.

    The tangent stiffness dF/ddelta = 1.5 kn sqrt(R_eff delta) grows with overlap; the
    damping in gran/hertz also scales with sqrt(R_eff delta).
    """
    delta = hertz_max_overlap(kn, effective_mass, radius_eff, velocity)
    scale = math.sqrt(radius_eff * delta)
    stiff = hooke_times(1.5 * kn * scale, gamma_n * scale, effective_mass, kind)
    return stiff


def hooke_max_overlap(kn: float, effective_mass: float, velocity: float) -> float:
    """Largest overlap (d) of an undamped Hookean impact at ``velocity`` (d/tau)."""
    return velocity * math.sqrt(effective_mass / kn)


def free_fall_speed(height: float, g: float = 1.0) -> float:
    """Speed (d/tau) after falling ``height`` (d) from rest."""
    return math.sqrt(2.0 * g * max(height, 0.0))
