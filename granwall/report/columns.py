"""What every column of every analysis table means, with its unit: the report's "columns"
sections. Units: lengths d, times tau, forces mg, stresses mg/d^2, energies mgd.

``doc(table, column)`` looks in the table's own entries (the per-state observables' from the registry,
granwall.analysis.observe), then in the shared ones; ``undocumented``
lists what a set of tables has and this module does not explain (a test keeps it empty).
"""

from __future__ import annotations

import re

from granwall.analysis import observe

#: One line per table: what a row is.
TABLES = {
    "provenance": "one row per run: its parameters (params.json), base as built, engine and versions (manifest.json)",
    "runs": "one row per run: its state at its last stage end (a packing's settle, a motion's relax)",
    "fits": "one row per profile and model: the Janssen, eq. (1), and Vanel-Clement, eq. (2), fits",
    "fit_summary": "the report's fits table: one row per stage-end profile and model; parameters ± standard "
                   "error, 'undetermined' where the error exceeds the value",
    "profiles": "one row per horizontal slab of a profile (stage end or series block)",
    "force_balance": "one row per profile: force balance and the loads on each support",
    "heights": "one row per profile: pile height, packing fraction and the stress near the base",
    "regions": "one row per stage end with contacts: how many contacts each ζ region holds",
    "dz_stats": "one row per interval between snapshots: statistics of the grains' vertical displacement δz",
    "dz_hist": "one row per δz bin of an interval",
    "dz_map": "one row per (initial r, initial z) bin of an interval: the mean δz",
    "validity": "one row per stage-end state: the reasons not to take its numbers as results",
    "warnings": "one row per distinct WARNING line of a run's LAMMPS logs, with how many lines hold it",
    "summary": "the report's opening table: one row per run at its last stage end, each followed by the paper's "
               "row (↳ paper) for the nearest state the paper reports",
    "damaged": "one row per analysis step left out because an output file failed its check",
    "flags": "one row per flagged stage-end state: the mark its numbers carry in this report and why",
    "upward": "one row per upward run: saturation stress and pile height during and after the movement",
    "replicates": "one row per group of runs that differ only in the seed and per observable of the runs table: "
                  "its spread over the seeds",
    "fronts": "one row per upward run and 10 d band of height: the wall travel at which the band's mean σ_zz "
              "has gone half-way down to its minimum during the movement, and half-way back up (bottom-up: "
              "the travels grow with z)",
    "janssen_after_motion": "one row per upward run after relaxation, with its original packing's Vanel-Clement fit",
    "downward": "one row per downward run: the stress near the base before, during and after",
    "dz_rings": "one row per interval of a motion run: δz at the wall and in the centre",
    "zeta_peaks": "one row per region and stage end: the peak (most populated bin) of P(ζ) beside the mean",
}

