"""Contact mechanics of the spring-dashpot model: contact time, restitution, stable time step.

Units are LAMMPS ``lj`` with d = m = g = 1: lengths in d, masses in m, times in
tau = sqrt(d/g), stiffness in mg/d, damping gamma in 1/tau (LAMMPS multiplies it by
the effective mass: F_damp = -m_eff gamma_n v_n).

The normal motion of a Hookean contact obeys m_eff x'' + m_eff gamma_n x' + k_n x = 0,
so omega_0^2 = k_n / m_eff, the contact lasts t_c = pi / sqrt(omega_0^2 - gamma_n^2 / 4)
and the coefficient of restitution is e = exp(-gamma_n t_c / 2). For the paper's constants
(k_n = 2e5, gamma_n = 50, m = 1) a particle pair gives e = 0.883, t_c = 4.97e-3 tau.

The stable time step
--------------------
Velocity-Verlet integrates one undamped oscillator stably while omega dt < 2; with a
dashpot of damping ratio zeta the limit is omega dt < 2 (sqrt(1 + zeta^2) - zeta). A contact
has two oscillators: the normal spring (omega_n^2 = k_n / m_eff) and, with friction, the
tangential spring acting on the contact point, whose effective mass is 2/7 m_eff for solid
spheres (translation plus rotation), so omega_t^2 = 7 k_t / (2 m_eff); for k_t = 2/7 k_n the
two are equal. A packing is stiffer than one contact: each grain sits on several springs.
Measured here on a settled pile of 200 grains (R = 3 d, paper contacts, LAMMPS 22 Jul 2025),
dt = 1.58e-3 tau (omega_n dt = 1.00) stayed quiescent for 10 tau while dt = 1.7e-3
(omega_n dt = 1.08) heated up, so the pile's stiffest mode is ~1.9 omega_n; with k_t = k_n
(omega_t = 1.87 omega_n) dt = 1.2e-3 heated up already. granwall therefore allows
dt <= STABILITY_MARGIN x the single-contact limit of the stiffer oscillator: 1.06e-3 tau for
the paper's contacts, 1.6 times below the measured onset (tests/test_hard_cases.py runs a
pour, settle and wall move at 0.95 of it).

Hertzian contacts (LAMMPS gran/hertz/history and the granular ``hertz`` wall model) scale
every stiffness and damping by the contact radius a = sqrt(R_eff delta): F_n = a (k_n delta +
m_eff gamma_n delta'), F_t = -a (k_t xi + m_eff gamma_t v_t). They are stiffest at the largest
overlap, which the fastest impact sets; granwall evaluates the limit there.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

#: Fraction of the velocity-Verlet limit of one contact that granwall allows: a packing's
#: stiffest mode is ~1.9 times a single contact's (measured, see the module docstring), so
#: 0.5 would sit right at the onset of instability; 0.35 keeps a factor 1.6 below it.
STABILITY_MARGIN = 0.35
#: Fewer steps than this per contact and the collision is integrated inaccurately.
MIN_STEPS_PER_CONTACT = 20
#: Effective mass of the tangential (sliding + rolling) motion of a solid sphere's contact point,
#: as a fraction of m_eff: 1 / (1/m + R^2/I) with I = 2/5 m R^2.
TANGENTIAL_MASS_FRACTION = 2.0 / 7.0


@dataclass(frozen=True)
class ContactTimes:
    """Time scales of one kind of contact (particle-particle, particle-wall, ...)."""

    kind: str
    effective_mass: float  # m
    omega_0: float  # 1/tau, undamped angular frequency of the normal spring
    contact_time: float  # tau
    restitution: float  # dimensionless
    critical_timestep: float  # tau, the velocity-Verlet limit with STABILITY_MARGIN applied
    omega_t: float = 0.0  # 1/tau, tangential spring on the contact point (0: frictionless)
    impact_speed: float = 0.0  # d/tau, the normal speed the numbers are evaluated at
    max_overlap: float = 0.0  # d, largest overlap of an undamped impact at impact_speed
    law: str = "hooke"

    def steps_per_contact(self, timestep: float) -> float:
        return self.contact_time / timestep

    @property
    def limiting_mode(self) -> str:
        return "tangential" if self.omega_t > self.omega_0 else "normal"


def grain_volume(diameter: float) -> float:
    """Volume (d^3) of a sphere of ``diameter`` (d): pi/6 d^3."""
    return math.pi / 6.0 * diameter**3


def particle_mass(diameter: float, density: float) -> float:
    """Mass (m) of a sphere of ``diameter`` (d) and material ``density`` (m/d^3): density x grain_volume,
    multiplied in this order (density x pi first) so that the default density 6/pi gives m = 1 exactly."""
    return density * math.pi / 6.0 * diameter**3


def verlet_limit(omega: float, zeta: float = 0.0) -> float:
    """Largest stable velocity-Verlet step (tau) of an oscillator of ``omega`` (1/tau) and damping ratio ``zeta``."""
    if omega <= 0:
        return math.inf
    return 2.0 / omega * (math.sqrt(1.0 + zeta**2) - zeta)


def tangential_omega(kt: float, effective_mass: float) -> float:
    """Angular frequency (1/tau) of the tangential spring ``kt`` on the contact point of solid spheres."""
    return math.sqrt(kt / (TANGENTIAL_MASS_FRACTION * effective_mass)) if kt > 0 else 0.0


def critical_timestep(kn: float, gamma_n: float, effective_mass: float, kt: float = 0.0,
                      gamma_t: float = 0.0) -> float:
    """granwall's stable step (tau) for a linear contact: STABILITY_MARGIN x the stricter of
    the normal and tangential velocity-Verlet limits."""
    omega_n = math.sqrt(kn / effective_mass)
    limit = verlet_limit(omega_n, gamma_n / (2.0 * omega_n))
    omega_t = tangential_omega(kt, effective_mass)
    if omega_t > 0:
        # the tangential dashpot m_eff gamma_t v_t acts on the contact point's mass 2/7 m_eff
        limit = min(limit, verlet_limit(omega_t, gamma_t / TANGENTIAL_MASS_FRACTION / (2.0 * omega_t)))
    return STABILITY_MARGIN * limit


def hooke_times(kn: float, gamma_n: float, effective_mass: float, kind: str, kt: float = 0.0,
                gamma_t: float = 0.0, velocity: float = 0.0) -> ContactTimes:
    """Contact time, restitution and stable step of a linear spring-dashpot contact.

    ``kt`` > 0 adds the tangential spring of a frictional contact to the stability limit;
    ``velocity`` (d/tau) only sets the reported max_overlap.
    """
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
        critical_timestep=critical_timestep(kn, gamma_n, effective_mass, kt, gamma_t),
        omega_t=tangential_omega(kt, effective_mass),
        impact_speed=velocity,
        max_overlap=hooke_max_overlap(kn, effective_mass, velocity),
        law="hooke",
    )


def hertz_max_overlap(kn: float, effective_mass: float, radius_eff: float, velocity: float) -> float:
    """Largest overlap (d) of an undamped Hertzian impact at ``velocity`` (d/tau).

    LAMMPS' gran/hertz force is F = kn sqrt(R_eff delta) delta, so the elastic energy at
    overlap delta is (2/5) kn sqrt(R_eff) delta^(5/2) = m_eff v^2 / 2.
    """
    return (5.0 * effective_mass * velocity**2 / (4.0 * kn * math.sqrt(radius_eff))) ** 0.4


@functools.lru_cache(maxsize=256)
def hertz_impact(kn: float, gamma_n: float, effective_mass: float, radius_eff: float,
                 velocity: float) -> tuple[float, float, float]:
    """(max overlap (d), contact time (tau), restitution) of one damped Hertzian impact.

    Integrates m delta'' = -sqrt(R delta) (kn delta + m gamma_n delta') from delta = 0,
    delta' = velocity with RK4 until the spheres separate (delta back to 0). Like LAMMPS'
    classic pair styles, nothing clips the force when the dashpot makes it attractive.
    """
    if velocity <= 0:
        raise ValueError("a Hertzian impact needs a positive speed")
    r = math.sqrt(radius_eff)

    def accel(delta: float, rate: float) -> float:
        a = r * math.sqrt(max(delta, 0.0))
        return -a * (kn * delta + effective_mass * gamma_n * rate) / effective_mass

    # time scale of the undamped impact: t_c = 2.94 delta_max / v
    t_c0 = 2.9432 * hertz_max_overlap(kn, effective_mass, radius_eff, velocity) / velocity
    h = t_c0 / 4000.0
    t, delta, rate, peak = 0.0, 0.0, velocity, 0.0
    while True:
        k1v, k1a = rate, accel(delta, rate)
        k2v, k2a = rate + 0.5 * h * k1a, accel(delta + 0.5 * h * k1v, rate + 0.5 * h * k1a)
        k3v, k3a = rate + 0.5 * h * k2a, accel(delta + 0.5 * h * k2v, rate + 0.5 * h * k2a)
        k4v, k4a = rate + h * k3a, accel(delta + h * k3v, rate + h * k3a)
        new_delta = delta + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        new_rate = rate + h / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
        peak = max(peak, new_delta)
        if new_delta <= 0.0:  # separated: interpolate the crossing
            frac = delta / (delta - new_delta)
            t += frac * h
            rate = rate + frac * (new_rate - rate)
            break
        t, delta, rate = t + h, new_delta, new_rate
        if t > 20 * t_c0:  # the dashpot stopped the spheres inside each other (LAMMPS keeps them touching)
            rate = 0.0
            break
    return peak, t, max(0.0, -rate / velocity)


def hertz_times(kn: float, gamma_n: float, effective_mass: float, radius_eff: float,
                velocity: float, kind: str, kt: float = 0.0, gamma_t: float = 0.0) -> ContactTimes:
    """Time scales of a Hertzian contact hit at ``velocity`` (d/tau).

    The stable step is evaluated at the stiffest point, the largest (undamped) overlap: there
    the normal tangent stiffness dF/ddelta = 1.5 kn a, the normal damping gamma_n a, the
    tangential stiffness kt a and damping gamma_t a, with a = sqrt(R_eff delta). Contact time
    and restitution are those of the damped impact (``hertz_impact``): a Hertzian contact is
    shortest, and its restitution lowest, for the fastest impact.
    """
    delta = hertz_max_overlap(kn, effective_mass, radius_eff, velocity)
    a = math.sqrt(radius_eff * delta)
    stiff = hooke_times(1.5 * kn * a, gamma_n * a, effective_mass, kind, kt * a, gamma_t * a)
    _, t_c, e = hertz_impact(kn, gamma_n, effective_mass, radius_eff, velocity)
    return ContactTimes(
        kind=kind,
        effective_mass=effective_mass,
        omega_0=stiff.omega_0,
        contact_time=t_c,
        restitution=e,
        critical_timestep=stiff.critical_timestep,
        omega_t=stiff.omega_t,
        impact_speed=velocity,
        max_overlap=delta,
        law="hertz",
    )


def hooke_max_overlap(kn: float, effective_mass: float, velocity: float) -> float:
    """Largest overlap (d) of an undamped Hookean impact at ``velocity`` (d/tau)."""
    return velocity * math.sqrt(effective_mass / kn)


def free_fall_speed(height: float, g: float = 1.0) -> float:
    """Speed (d/tau) after falling ``height`` (d) from rest."""
    return math.sqrt(2.0 * g * max(height, 0.0))


def concave_radius(particle_radius: float, wall_radius: float) -> float:
    """Effective radius (d) of a sphere touching the inside of a cylinder (curvature -1/R).

    LAMMPS' wall/gran/region uses it for Hertzian and Mindlin wall contacts:
    1/R_eff = 1/r - 1/R, larger than r, so the concave wall is stiffer than a flat one.
    """
    return particle_radius * wall_radius / (wall_radius - particle_radius)


#: The Hookean range: a contact is in range while its overlap stays <= 1 % of d, i.e. while it
#: carries at most HOOKE_OVERLAP x kn d (2,000 mg, ~2,000 grain weights, at the paper's kn).
HOOKE_OVERLAP = 0.01


def overlap_limit(model: str, diameter: float = 1.0) -> float:
    """Largest overlap (d) at which a grain-grain contact of ``model`` is in its range.

    Hooke: HOOKE_OVERLAP x d. Hertz carries the same rule over as a load: a contact is in range
    while it carries at most HOOKE_OVERLAP x kn d^2 (kn in mg/d^2; the same 2,000 mg at the
    paper's kn). With F = kn sqrt(R_eff delta) delta and R_eff = d/4 for two equal grains, that
    load is reached at delta = (HOOKE_OVERLAP / sqrt(R_eff/d))^(2/3) d = 0.0737 d, whatever kn;
    there the contact radius a = sqrt(R_eff delta) = 0.136 d (a / r = 0.27), still a small
    contact as Hertz's theory assumes. docs/contacts.md derives it."""
    if model == "hertz":
        return (HOOKE_OVERLAP / math.sqrt(0.25)) ** (2.0 / 3.0) * diameter
    return HOOKE_OVERLAP * diameter


def overlap_flag(overlap: float, model: str, diameter: float = 1.0) -> str | None:
    """The flag of a state whose largest overlap (d) is outside ``model``'s range, else None."""
    limit = overlap_limit(model, diameter)
    if not (isinstance(overlap, (int, float)) and math.isfinite(overlap) and overlap > limit):
        return None
    return (f"largest overlap {overlap:.3g} d > {limit:.3g} d ({overlap / diameter:.1%} of d): {model} contacts out "
            f"of range; affects the contact forces, so sigma_zz, the fits, zeta and the wall share")


def stiffness_for_overlap(model: str, kn: float, overlap: float, target: float) -> float:
    """The kn (mg/d Hooke, mg/d^2 Hertz) at which an impact overlapping ``overlap`` (d) at
    ``kn`` overlaps ``target`` instead: delta ~ kn^(-1/2) (Hooke), kn^(-2/5) (Hertz)."""
    return kn * (overlap / target) ** (2.5 if model == "hertz" else 2.0)

