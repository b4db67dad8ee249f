"""The vocabulary of the paper's claims as data (granwall.study.claims_data): a claim is a statement
of Landry & Grest (2004) split into parts; each part names the state it applies to, the observable
(a query on granwall's analysis tables, granwall.study.claims_observe) and the test that decides it.

Units: lengths in d, times in tau, velocities in d/tau, stresses in mg/d^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: The paper's radius (d): a part whose ``scale`` is "R10" is decided only there.
PAPER_RADIUS = 10.0


@dataclass(frozen=True)
class State:
    """Which runs a part applies to.

    kind: "packing" (the original packing, at the end of settle) or "motion".
    velocities: the wall velocities v_s (d/tau) the paper names; empty: any with the sign ``sign``.
    travel: the wall's travel at the end of the move (d, matched within ``TRAVEL_TOL``), one per
        velocity or one for all; None: any. For stage "series" the run must move at least that far.
    stop: the wall's stop_time (tau); 0 is the paper's wall, which "ceases to move".
    stage: "settle", "move_wall" (the end of the movement), "relax" (after relaxation) or
        "series" (during the movement).
    text: the paper's words for the state.
    """

    kind: str = "motion"
    velocities: tuple[float, ...] = ()
    sign: int = 0
    travel: tuple[float | None, ...] = (None,)
    stop: float = 0.0
    stage: str = "relax"
    contact: str = "hooke"
    text: str = ""

    def travel_for(self, v: float | None) -> float | None:
        if len(self.travel) == 1 or v is None or v not in self.velocities:
            return self.travel[0]
        return self.travel[self.velocities.index(v)]


#: Relative tolerance of "equal travel" between a run and the paper's state.
TRAVEL_TOL = 0.2


@dataclass(frozen=True)
class Obs:
    """An observable: ``name`` in granwall.study.claims_observe.OBSERVABLES with its arguments."""

    name: str
    args: tuple = ()
    label: str = ""

    def __str__(self) -> str:
        return self.label or (f"{self.name}({', '.join(map(str, self.args))})" if self.args else self.name)


@dataclass(frozen=True)
class Test:
    """How a part's measured values decide it.

    kind: "between" (lo <= value <= hi, within its uncertainty), "above" (value > lo), "below"
        (value < hi), "constant" (spread over the states / mean <= tol), "decreasing" (falls as
        ``over`` rises, at each equal travel), "increasing", "anticorrelated" (Spearman rank
        correlation with ``other`` < 0 over the states), "share" (at least ``tol`` of the states have
        value < hi).
    """

    __test__ = False          # not a pytest class

    kind: str
    lo: float | None = None
    hi: float | None = None
    tol: float | None = None
    over: str = "wall_velocity"
    other: Obs | None = None

    def __str__(self) -> str:
        k = self.kind
        if k == "between":
            return f"in [{self.lo:g}, {self.hi:g}]"
        if k in ("above", "below"):
            return f"> {self.lo:g}" if k == "above" else f"< {self.hi:g}"
        if k == "constant":
            return f"(spread <= {self.tol:.0%} of the mean)"
        if k == "share":
            return f"(>= {self.tol:.0%} of the states < {self.hi:g})"
        if k == "anticorrelated":
            return f"(rank correlation with {self.other} <= -0.5)"
        over = {"wall_velocity": "v_s", "abs_travel": "|travel|"}.get(self.over, self.over)
        return f"({'falls' if k == 'decreasing' else 'rises'} as {over} rises)"


@dataclass(frozen=True)
class Part:
    """One sub-claim: the paper's value or statement, its state, observable and test.

    scale: "scaled" (the observable is in its dimensionless, scaled form and is compared at any R),
    "R10" (only comparable at the paper's R = 10 d), "free" (dimensionless, no scale changes it).
    ok_flags: words of a flag that do not invalidate this observable (a relaxation that did not
    settle is the observable of claim 22, not a fault for it).
    """

    text: str
    paper: str
    state: State
    obs: Obs
    test: Test
    scale: str = "free"
    ok_flags: tuple[str, ...] = ()


@dataclass(frozen=True)
class Claim:
    number: int
    section: str
    where: str
    statement: str
    figure: str
    parts: tuple[Part, ...] = field(default_factory=tuple)
    note: str = ""             # what no committed table holds, said as such


# ---- shorthands for the claims' data ---------------------------------------------------------

PACKING = State(kind="packing", stage="settle", text="the original packing")
UP = dict(sign=1)
DOWN = dict(sign=-1)
TS = (0.1, 1e-2, 1e-3)            # the fast walls of Figs. 4a, 6 (v_s >= 1e-3, t_s = 1e3 tau)
TS_TRAVEL = (100.0, 10.0, 1.0)


def st(velocities=(), travel=None, stage="relax", text="", **kw) -> State:
    travel = travel if isinstance(travel, tuple) else (travel,)
    return State(velocities=tuple(velocities), travel=travel, stage=stage, text=text, **kw)


def c(number, section, where, statement, figure, *parts, note: str = "") -> Claim:
    return Claim(number, section, where, statement, figure, tuple(parts), note)
