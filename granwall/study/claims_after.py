"""Claims 16-38 of Landry & Grest (2004) as data: relaxation and the Janssen form, the pile height,
downward motion, particle rearrangement and the Coulomb criterion (the vocabulary and the tolerances:
granwall.study.claims_schema, granwall.study.claims_data)."""

from __future__ import annotations

from granwall.study.claims_schema import DOWN, TS, TS_TRAVEL, UP, Obs, Part, State, Test, c, st

T_UP = st(TS, TS_TRAVEL, text="v_s = 0.1, 1e-2, 1e-3 for t_s = 1e3 tau (100, 10, 1 d), relaxed", **UP)
SLOW_LONG = st((5e-4,), 5.7, text="v_s = 5e-4 over 5.7 d (t = 1.14e4 tau), relaxed", **UP)
FIG7 = st((-1e-4,), -0.1, "move_wall", "v_s = -1e-4 for t_s = 1e3 tau (Fig. 7)", **DOWN)
DOWN_ANY = st((), None, "relax", "every downward v_s (-1e-1 to -1e-5), relaxed", **DOWN)
FIG10B = st((1e-2,), 5.0, "move_wall", "v_s = 1e-2, Delta z = 5 d, end of the move (Fig. 10b)", **UP)
FIG10C = st((1e-2,), 5.0, "relax", "v_s = 1e-2, Delta z = 5 d, relaxed (Fig. 10c)", **UP)
FIG10D = st((5e-4,), 5.0, "move_wall", "v_s = 5e-4, Delta z = 5 d, end of the move (Fig. 10d)", **UP)
FIG10D_R = st((5e-4,), 5.0, "relax", "v_s = 5e-4, Delta z = 5 d, relaxed (Fig. 10d)", **UP)
FIG8 = st((1e-2,), 10.0, "move_wall", "v_s = 1e-2 for 1e3 tau, Delta z = 10 d (Fig. 8)", **UP)
FIG9 = st((5e-4,), 5.7, "move_wall", "v_s = 5e-4 over 5.7 d (Fig. 9)", **UP)
WALL, SECOND, CENTRE = ("wall",), ("second",), ("centre",)


def col(table, column, err="", model="", region="", label="") -> Obs:
    return Obs("col", (table, column, err, model, region), label)