#: Shared columns: name -> (unit, meaning).
SHARED = {
    "run": ("", "run folder name"),
    "kind": ("", "packing (pour and settle) or motion (wall movement from a packing)"),
    "status": ("", "run status from its manifest: done, failed, running, pending"),
    "packing": ("", "the packing run a motion run starts from"),
    "source": ("", "stage: a stage-end profile; series: a block averaged while the wall moves"),
    "label": ("", "stage label (fill, settle, move_wall, relax)"),
    "stage": ("", "stage label of the state the row describes"),
    "block": ("", "series block index (-1 for a stage end)"),
    "step": ("steps", "LAMMPS time step of the profile"),
    "time": ("τ", "simulated time since the packing's start"),
    "time_since_move": ("τ", "time since the wall began to move (empty for a packing)"),
    "travel": ("d", "wall displacement Δz since the packing (negative: down)"),
    "model": ("", "fitted form: janssen, eq. (1), or vanel_clement, eq. (2)"),
    "region": ("", "ζ region: bulk, wall or wall_top (see Regions)"),
    "interval": ("", "the two snapshots δz is taken between ('a -> b')"),
    "n": ("", "number of values (contacts, grains) counted"),
    "count": ("", "number of items in the bin or slab"),
    "density": ("1/unit of the variable", "histogram density: count / (total × bin width)"),
    "bin_lo": ("as the variable", "lower edge of the bin"), "bin_hi": ("as the variable", "upper edge of the bin"),
    "mean": ("as the variable", "mean"),
    "median": ("as the variable", "median"), "std": ("as the variable", "standard deviation"),
    "min": ("as the variable", "smallest value"), "max": ("as the variable", "largest value"),
    "q05": ("as the variable", "5 % quantile"), "q95": ("as the variable", "95 % quantile"),
    "flags": ("", "validity flags of the state, '; '-separated (see Flags)"),
    "n_flags": ("", "number of validity flags"),
    "max_overlap": ("d", "largest contact overlap of the stage-end state (pair, wall or floor)"),
    "warning": ("", "the WARNING line as LAMMPS wrote it"),
    "file": ("", "the damaged output file"), "reason": ("", "why the file failed its check"),
    "mark": ("", "the mark (⚠Fk) a flagged state's numbers carry in this report"),
    "wall_velocity": ("d/τ", "wall velocity v_s of the move (> 0 up, < 0 down; empty for a packing)"),
    "z0": ("d", "pile height used by the fit (top of the pile)"),
    "pile_height": ("d", "pile height z0: where the slab count falls to half its bulk value, + d/2"),
    "packing_fraction": ("", "bulk packing fraction φ (interior slabs)"),
    "sigma_base": ("mg/d²", "saturation stress: mean σ_zz over the 5 d from 1 d above the base top"),
    "sigma_bottom": ("mg/d²", "mean σ_zz over the 3 d just above the base top"),
    "sigma_above": ("mg/d²", "largest σ_zz above that 3 d band"),
    "sigma_hydrostatic": ("mg/d²", "weight over the cross-section N m g / (π R²): the most a pile at rest "
        "exerts on its base"),
    "closure_rms": ("weight", "force-balance closure: rms over the pile interior of (force from the stress "
                              "− weight above + wall force above) / total weight, 2 d windows"),
    "wall_fraction": ("", "side wall's upward force / weight of the mobile grains"),
    "base_load": ("mg", "force on the frozen base grains (fix freeze)"),
    "floor_load": ("mg", "the flat floor's upward force on grains under or beside the base"),
    "floor_contacts": ("", "mobile grains touching the flat floor"),
    "quiescent": ("", "E_k per grain at or below the stage's threshold at the stage end"),
    "ke_pp": ("mgd", "kinetic energy per grain at the stage end"),
}

