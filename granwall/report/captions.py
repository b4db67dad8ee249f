"""The paper's Figs. 1-10 as the report cites them: a shortened caption, the paper's statement
with its values and the paper's conditions for each figure (Landry & Grest, PRE 69, 031303 (2004)), and
the captions of granwall's figures: their runs' own conditions with the paper's beside them.
Units: d, tau, mg, mg/d^2."""

#: Fig. number -> (shortened caption, the paper's statement and values).
PAPER = {
    1: ("Effects of upward wall movement on a packing: side views, grains of one initial height band coloured, "
        "base blue.",
        "N = 20,000, v_s = 0.1 d/τ: grains at the wall are dragged up the pile; the pile grows 4.7 % during the "
        "movement and not after it stops; little movement during relaxation."),
    2: ("σ_zz during wall movement at a large velocity, v_s = 1e-2 d/τ (profile 1: the original packing).",
        "The original profile follows Vanel-Clement. After Δz = d the saturation stress has fallen by more than 3× "
        "to ≈ 11 mg/d² at R = 10 d (σ/(ρgR) ≈ 0.92-0.96, derived from the paper's pile height in REPRODUCTION.md), "
        "then rises to a steady state by t ≥ 700 τ (Δz = 7 d); "
        "the hydrostatic top disappears almost at once; the pile grows ≈ 3 %."),
    3: ("σ_zz during slow wall movement (v_s = 1e-4 and 5e-4 d/τ).",
        "The stress drops at the base first and the change propagates up the pile; the minimum (≈ 11 mg/d² at "
        "R = 10 d, σ/(ρgR) ≈ 0.92-0.96 derived) is reached near Δz ≈ 0.3 d for every v_s, and the stress rises "
        "again after Δz ≈ 1.6 d; at 5e-4 over 5.7 d the pile grows 3.3 %."),
    4: ("σ_zz after moving the wall for 1e3 τ and relaxing, fast and slow walls.",
        "v_s ≥ 1e-3 d/τ: the pile stays 3.7 % taller after relaxation and the larger v_s, the larger the final "
        "saturation stress; v_s < 1e-3: no height change, the packing stays near the minimum saturation stress."),
    5: ("The original packing against the same packing after wall movement and relaxation, with the fits the "
        "paper uses.",
        "The original packing fits Vanel-Clement very well; after v_s = 0.1 d/τ (Δz = 100 d) and relaxation it fits "
        "Janssen with κ = 0.44 (l/R = 2.27); after v_s = 5e-4 (Δz = 5.7 d) κ = 0.63 (l/R = 1.59), and Janssen "
        "overshoots the stress near the top."),
    6: ("Janssen length l and κ against the wall velocity, after relaxation.",
        "l grows and κ falls with increasing v_s (0.44 at 0.1 d/τ, 0.63 at 5e-4 d/τ); both far below the original "
        "packings' Vanel-Clement κ, 'slightly greater than 1' [8]."),
    7: ("σ_zz with the wall moving down (v_s = -1e-4 d/τ, every 1e2 τ).",
        "The stress rises at the base only, grows with the duration of the movement, for every v_s from -1e-1 to "
        "-1e-5 d/τ, and stays locked in after relaxation; |v_s| ≥ 1e-3 lowers the pile slightly."),
    8: ("δz, the vertical displacement of the grains, at a large velocity (v_s = 1e-2 d/τ): histograms and r-z maps, "
        "during the movement and on relaxation.",
        "Over 1e3 τ (Δz = 10 d) grains at the wall rise up to 7 d while the centre moves less than d; a second ring "
        "1-2 d in from the wall also rises; on relaxation the grains settle much less than they moved, the centre "
        "more than the wall."),
    9: ("δz at a low velocity (v_s = 5e-4 d/τ): histograms and r-z maps.",
        "Over 1.14e4 τ (Δz = 5.7 d) grains at the wall rise more than 5 d; no second ring; relaxation comes in "
        "discrete collective jumps, with a smaller wall-centre difference."),
    10: ("ζ = F_t/μF_n of bulk (solid), wall (dashed) and wall-top (dot-dashed) contacts.",
         "Original packing: bulk peak ≈ 0.2, wall peak ≈ 0.9, wall top far from 1. After upward movement (1e-2 over "
         "5 d, and 5e-4) all three peak at 1, with a subsidiary bulk peak where the original one was. After "
         "relaxation at 1e-2 the peak at 1 persists and low-ζ contacts are added; at 5e-4 nothing changes on "
         "relaxation."),
}