CLAIMS = (
    c(16, "3.3", "abstract", "For every velocity the stress after motion is fundamentally different from the "
      "original packing's", "fig04_final_profiles",
      Part("relaxed sigma_base well below the original", "fundamentally different",
           st((), None, text="every upward move, relaxed", **UP),
           Obs("ratio_to_original", ("sigma_base",), "relaxed / original sigma_base"), Test("below", hi=0.7))),
    c(17, "3.3", "Sec. III, Fig. 5a", "After fast motion and relaxation the profile fits Janssen well, kappa = 0.44 "
      "(l/R = 2.27)", "fig05_fits_<run>, fig06_kappa",
      Part("kappa after 0.1 d/tau over 100 d", "kappa = 0.44",
           st((0.1,), 100.0, text="v_s = 0.1 for 1e3 tau, Delta z = 100 d, relaxed", **UP),
           col("runs", "janssen_kappa", "janssen_kappa_stderr", label="Janssen kappa"), Test("between", lo=0.40, hi=0.48)),
      Part("the Janssen fit is good there", "fits well",
           st((0.1,), 100.0, text="v_s = 0.1 for 1e3 tau, Delta z = 100 d, relaxed", **UP),
           col("runs", "janssen_rms", label="Janssen rms (mg/d^2)"), Test("below", hi=1.0))),
    c(18, "3.3", "Sec. III, Fig. 5b", "After slow motion deviations remain: kappa = 0.63 at 5e-4 over 5.7 d "
      "(l/R = 1.59), and the Janssen fit overshoots near the top", "fig05_fits_<run>",
      Part("kappa after 5e-4 over 5.7 d", "kappa = 0.63", SLOW_LONG,
           col("runs", "janssen_kappa", "janssen_kappa_stderr", label="Janssen kappa"), Test("between", lo=0.57, hi=0.69)),
      Part("a poorer Janssen fit than after the fast wall", "deviations remain", SLOW_LONG,
           col("runs", "janssen_rms", label="Janssen rms (mg/d^2)"), Test("above", lo=1.0))),
    c(19, "3.3", "Sec. III, Fig. 6", "kappa falls as v_s rises (l grows); the kappas are well below the original "
      "packing's ~1", "fig06_kappa",
      Part("kappa falls with v_s at t_s = 1e3 tau", "falls with v_s", T_UP,
           col("runs", "janssen_kappa", "janssen_kappa_stderr", label="Janssen kappa"), Test("decreasing")),
      Part("relaxed kappa below the original packing's", "well below the original's",
           st((), None, text="every upward move, relaxed", **UP),
           Obs("kappa_over_original", label="relaxed Janssen kappa / original Vanel-Clement kappa"),
           Test("below", hi=0.9))),
    c(20, "3.3", "Sec. III, Fig. 4a; conclusions", "After relaxation, packings moved faster have the larger saturation "
      "stress (v_s >= 1e-3, t_s = 1e3 tau); fast packings' stress rises on relaxation", "fig04_final_profiles",
      Part("relaxed sigma_base rises with v_s", "larger for larger v_s", T_UP,
           col("heights", "sigma_base", label="relaxed sigma_base (mg/d^2)"), Test("increasing")),
      Part("the fast wall's stress rises on relaxation", "rises on relaxation",
           st((0.1,), 100.0, text="v_s = 0.1 for 1e3 tau, relaxed", **UP),
           Obs("relax_change", label="relaxed / end-of-move sigma_base - 1"), Test("above", lo=0.1))),
    c(21, "3.3", "Sec. III, Fig. 4b", "Slow walls (v_s < 1e-3, t_s = 1e3 tau) leave the packing in the minimum-stress "
      "state; a partly changed profile (1e-4) is stable; after the long 5e-4 move the stress does not change on "
      "relaxation", "fig04_final_profiles",
      Part("5e-4 for 1e3 tau stays at the minimum", "minimum-stress state",
           st((5e-4,), 0.5, text="v_s = 5e-4 for 1e3 tau (0.5 d), relaxed", **UP),
           Obs("over_min", label="relaxed sigma_base / series minimum - 1"), Test("below", hi=0.1)),
      Part("1e-4 for 1e3 tau: stable on relaxation", "stable",
           st((1e-4,), 0.1, text="v_s = 1e-4 for 1e3 tau (0.1 d), relaxed", **UP),
           Obs("relax_change", label="relaxed / end-of-move sigma_base - 1"), Test("between", lo=-0.05, hi=0.05)),
      Part("5e-4 over 5.7 d: unchanged on relaxation", "unchanged", SLOW_LONG,
           Obs("relax_change", label="relaxed / end-of-move sigma_base - 1"), Test("between", lo=-0.05, hi=0.05))),
    c(22, "3.3", "Sec. II", "Relaxation is short: usually less than 10 tau", "validity; heights (stage times)",
      Part("most relaxations end within 10 tau", "usually < 10 tau",
           st((), None, text="every upward move, instant stop, relaxed", **UP),
           Obs("relax_time", label="time to E_k <= 1e-8 mgd (tau; a relaxation that never settled counts as longer)"),
           Test("share", hi=10.0, tol=0.5), ok_flags=("not quiescent",))),
    c(23, "3.3", "ref. [20]", "Hertzian springs: 'no substantial difference'", "docs/accuracy.md (no committed table)",
      Part("relaxed sigma_base with Hertzian springs within 10 % of Hookean", "no substantial difference",
           st((), None, text="any upward move with Hertzian contacts, relaxed", contact="hertz", **UP),
           Obs("col", ("heights", "sigma_base"), "relaxed sigma_base (mg/d^2)"), Test("constant", tol=0.1)),
      note="docs/accuracy.md's Hertz variant ([acc], R = 3 d, one packing) did not settle, and its control at "
           "identical physics (omp2) already scatters kappa by 25 %: inconclusive there too"),
    c(24, "3.4", "Fig. 1; Sec. III; Fig. 4a", "Fast wall: +4.7 % during the motion, unchanged by relaxation (0.1, "
      "100 d); +3 % at 1e-2 over 7-10 d; +3.7 % after relaxation for v_s >= 1e-3 over 1e3 tau", "heights",
      Part("+4.7 % at the end of 0.1 over 100 d", "+4.7 %",
           st((0.1,), 100.0, "move_wall", "v_s = 0.1, Delta z = 100 d, end of the move (Fig. 1)", **UP),
           Obs("height_change", label="pile height change (%)"), Test("between", lo=4.2, hi=5.2)),
      Part("+3 % at 1e-2 over 10 d", "+3 %", st((1e-2,), 10.0, "move_wall", "v_s = 1e-2 for 1e3 tau (10 d)", **UP),
           Obs("height_change", label="pile height change (%)"), Test("between", lo=2.7, hi=3.3)),
      Part("+3.7 % after relaxation, v_s >= 1e-3 for 1e3 tau", "+3.7 %", T_UP,
           Obs("height_change", label="pile height change (%)"), Test("between", lo=3.3, hi=4.1))),
    c(25, "3.4", "Secs. II-III; Fig. 3b", "Slow wall: +3.3 % at 5e-4 over 5.7 d; v_s < 1e-3 over 1e3 tau: no change "
      "in height", "heights",
      Part("+3.3 % at 5e-4 over 5.7 d", "+3.3 %", SLOW_LONG, Obs("height_change", label="pile height change (%)"),
           Test("between", lo=3.0, hi=3.6)),
      Part("no change at 5e-4 for 1e3 tau", "unchanged", st((5e-4,), 0.5, text="v_s = 5e-4 for 1e3 tau, relaxed", **UP),
           Obs("height_change", label="pile height change (%)"), Test("between", lo=-0.1, hi=0.1))),
    c(26, "3.4", "Sec. III", "Downward: v_s >= 1e-3 lowers the height slightly (and densifies the bottom)", "heights",
      Part("the height falls slightly", "slightly lower", DOWN_ANY, Obs("height_change", label="pile height change (%)"),
           Test("between", lo=-3.0, hi=0.0))),
    c(27, "3.5", "Fig. 7", "Downward: the stress rises at the base only; the rest of the profile is unchanged",
      "fig07_downward",
      Part("sigma_zz just above the base unchanged", "unchanged above the base", FIG7,
           Obs("ratio_to_original", ("sigma_above",), "sigma_above / original"), Test("between", lo=0.9, hi=1.1)),
      Part("the bottom stress rises", "rises at the base", FIG7,
           Obs("ratio_to_original", ("sigma_bottom",), "sigma_bottom / original"), Test("above", lo=1.1))),
    c(28, "3.5", "Sec. III", "The rise grows with the duration of the motion, for every velocity from -1e-1 to -1e-5",
      "fig07_downward",
      Part("the bottom stress grows with the travel", "grows with duration", DOWN_ANY,
           Obs("ratio_to_original", ("sigma_bottom",), "sigma_bottom / original"),
           Test("increasing", over="abs_travel"))),
    c(29, "3.5", "Fig. 7; Sec. III", "The extra stress is locked in after relaxation", "fig07_downward",
      Part("the bottom stress's rise kept on relaxation", "locked in", DOWN_ANY,
           Obs("bottom_kept", label="share of the bottom stress's rise kept"), Test("above", lo=0.9))),
    c(30, "3.6", "Sec. IV, Fig. 8", "Upward motion drags a ring at the wall up; the bulk moves up only slowly; at 1e-2 "
      "over 10 d grains rise up to 7 d", "fig08_dz_<run>",
      Part("the wall ring rises well ahead of the centre", "a ring ahead, bulk slow", FIG8,
           Obs("ring_lead", WALL, "wall ring dz / centre dz"), Test("above", lo=2.0)),
      Part("grains rise up to 7 d", "up to 7 d", FIG8,
           Obs("dz_max", label="largest dz (d)"), Test("between", lo=6.3, hi=7.7))),
    c(31, "3.6", "Sec. IV, Figs. 8-9", "At high speed a second ring 1-2 d in from the wall also moves up; at 5e-4 "
      "there is none", "fig08_dz_<run>",
      Part("the second ring ahead of the centre at 1e-2", "second ring moves", FIG8,
           Obs("ring_lead", SECOND, "second ring dz / centre dz"), Test("above", lo=1.3)),
      Part("no second ring at 5e-4", "none", FIG9,
           Obs("ring_lead", SECOND, "second ring dz / centre dz"), Test("below", hi=1.3))),
    c(32, "3.6", "Figs. 8c-d, 9c-d", "On relaxation grains settle much less than they moved, the centre more than the "
      "wall", "fig08_dz_<run>",
      Part("settling much less than the rise (1e-2, 10 d)", "much less", st((1e-2,), 10.0, text="Fig. 8c", **UP),
           Obs("settle_ratio", label="|mean dz on relaxation| / mean dz during the move"), Test("below", hi=0.1)),
      Part("the centre settles more than the wall ring (1e-2, 10 d)", "centre more", st((1e-2,), 10.0, text="Fig. 8d",
                                                                                        **UP),
           Obs("centre_settles_more", label="wall-ring dz - centre dz on relaxation (d)"), Test("above", lo=0.0))),
    c(33, "3.6", "abstract; conclusions", "At equal wall travel the structure hardly depends on v_s", "dz_stats",
      Part("wall-ring dz the same at every v_s after 0.3 d", "hardly depends",
           st((), 0.3, "move_wall", "every upward v_s, Delta z = 0.3 d", **UP),
           Obs("dz_ring", WALL, "wall ring dz (d)"), Test("constant", tol=0.1)),
      Part("centre dz the same at every v_s after 0.3 d", "hardly depends",
           st((), 0.3, "move_wall", "every upward v_s, Delta z = 0.3 d", **UP),
           Obs("dz_ring", CENTRE, "centre dz (d)"), Test("constant", tol=0.1)),
      Part("the height change the same at every v_s after 1.6 d", "hardly depends",
           st((), 1.6, "move_wall", "every upward v_s, Delta z = 1.6 d", **UP),
           Obs("height_change", label="pile height change (%)"), Test("constant", tol=0.1))),
    c(34, "3.7", "Fig. 10b, d; abstract", "Upward motion drives bulk, wall and wall-top zeta to Coulomb, with the peak "
      "at 1, at 1e-2 and at 5e-4; it greatly increases the contacts at Coulomb", "fig10_zeta_<run>",
      *(Part(f"{region} P(zeta) peaks at Coulomb at {name}", "peak at 1", state,
             Obs("zeta_top_bin", (region,), f"{region} top bin / plateau"), Test("above", lo=1.5))
        for state, name in ((FIG10B, "1e-2"), (FIG10D, "5e-4")) for region in ("bulk", "wall", "wall_top")),
      Part("the wall's share at Coulomb grows > 10x", "greatly increases", FIG10B,
           Obs("coulomb_gain", ("wall",), "wall share at Coulomb / original"), Test("above", lo=10.0))),
    c(35, "3.7", "Sec. V, Fig. 10b", "A subsidiary bulk peak stays where the original peak was", "zeta_hist",
      Part("a bulk maximum near 0.2 besides the top bin", "subsidiary peak", FIG10B,
           Obs("subsidiary_peak", label="bulk P(zeta) max over 0.1-0.4 / the higher of its 0-0.04 bin and its min over 0.4-0.8"), Test("above", lo=1.2))),
    c(36, "3.7", "Fig. 10c", "After relaxation at 1e-2 the peak at 1 persists; more contacts at very low zeta",
      "fig10_zeta_<run>",
      Part("the wall peak at Coulomb persists", "peak persists", FIG10C,
           Obs("zeta_top_bin", ("wall",), "wall top bin / plateau"), Test("above", lo=1.5)),
      Part("more wall contacts (new ones, at low zeta)", "more low-zeta contacts", FIG10C,
           Obs("zeta_n_change", ("wall",), "wall contacts relaxed / end of move - 1"), Test("above", lo=0.0))),
    c(37, "3.7", "Fig. 10d", "At 5e-4 the distribution does not change at all on relaxation", "fig10_zeta_<run>",
      Part("the wall mean zeta unchanged", "unchanged", FIG10D_R,
           Obs("zeta_change", ("wall", "mean"), "wall mean zeta relaxed / end of move - 1"),
           Test("between", lo=-0.05, hi=0.05)),
      Part("the wall peak at Coulomb unchanged", "unchanged", FIG10D_R,
           Obs("zeta_change", ("wall", "top_bin"), "wall top bin relaxed / end of move - 1"),
           Test("between", lo=-0.1, hi=0.1))),
    c(38, "3.7", "Secs. III, V; conclusions", "Driving the wall contacts to Coulomb makes fast-moved packings "
      "Janssen-like; the unchanged distribution may explain why slow ones are not", "zeta_summary, fits",
      Part("more wall contacts near Coulomb, more Janssen-like (every relaxed upward state)", "Coulomb -> Janssen",
           st((), None, text="every upward move, relaxed", **UP),
           Obs("zeta_above", ("wall", 0.9), "wall share above 0.9"),
           Test("anticorrelated", other=Obs("col", ("runs", "janssen_rms"), "Janssen rms"))),
      Part("the slow packing less Janssen-like than the fast one", "slow not Janssen", SLOW_LONG,
           col("runs", "janssen_rms", label="Janssen rms (mg/d^2)"), Test("above", lo=1.0))),
)

__all__ = ["CLAIMS", "State"]