#: Columns of one table: (table, name) -> (unit, meaning).
OWN = {
    # provenance
    ("provenance", "particles"): ("", "mobile grains N"),
    ("provenance", "diameter"): ("d", "grain diameter"),
    ("provenance", "density"): ("m/d³", "grain material density (6/π: m = 1 for d = 1)"),
    ("provenance", "radius"): ("d", "container radius R"),
    ("provenance", "wall_backend"): ("", "side-wall implementation (region: fix wall/gran/region; "
        "zcylinder; auto = region)"),
    ("provenance", "base_layout"): ("", "frozen base layout: lattice (closed to falling grains) or random"),
    ("provenance", "base_thickness"): ("d", "height of the frozen rough base"),
    ("provenance", "base_requested"): ("", "base grains the deck asked for"),
    ("provenance", "base_placed"): ("", "base grains actually placed (the log's GRANWALL-BASE line)"),
    ("provenance", "base_packing_fraction"): ("", "packing fraction of the base layer as built"),
    ("provenance", "base_wall_gap"): ("d", "clearance between the base grains and the side wall"),
    ("provenance", "contact_model"): ("", "contact law: hooke or hertz"),
    ("provenance", "kn"): ("mg/d", "normal spring constant"),
    ("provenance", "kt"): ("mg/d", "tangential spring constant"),
    ("provenance", "gamma_n"): ("1/τ", "normal damping"), ("provenance", "gamma_t"): ("1/τ", "tangential damping"),
    ("provenance", "mu"): ("", "grain-grain friction coefficient μ"),
    ("provenance", "mu_wall"): ("", "grain-wall friction coefficient μ_w"),
    ("provenance", "timestep"): ("τ", "integration time step dt"),
    ("provenance", "seed"): ("", "random seed (base and pour)"),
    ("provenance", "protocol"): ("", "the stages asked for, with their numbers"),
    ("provenance", "stages_run"): ("", "what each stage did: end time, E_k at its end, quiescent or not, wall travel"),
    ("provenance", "engine"): ("", "simulation engine and version (the manifest's versions)"),
    ("provenance", "granwall_version"): ("", "granwall version that ran the deck"),
    ("provenance", "granwall_commit"): ("", "granwall git commit that ran the deck, where the manifest records it"),
    ("provenance", "mpi_ranks"): ("", "MPI ranks"), ("provenance", "omp_threads"): ("", "OpenMP threads per rank"),
    ("provenance", "host"): ("", "machine the run ran on"),
    ("provenance", "started"): ("UTC", "start of the run"), ("provenance", "finished"): ("UTC", "end of the run"),
    ("provenance", "wall_seconds"): ("s", "wall-clock time of the run"),
    # runs
    ("runs", "move_time"): ("τ", "duration t_s of the wall movement"),
    ("runs", "stop_time"): ("τ", "time T over which the wall then decelerated to rest (0: stopped within one step)"),
    ("runs", "paper_fit"): ("", "the fit the paper uses for this state: vanel_clement (original packing), janssen "
                                "(after upward motion), none (downward)"),
    ("runs", "janssen_fit"): ("", "ok, or undetermined (a standard error above its value: no numbers given)"),
    ("runs", "vanel_clement_fit"): ("", "ok, or undetermined (a standard error above its value: no numbers given)"),
    ("runs", "janssen_l"): ("d", "Janssen length l"), ("runs", "janssen_l_stderr"): ("d", "standard error of l"),
    ("runs", "janssen_kappa"): ("", "κ = R / (2 μ_w l) of the Janssen fit"),
    ("runs", "janssen_kappa_stderr"): ("", "standard error of κ"),
    ("runs", "janssen_rms"): ("mg/d²", "rms residual of the Janssen fit"),
    ("runs", "vanel_clement_a"): ("d", "hydrostatic depth a of the Vanel-Clement fit"),
    ("runs", "vanel_clement_a_stderr"): ("d", "standard error of a"),
    ("runs", "vanel_clement_l"): ("d", "Janssen length l of the Vanel-Clement fit"),
    ("runs", "vanel_clement_l_stderr"): ("d", "standard error of that l"),
    ("runs", "vanel_clement_kappa"): ("", "κ = R / (2 μ_w l) of the Vanel-Clement fit"),
    ("runs", "vanel_clement_kappa_stderr"): ("", "standard error of that κ"),
    ("runs", "vanel_clement_rms"): ("mg/d²", "rms residual of the Vanel-Clement fit"),
    ("runs", "base_requested"): ("", "base grains asked for"), ("runs", "base_placed"): ("", "base grains placed"),
    ("runs", "warnings"): ("", "distinct WARNING lines in the run's LAMMPS logs (the warnings table counts "
                               "how many lines hold each)"),
    ("runs", "zeta_bulk"): ("", "mean ζ of the bulk contacts"),
    ("runs", "zeta_wall"): ("", "mean ζ of the wall contacts"),
    ("runs", "zeta_wall_top"): ("", "mean ζ of the wall-top contacts"),
    ("runs", "coulomb_bulk"): ("", "fraction of bulk contacts at the Coulomb criterion (ζ > 0.99)"),
    ("runs", "coulomb_wall"): ("", "fraction of wall contacts at the Coulomb criterion (ζ > 0.99)"),
    ("runs", "coulomb_wall_top"): ("", "fraction of wall-top contacts at the Coulomb criterion (ζ > 0.99)"),
    # fits
    ("fits", "n_points"): ("", "profile slabs fitted"),
    ("fits", "z_min"): ("d", "lowest fitted slab centre (base top + 3 d)"),
    ("fits", "z_max"): ("d", "highest fitted slab centre (z0 − 1 d)"),
    ("fits", "janssen_length"): ("d", "Janssen length l"),
    ("fits", "janssen_length_stderr"): ("d", "standard error of l"),
    ("fits", "a"): ("d", "hydrostatic depth a (Vanel-Clement only)"),
    ("fits", "a_stderr"): ("d", "standard error of a"),
    ("fits", "kappa"): ("", "κ = R / (2 μ_w l)"), ("fits", "kappa_stderr"): ("", "standard error of κ"),
    ("fits", "saturation_stress"): ("mg/d²", "fitted saturation stress ρg l (Janssen) or ρg (a + l) (Vanel-Clement)"),
    ("fits", "saturation_stress_stderr"): ("mg/d²", "standard error of the saturation stress"),
    ("fits", "rms"): ("mg/d²", "rms residual of the fit"),
    ("fits", "rho_g"): ("mg/d³", "bulk weight density ρg = φ × grain density × g, held fixed"),
    ("fits", "radius"): ("d", "container radius R"), ("fits", "mu_wall"): ("", "wall friction μ_w (for κ)"),
    ("fits", "quality"): ("", "ok, 'undetermined: <parameters>' (standard error above the value) or 'no "
        "fit: <reason>'"),
    ("fits", "paper_fit"): ("", "True where this model is the one the paper uses for this state"),
    ("fits", "error"): ("", "why the fit could not be made"),
    # the report's fits table (values are strings: 'value ± error' or 'undetermined')
    ("fit_summary", "paper's fit"): ("", "★: the fit the paper uses for this state (Vanel-Clement for the original "
                                         "packing, Janssen after upward motion); plotted in the figures"),
    ("fit_summary", "l"): ("d", "Janssen length l ± standard error"),
    ("fit_summary", "a"): ("d", "hydrostatic depth a ± standard error"),
    ("fit_summary", "kappa"): ("", "κ = R / (2 μ_w l) ± standard error"),
    ("fit_summary", "l/R"): ("", "l / R, the scaled Janssen length (the paper's R = 10 d)"),
    ("fit_summary", "saturation_stress"): ("mg/d²", "ρg l or ρg (a + l) ± standard error"),
    ("fit_summary", "rms"): ("mg/d²", "rms residual (kept for an undetermined fit: it says how well the form fits)"),
    ("fit_summary", "n_points"): ("", "profile slabs fitted"), ("fit_summary", "quality"): ("", "as in fits.quality"),
    # profiles
    ("profiles", "slab"): ("", "slab index (1 = bottom)"), ("profiles", "z"): ("d", "slab centre height"),
    ("profiles", "count"): ("", "grain centres in the slab"),
    ("profiles", "sigma_zz"): ("mg/d²", "vertical stress σ_zz = −Σ virial_zz / (π R² dz)"),
    ("profiles", "wall_fz"): ("mg", "side wall's vertical force on the slab's grains"),
    ("profiles", "packing_fraction"): ("", "count × π/6 d³ / (π R² dz)"),
    ("profiles", "force_stress"): ("mg", "vertical force through the plane from the stress, −Σ virial_zz / dz"),
    ("profiles", "force_balance"): ("mg", "weight of the grains above minus the wall's upward force on them"),
    # force_balance
    ("force_balance", "closure_max"): ("weight", "largest window closure error"),
    ("force_balance", "closure_rms_slab"): ("weight", "closure rms over single slabs"),
    ("force_balance", "closure_windows"): ("", "2 d windows in the closure"),
    ("force_balance", "weight"): ("mg", "weight of the mobile grains N m g"),
    ("force_balance", "wall_fz"): ("mg", "side wall's upward force on the grains (> 0 holds the pile up)"),
    ("force_balance", "under_base"): ("", "mobile grains below the base top"),
    ("force_balance", "support_by_difference"): ("mg", "weight − wall_fz: what base and floor carry together"),
    ("force_balance", "support_residual"): ("", "(weight − wall − base − floor) / weight: ~0 at rest"),
    ("force_balance", "base_fraction"): ("", "base_load / weight"),
    ("force_balance", "floor_fraction"): ("", "floor_load / weight"),
    ("force_balance", "log_base_load"): ("mg", "base load as the log reports it (same as base_load)"),
    ("force_balance", "log_wall_fz"): ("mg", "the log's total wall force (thermo v_wall_fz)"),
    ("force_balance", "log_wall_contacts"): ("", "the log's wall contact count"),
    # heights
    ("heights", "log_z_max"): ("d", "highest grain centre (thermo v_z_max)"),
    # zeta
    ("regions", "bulk"): ("", "bulk contacts (grain-grain, both grains ≥ 2 d from the wall, middle half of the pile)"),
    ("regions", "wall"): ("", "wall contacts in the middle half of the pile"),
    ("regions", "wall_top"): ("", "wall contacts in the top 15 % of the pile"),
    ("regions", "z0"): ("d", "pile height the regions are measured from"),
    ("zeta_peaks", "peak"): ("", "centre of the most populated ζ bin (bins 0.04 wide)"),
    ("zeta_peaks", "top_bin"): ("", "P(ζ) in the top bin (0.96-1) over its mean over 0.3-0.9: > 1 a peak at the Coulomb "
                                    "limit, ~1 none, < 1 a deficit (less noisy than the most populated bin)"),
    ("zeta_peaks", "mean"): ("", "mean ζ"), ("zeta_peaks", "coulomb_fraction"): ("", "fraction at ζ > 0.99"),
    ("zeta_peaks", "paper"): ("", "the paper's statement for this region and state (Fig. 10, Sec. V)"),
    # dz
    ("dz_stats", "z_start_min"): ("d", "grains starting below this height are left out (the paper's z ≥ 10 d)"),
    ("dz_stats", "z_image_max"): ("d", "top of the r-z map (the paper leaves out the top ~16 d)"),
    ("dz_stats", "n"): ("", "grains counted"),
    **{("dz_stats", k): ("d", f"{v} of δz over the counted grains") for k, v in
       (("mean", "mean"), ("std", "standard deviation"), ("min", "smallest"), ("max", "largest"),
        ("q05", "5 % quantile"), ("median", "median"), ("q95", "95 % quantile"))},
    ("dz_hist", "z_start_min"): ("d", "as in dz_stats"), ("dz_hist", "z_image_max"): ("d", "as in dz_stats"),
    ("dz_hist", "bin_lo"): ("d", "δz bin lower edge"), ("dz_hist", "bin_hi"): ("d", "δz bin upper edge"),
    ("dz_hist", "density"): ("1/d", "P(δz)"),
    ("dz_map", "z_start_min"): ("d", "as in dz_stats"), ("dz_map", "z_image_max"): ("d", "as in dz_stats"),
    ("dz_map", "r_lo"): ("d", "initial radius, bin lower edge"),
    ("dz_map", "r_hi"): ("d", "initial radius, upper edge"),
    ("dz_map", "z_lo"): ("d", "initial height, bin lower edge"),
    ("dz_map", "z_hi"): ("d", "initial height, upper edge"),
    ("dz_map", "n"): ("", "grains in the bin"), ("dz_map", "mean_dz"): ("d", "mean δz of the bin"),
    ("dz_rings", "wall_ring_dz"): ("d", "mean δz of grains starting within 1 d of the wall"),
    ("dz_rings", "second_ring_dz"): ("d", "mean δz of grains starting 1-2 d from the wall"),
    ("dz_rings", "centre_dz"): ("d", "mean δz of grains starting at r < R/2"),
    ("dz_rings", "max"): ("d", "largest δz"), ("dz_rings", "median"): ("d", "median δz"),
    # damaged
    ("damaged", "step"): ("", "the analysis step left out (its observables are missing for this run)"),
    # flags
    ("flags", "state"): ("", "the stage-end state flagged"),
    ("flags", "reason"): ("", "the validity flags of that state, '; '-separated"),
    ("warnings", "count"): ("", "how many lines of the run's LAMMPS logs (every try) hold this warning"),
    # the report's opening table (values are text: granwall's number, or the paper's statement)
    ("summary", "run"): ("", "run folder name; '↳ paper': the paper's values for the state above"),
    ("summary", "state"): ("", "the run's last state (wall velocity, travel, relaxed); for the paper, the "
                               "conditions of the state it reports (N = 50,000, R = 10 d, dt = 1e-4 τ)"),
    ("summary", "z0"): ("d", "pile height (a motion run: its change from the original packing, %)"),
    ("summary", "sigma_base"): ("mg/d²", "saturation stress σ_base (and σ_base / ρgR, ρg = φ × grain density "
                                         "× g: compare this across radii)"),
    ("summary", "wall share"): ("%", "side wall's upward force / weight of the mobile grains"),
    ("summary", "kappa"): ("", "κ = R / (2 μ_w l) ± standard error of the fit the paper uses for the state: J "
                               "Janssen (after upward motion), VC Vanel-Clement (original packing)"),
    ("summary", "zeta wall"): ("", "mean ζ = F_t / (μ_w F_n) of the wall contacts (the paper: the peak of P(ζ))"),
    ("summary", "zeta bulk"): ("", "mean ζ = F_t / (μ F_n) of the bulk contacts (the paper: the peak of P(ζ))"),
    # report comparison tables
    ("replicates", "group"): ("", "the group's first run, and how many other seeds it has"),
    ("replicates", "seeds"): ("", "the seeds of the group's runs"),
    ("replicates", "flagged"): ("", "members with a validity flag"),
    ("replicates", "observable"): ("", "the runs table's column (its unit there)"),
    ("replicates", "n"): ("", "members with a value"),
    ("replicates", "mean"): ("", "mean over the members, in the observable's unit"),
    ("replicates", "std"): ("", "sample standard deviation over the members (n - 1), in the observable's unit"),
    ("replicates", "min"): ("", "smallest member value"),
    ("replicates", "max"): ("", "largest member value"),
    ("fronts", "band"): ("d", "the band of height z_lo-z_hi (slab centres)"),
    ("fronts", "sigma_orig"): ("mg/d²", "the band's mean σ_zz in the original packing"),
    ("fronts", "sigma_min"): ("mg/d²", "its smallest value during the movement (series)"),
    ("fronts", "travel_at_min"): ("d", "wall travel Δz at that minimum"),
    ("fronts", "travel_half_drop"): ("d", "first travel at which it has gone half-way from sigma_orig to sigma_min"),
    ("fronts", "sigma_end"): ("mg/d²", "its value in the last profile of the movement"),
    ("fronts", "travel_half_rise"): ("d", "first travel after the minimum at which it has come half-way back up to "
                                          "sigma_end; empty where it came back by less than a tenth of its drop"),
    ("upward", "travel_total"): ("d", "the wall's travel at the end of the movement"),
    ("upward", "sigma_orig"): ("mg/d²", "saturation stress σ_base of the original packing"),
    ("upward", "sigma_min"): ("mg/d²", "smallest σ_base during the first 1.6 d of the movement (series; report.paper.MIN_WINDOW, as the claims)"),
    ("upward", "travel_at_min"): ("d", "wall travel Δz at that minimum (paper: ≈ 0.3 d for every v_s)"),
    ("upward", "sigma_min/(rho g R)"): ("", "the minimum scaled by ρgR (ρg = φ × grain density × g; paper: 11 mg/d² "
                                             "at R = 10 d, 0.92-0.96)"),
    ("upward", "drop"): ("", "σ_orig / σ_min (paper, Fig. 2: more than 3)"),
    ("upward", "sigma_end_move"): ("mg/d²", "σ_base at the end of the movement"),
    ("upward", "sigma_relaxed"): ("mg/d²", "σ_base after relaxation"),
    ("upward", "height_move"): ("%", "pile height change at the end of the movement (paper: +3 % at 1e-2, "
        "+3.3 % at 5e-4, "
                                     "+4.7 % at 0.1 for N = 20,000)"),
    ("upward", "height_relaxed"): ("%", "pile height change after relaxation (paper: +3.7 % for v_s ≥ 1e-3 "
        "after 1e3 τ; "
                                        "none below)"),
    ("janssen_after_motion", "kappa"): ("", "κ of the Janssen fit after relaxation ± standard error (paper: 0.44 at "
                                            "0.1 d/τ, 0.63 at 5e-4 d/τ)"),
    ("janssen_after_motion", "l/R"): ("", "l / R after relaxation (paper: 2.27 at 0.1, 1.59 at 5e-4)"),
    ("janssen_after_motion", "janssen_rms"): ("mg/d²", "rms residual of the Janssen fit after relaxation"),
    ("janssen_after_motion", "vc_rms"): ("mg/d²", "rms residual of the Vanel-Clement fit after relaxation"),
    ("janssen_after_motion", "orig_vc_a/R"): ("", "a / R of the original packing's Vanel-Clement fit"),
    ("janssen_after_motion", "orig_vc_kappa"): ("", "κ of the original packing's Vanel-Clement fit (paper [8]: "
                                                    "slightly above 1)"),
    ("downward", "sigma_bottom_orig"): ("mg/d²", "σ_zz in the bottom 3 d of the original packing"),
    ("downward", "sigma_bottom_move"): ("mg/d²", "the same at the end of the movement"),
    ("downward", "sigma_bottom_relaxed"): ("mg/d²", "the same after relaxation"),
    ("downward", "kept"): ("", "(relaxed − original) / (end of move − original): share of the rise locked in "
                               "(paper: the extra stress is locked in)"),
    ("downward", "sigma_above_orig"): ("mg/d²", "largest σ_zz above the bottom 3 d, original packing"),
    ("downward", "sigma_above_relaxed"): ("mg/d²", "the same after relaxation (paper: unchanged away from the base)"),
    ("downward", "height_relaxed"): ("%", "pile height change after relaxation (paper: slightly lower for "
        "|v_s| ≥ 1e-3)"),
}

# the per-state observables document their own tables and columns (analysis.observe)
TABLES |= observe.tables()
OWN |= observe.columns()

_MARKS = re.compile(r" ⚠F\d+$")


def doc(table: str, column: str) -> tuple[str, str] | None:
    """(unit, meaning) of ``column`` in ``table``; None when undocumented."""
    return OWN.get((table, column)) or SHARED.get(column)


def rows(table: str, columns) -> list[tuple[str, str, str]]:
    """(column, unit, meaning) for each of ``columns`` (undocumented ones say so)."""
    out = []
    for col in columns:
        unit, meaning = doc(table, col) or ("?", "(not documented)")
        out.append((str(col), unit or "–", meaning))
    return out


def undocumented(frames: dict) -> list[str]:
    """'table.column' for every column of ``frames`` (name -> DataFrame) with no entry here."""
    return [f"{name}.{col}" for name, df in frames.items() for col in df.columns if doc(name, col) is None]
