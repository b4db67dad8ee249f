"""The verdict rules (RULES, quoted at the top of REPRODUCTION.md), applied to one part of a claim at
one scale (the pile's radius R, d): which runs are at the paper's state, which of them are flagged,
their values pooled over seed replicates, and the test."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from granwall.study.claims_observe import measure
from granwall.study.claims_schema import PAPER_RADIUS, TRAVEL_TOL, Part, State
from granwall.study.claims_tables import Tables, stage_label

RULES = """\
* **holds**: at the paper's own state, the measured value passes the claim's test (a value within the stated
  tolerance of the paper's, or the trend or bound the paper states), within its uncertainty (the fit's standard
  error, or the standard deviation over seed replicates where the state has them: replicates are pooled, mean +-
  std).
* **partly**: some sub-claims (or some of the paper's velocities) hold and others do not; the verdict names each.
* **differs**: the test fails at the paper's state for every sub-claim tested.
* **not tested**: no run at the paper's state (its wall velocity, its travel within 20 %, its stop, its contact
  law; before or after relaxation as the paper says). The cost of the missing run is given (at the scale of the
  committed runs; 6.2 M atom-steps per second per core, the rate measured on the development machine), and the
  nearest state granwall has is shown as context, never as the verdict.
* **not decided**: the only runs at that state are flagged (validity.csv: overlaps beyond 1 % of d, base loads
  beyond 1.5 x the weight, a relaxation that did not settle, an undetermined fit), or their value is undetermined
  (a fit's standard error above half its value); the flag is named.
* A state during the movement (stage "series") is the same in every run that moves at that velocity at least that
  far: a run does not know its later travel or stop.
* Scale: a part in scaled form (sigma / (rho g R), l / R) is decided at every radius granwall has; a part the
  paper gives only in absolute units at R = 10 d, where no scaled form is valid, is "not tested" below R = 10 d.
* Tolerances (each part states its test): a value the paper gives is matched within +-10 % (its figures are read
  to about that); "slightly" and "hardly" are 10 %; "near" a zeta is +-0.1; "far from Coulomb" is below 0.5;
  "anticorrelated" is a rank correlation of -0.5 or less. t_s = 1e3 tau, the paper's usual duration of the move,
  is a travel of v_s x 1e3 tau.
* A claim's verdict: **holds** if every part holds; **partly** if some part holds and another does not;
  otherwise **differs** if any part differs, else **not decided** if any part is, else **not tested**."""

#: Rate of the cost estimates: atom-steps per second on one core (REPRODUCTION.md section 5.1).
RATE = 6.2e6
#: A rank correlation at or below this is "anticorrelated".
ANTI = -0.5
#: Relaxation added to a move's cost (tau): the cap of the committed runs.
RELAX = 30.0


@dataclass
class Measured:
    value: float
    err: float
    label: str            # the state group: campaign:run hash, seeds
    table: str
    v: float = math.nan
    travel: float = math.nan
    flags: str = ""
    dt: float = math.nan


@dataclass
class Result:
    verdict: str
    detail: str = ""
    values: list[Measured] = field(default_factory=list)
    context: list[Measured] = field(default_factory=list)
    cost: str = ""


def _matches_scene(meta: pd.Series, state: State, radius: float) -> bool:
    return (meta["kind"] == state.kind and math.isclose(meta["radius"], radius)
            and str(meta["contact"]).split()[0] == state.contact and (state.contact != "hooke" or meta["contact"] == "hooke"))


def _travel_ok(travel: float, want: float | None, series: bool) -> bool:
    if want is None:
        return True
    if series:
        return abs(travel) >= abs(want) * (1 - TRAVEL_TOL)
    return abs(travel - want) <= TRAVEL_TOL * abs(want)


def candidates(t: Tables, state: State, radius: float) -> pd.DataFrame:
    """Runs of the scene (kind, radius, contact law), with the state's direction and stop."""
    m = t.meta
    sel = m.apply(lambda r: _matches_scene(r, state, radius), axis=1) if len(m) else pd.Series(dtype=bool)
    if state.kind == "motion" and len(m):
        sel &= (m["wall_velocity"] * state.sign > 0) if state.sign else True
        if state.stage != "series":      # during the movement the later stop does not matter
            sel &= (m["stop_time"] - state.stop).abs() < 1e-9
    return m[sel] if len(m) else m


def at_state(runs: pd.DataFrame, state: State, v: float | None) -> pd.DataFrame:
    if state.kind == "packing":
        return runs
    series = state.stage == "series"
    keep = [name for name, r in runs.iterrows()
            if (v is None or math.isclose(r["wall_velocity"], v, rel_tol=1e-6))
            and _travel_ok(r["travel"], state.travel_for(v), series)]
    return runs.loc[keep]


def replicate_key(r: pd.Series, series: bool = False) -> tuple:
    """Runs with equal keys differ only in the seed. During the movement (series) the travel, stop and
    relaxation to come do not count: the longest run of a pour stands for all of them. A relaxation's
    cap does not count either (a relaxation that reached it is flagged)."""
    scene = (r["kind"], r["radius"], r["particles"], r["contact"], r["timestep"], r["wall_velocity"])
    stages = str(r["protocol"]).split(" → ")
    if series:
        return scene + (stages[0],)
    return scene + (round(float(r["travel"]), 2), r["stop_time"],
                    " → ".join(x for x in stages if not x.startswith("relax")))


def _bad(flags: str, ok_flags: tuple[str, ...]) -> bool:
    return any(item and not any(w in item for w in ok_flags) for item in flags.split("; "))


def _pool(vals: list[tuple]) -> tuple[float, float]:
    """Mean and sample std of several seeds' values (std nan where any is infinite), or the one value's."""
    if len(vals) == 1:
        return vals[0][0], vals[0][1]
    xs = pd.Series([v[0] for v in vals])
    finite = all(math.isfinite(x) for x in xs)
    return float(xs.mean()), float(xs.std(ddof=1)) if finite else math.nan


def pooled(t: Tables, part: Part, runs: pd.DataFrame) -> list[Measured]:
    """One Measured per state group: the mean over its seeds (+- std), else the run's value (+- stderr).
    A group's flagged runs are left out where it has unflagged ones; else it is pooled flagged."""
    out = []
    stage, during = stage_label(part.state.stage), part.state.stage == "series"
    if not len(runs):
        return out
    runs = runs.assign(_reach=runs["travel"].abs()).sort_values("_reach", ascending=False, kind="stable")
    for _, group in runs.groupby(runs.apply(replicate_key, axis=1, series=during), sort=False):
        group = group.drop_duplicates("seed")
        flags = {name: t.flags(name, stage) for name in group.index}
        clean = [name for name in group.index if not _bad(flags[name], part.ok_flags)]
        names = clean or list(group.index)
        vals = {name: measure(t, part.obs, name, part.state.stage) for name in names}
        names = [n for n in names if not math.isnan(vals[n][0])]
        if not names:
            continue
        value, err = _pool([vals[n] for n in names])
        label = ", ".join(f"{group.loc[n, 'campaign']}:{n.rsplit('-', 1)[-1]}" for n in names)
        label += f" ({len(names)} seeds)" if len(names) > 1 else ""
        note = "; ".join(sorted({flags[n] for n in names} - {""}))
        if not math.isnan(err) and abs(err) > abs(value) / 2 and len(names) == 1:
            note = "; ".join(x for x in (f"undetermined: {value:.3g} +- {err:.2g}", note) if x)
        first = group.loc[names[0]]
        out.append(Measured(value, err, label, vals[names[0]][2], first["wall_velocity"], first["travel"], note,
                            first["timestep"]))
    return out


def unflagged(values: list[Measured], ok_flags: tuple[str, ...]) -> list[Measured]:
    return [m for m in values if not _bad(m.flags, ok_flags)]


def cost(state: State, v: float | None, meta: pd.DataFrame, radius: float) -> str:
    """Core-hours of a run at the state at this radius (the scene's N and dt), with its relaxation."""
    travel = state.travel_for(v)
    scene = meta[meta["radius"] == radius] if len(meta) else meta
    if not len(scene):
        return f"a new scene at R = {radius:g} d (granwall check gives its cost)"
    if v is None or travel is None:
        packing = scene[scene["kind"] == "packing"].sort_values("wall_seconds").iloc[0]
        return (f"a {state.contact} packing at R = {radius:g} d, ~{packing['wall_seconds'] / 3600:.2g} core-h as "
                f"{packing['campaign']}:{packing['run'].rsplit('-', 1)[-1]} took, and its move")
    n, dt = scene["particles"].max(), scene["timestep"].max()
    seconds = n * (abs(travel / v) + RELAX) / dt / RATE
    extra = "" if state.contact == "hooke" else f" plus a {state.contact} packing"
    return f"~{seconds / 3600:.2g} core-h at R = {radius:g} d (N = {n:,.0f}, dt = {dt:g} tau){extra}"


def radii(t: Tables) -> list[float]:
    return sorted(set(t.meta["radius"])) if len(t.meta) else []


def scale_ok(part: Part, radius: float) -> bool:
    return part.scale != "R10" or math.isclose(radius, PAPER_RADIUS)


# ---- tests and verdicts --------------------------------------------------------------------------

def passes(test, m: Measured) -> bool:
    """A value test on one state, within its uncertainty."""
    err = 0.0 if math.isnan(m.err) else m.err
    lo, hi = m.value - err, m.value + err
    if test.kind == "between":
        return hi >= test.lo and lo <= test.hi
    if test.kind == "above":
        return hi > test.lo
    if test.kind == "below":
        return lo < test.hi
    raise ValueError(f"test {test.kind!r} is not a value test")


def trend(test, values: list[Measured], others: list[Measured] | None = None) -> tuple[bool, str]:
    """A test over the states: constant, decreasing/increasing, anticorrelated, share."""
    xs = pd.Series([m.value for m in values])
    if test.kind == "constant":
        spread = (xs.max() - xs.min()) / abs(xs.mean())
        return spread <= test.tol, f"spread {spread:.1%} of the mean"
    if test.kind in ("decreasing", "increasing"):
        key = [abs(m.travel) if test.over == "abs_travel" else m.v for m in values]
        ordered = xs.iloc[pd.Series(key).argsort().to_numpy()].to_numpy()
        steps = ordered[1:] - ordered[:-1]
        ok = (steps < 0).all() if test.kind == "decreasing" else (steps > 0).all()
        return bool(ok), f"{'falls' if (steps < 0).all() else 'rises' if (steps > 0).all() else 'not monotonic'}"
    if test.kind == "anticorrelated":
        ys = pd.Series([m.value for m in others])
        rho = xs.rank().corr(ys.rank())
        return rho <= ANTI, f"Spearman {rho:+.2f} over {len(xs)} states"
    if test.kind == "share":
        share = float((xs < test.hi).mean())
        return share >= test.tol, f"{(xs < test.hi).sum()} of {len(xs)} < {test.hi:g}"
    raise ValueError(f"unknown test {test.kind!r}")


def _flag_name(values: list[Measured]) -> str:
    return values[0].flags.split("; ")[0].strip()[:110]


def decide(t: Tables, part: Part, radius: float) -> Result:
    """The verdict of one part at one radius (RULES)."""
    state = part.state
    runs = candidates(t, state, radius)
    velocities = list(state.velocities) or [None]
    if not scale_ok(part, radius):
        context = pooled(t, part, at_state(runs, state, None) if state.kind == "packing" else runs)
        return Result("not tested", f"only at R = {PAPER_RADIUS:g} d (no scaled form)", context=context,
                      cost=f"the paper's scene at R = {PAPER_RADIUS:g} d (campaigns/paper-r10.yaml)")
    per_v = {v: pooled(t, part, at_state(runs, state, v)) for v in velocities}
    missing = [v for v, vals in per_v.items() if not vals]
    good = {v: unflagged(vals, part.ok_flags) for v, vals in per_v.items() if vals}
    if missing and (part.test.kind in ("decreasing", "increasing") or len(missing) == len(velocities)):
        near = nearest(t, part, runs, missing)
        costs = "; ".join(cost(state, v, t.meta, radius) for v in missing)
        return Result("not tested", _names(missing, state, "no run at"), context=near, cost=costs)
    if not any(good.values()):
        flagged = [m for vals in per_v.values() for m in vals]
        return Result("not decided", f"flagged: {_flag_name(flagged)}", context=flagged)
    values = [m for vals in good.values() for m in vals]
    if part.test.kind in ("between", "above", "below"):
        ok = [passes(part.test, m) for m in values]
        verdict = "holds" if all(ok) else "differs" if not any(ok) else "partly"
        detail = "" if verdict != "partly" else "; ".join(
            f"{_v(m.v)}{_dt(m, values)}: {'holds' if o else 'differs'}" for m, o in zip(values, ok))
    else:
        if len(values) < 2 or (part.test.kind == "anticorrelated" and len(values) < 3):
            return Result("not tested", "too few states for a trend", context=values)
        ok, detail = trend(part.test, values, _paired(t, part, runs, values) if part.test.other else None)
        verdict = "holds" if ok else "differs"
    if missing:
        detail = "; ".join(x for x in (detail, _names(missing, state, "not tested at")) if x)
        verdict = "partly" if verdict == "holds" else verdict
    return Result(verdict, detail, values, cost="; ".join(cost(state, v, t.meta, radius) for v in missing))


def _paired(t: Tables, part: Part, runs: pd.DataFrame, values: list[Measured]) -> list[Measured]:
    """The test's other observable at the same state groups as ``values`` (nan where it has none)."""
    other = Part(part.text, part.paper, part.state, part.test.other, part.test, ok_flags=part.ok_flags)
    by_label = {m.label: m for v in (part.state.velocities or (None,))
                for m in pooled(t, other, at_state(runs, part.state, v))}
    return [by_label.get(m.label, Measured(math.nan, math.nan, m.label, "")) for m in values]


def _v(v) -> str:
    return "any v_s" if v is None or (isinstance(v, float) and math.isnan(v)) else f"v_s = {v:g}"


def _dt(m: Measured, values: list[Measured]) -> str:
    """ (dt = ...) where the states at this velocity differ in their time step, else ''."""
    same = [x for x in values if x.v == m.v]
    return f" (dt {m.dt:g}, {m.travel:.2g} d)" if len(same) > 1 else ""


def _names(vs, state: State, prefix: str) -> str:
    def one(v):
        travel = state.travel_for(v)
        return _v(v) + ("" if travel is None else f" over {abs(travel):g} d")
    return f"{prefix} {', '.join(one(v) for v in vs)}"


def nearest(t: Tables, part: Part, runs: pd.DataFrame, missing: list) -> list[Measured]:
    """Context for a state granwall lacks: per missing velocity, the run of that velocity (else of any)
    whose travel is nearest the paper's on a log scale."""
    out = []
    for v in missing:
        same = runs[[math.isclose(x, v, rel_tol=1e-6) for x in runs["wall_velocity"]]] if v is not None else runs
        pool = same if len(same) else runs
        want = part.state.travel_for(v)
        if not len(pool):
            continue
        if want is not None:
            gap = (pool["travel"].abs().clip(lower=1e-6) / abs(want)).map(lambda x: abs(math.log(x)))
            pool = pool[gap <= gap.min() + 1e-9]
        out += [m for m in pooled(t, part, pool) if m.label not in {o.label for o in out}]
    return out