#: Fig. number -> the paper's conditions for that figure (its system: N = 50,000, R = 10 d, dt = 1e-4 τ,
#: unless named), quoted beside each granwall figure's own conditions.
PAPER_CONDITIONS = {
    1: "N = 20,000; v_s = 0.1 d/τ for 1e3 τ (Δz = 100 d), stopped, relaxed",
    2: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 1e-2 d/τ, profiles at t = 0, 100 τ (Δz = d) and 700 τ (Δz = 7 d)",
    3: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 1e-4 d/τ (every 200 τ) and 5e-4 d/τ (to 1.14e4 τ, Δz = 5.7 d)",
    4: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 1e-1 … 1e-5 d/τ for 1e3 τ, stopped, relaxed",
    5: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 0.1 d/τ over Δz = 100 d and 5e-4 d/τ over 5.7 d, stopped, relaxed",
    6: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s ≥ 1e-3 d/τ for 1e3 τ, 5e-4 d/τ for 1.14e4 τ, stopped, relaxed",
    7: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = -1e-4 d/τ, profiles every 1e2 τ",
    8: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 1e-2 d/τ for 1e3 τ, stopped, relaxed",
    9: "N = 50,000, R = 10 d, dt = 1e-4 τ; v_s = 5e-4 d/τ for 1.14e4 τ (Δz = 5.7 d), stopped, relaxed",
    10: "N = 50,000, R = 10 d, dt = 1e-4 τ; the original packing; v_s = 1e-2 d/τ (Δz = 5 d) and relaxed; "
        "5e-4 d/τ (Δz = 5 d)",
}


def _g(v) -> str:
    return f"{v:.3g}"


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and v != v)


def run_state(row: dict, with_time: bool = True) -> str:
    """A run's last state in a few words, from its runs-table row: 'original packing (settle end)' or
    '+0.1 d/τ over Δz = 1 d (10 τ), stopped at once, relaxed' (without ``with_time``: no duration,
    and the stop only when the wall decelerated)."""
    stage, v = row.get("stage"), row.get("wall_velocity")
    if _missing(v):
        return f"original packing ({stage} end)"
    text = f"{v:+.3g} d/τ"
    if not _missing(row.get("travel")):
        text += f" over Δz = {_g(row['travel'])} d"
    if with_time and not _missing(row.get("move_time")):
        text += f" ({_g(row['move_time'])} τ)"
    stop = row.get("stop_time")
    if not _missing(stop) and stop > 0:
        text += f", then to rest over {_g(stop)} τ"
    elif with_time:
        text += ", stopped at once"
    return text + (", relaxed" if str(stage).startswith("relax") else f", {stage} end")  # relax, relax_2, ...


def run_system(setup: dict) -> str:
    """'dt = 1e-4 τ; N = 1,000, R = 3 d' from a run's provenance row ``setup``."""
    parts = []
    if not _missing(setup.get("timestep")):
        parts.append(f"dt = {setup['timestep']:g} τ")
    if not _missing(setup.get("particles")) and not _missing(setup.get("radius")):
        parts.append(f"N = {int(setup['particles']):,}, R = {setup['radius']:g} d")
    return "; ".join(parts)


def figure_caption(stem: str, number: int, runs: list[tuple[dict, dict]]) -> str:
    """A granwall figure's caption: its runs' own conditions (each (runs-table row, provenance row):
    their states, then their systems), then the paper's figure and its conditions beside them."""
    states = " | ".join(dict.fromkeys(run_state(row) for row, _ in runs)) or "no run"
    systems = " | ".join(dict.fromkeys(s for _, setup in runs if (s := run_system(setup))))
    own = f"{states}; {systems}" if systems else states
    return f"{stem}: granwall, {own}. Beside it the paper's Fig. {number}: {PAPER_CONDITIONS[number]}."
