"""Every claim of Landry & Grest, PRE 69, 031303 (2004) that REPRODUCTION.md confronts, as data.

Each claim: where the paper makes it, what it says, the report's figure, and its parts (sub-claims),
each with the paper's state (granwall.study.claims_schema.State), the observable (a query on the
analysis tables, granwall.study.claims_observe) and the test that decides it. t_s = 1e3 tau, the
paper's usual duration of the wall's movement, is a travel of v_s x 1e3 tau. Tolerances: a value
the paper gives is matched within +-10 % (its figures are read to about that), "slightly" and
"hardly" are 10 %, "near"/"close to" a zeta is +-0.1, "far from Coulomb" is below 0.5.
"""

from __future__ import annotations

from granwall.study.claims_schema import PACKING, UP, Obs, Part, Test, c, st

#: Claims 1-15: the original packing and the stress during upward motion.
CLAIMS = (
    # ---- 3.1 the original packing -------------------------------------------------------------
    c(1, "3.1", "abstract; Sec. III; Fig. 5a",
      "A hydrostatic-like top crosses over to a depth-independent stress; the profile fits the Vanel-Clement form, "
      "Eq. (2), very well", "fig02_profiles_packing-*, fig04_final_profiles",
      Part("Vanel-Clement fits far better than Janssen", "fits very well", PACKING,
           Obs("rms_ratio", label="Vanel-Clement rms / Janssen rms"), Test("below", hi=0.7)),
      Part("the stress is flat at depth", "depth-independent", PACKING,
           Obs("flatness", label="|sigma_bottom - sigma_above| / sigma_above"), Test("below", hi=0.05))),
    c(2, "3.1", "Fig. 2",
      "The original saturation stress is more than 3 x 11 = 33 mg/d^2 (it 'decreased by more than a factor of three "
      "to 11')", "fits (vanel_clement saturation_stress)",
      Part("original saturation stress > 33 mg/d^2 at R = 10 d (a of the Vanel-Clement form need not scale with R, "
           "so no scaled form)", "> 33 mg/d^2", PACKING,
           Obs("col", ("fits", "saturation_stress", "saturation_stress_stderr", "vanel_clement"),
               "Vanel-Clement saturation stress (mg/d^2)"), Test("above", lo=33.0), scale="R10")),
    c(3, "3.1", "Sec. III (on Fig. 6), Ref. [8]",
      "kappa of the original packing's Vanel-Clement fit is slightly greater than 1", "fits, runs",
      Part("Vanel-Clement kappa slightly above 1", "kappa slightly > 1", PACKING,
           Obs("col", ("runs", "vanel_clement_kappa", "vanel_clement_kappa_stderr"), "Vanel-Clement kappa"),
           Test("between", lo=1.0, hi=1.3))),
    c(4, "3.1", "Sec. V, Fig. 10a", "zeta in the bulk peaks near 0.2: most forces far from Coulomb",
      "fig10_zeta_packing-*", 
      Part("bulk P(zeta) peaks near 0.2", "peak ~ 0.2", PACKING, Obs("zeta_peak", ("bulk",), "bulk peak of P(zeta)"),
           Test("between", lo=0.1, hi=0.3)),
      Part("few bulk contacts at Coulomb", "far from Coulomb", PACKING,
           Obs("col", ("zeta_summary", "coulomb_fraction", "", "", "bulk"), "bulk share at Coulomb"),
           Test("below", hi=0.05))),
    c(5, "3.1", "Sec. V, Fig. 10a", "zeta at the wall in the centre of the pile peaks at ~0.9, close to Coulomb",
      "fig10_zeta_packing-*",
      Part("wall P(zeta) peaks at ~0.9", "peak ~ 0.9", PACKING, Obs("zeta_peak", ("wall",), "wall peak of P(zeta)"),
           Test("between", lo=0.8, hi=1.0)),
      Part("wall mean zeta near Coulomb", "close to Coulomb", PACKING,
           Obs("col", ("zeta_summary", "mean", "", "", "wall"), "wall mean zeta"), Test("above", lo=0.7))),
    c(6, "3.1", "Sec. V, Fig. 10a", "At the top of the pile the wall forces are far from Coulomb",
      "fig10_zeta_packing-*",
      Part("wall-top mean zeta far from 1", "far from Coulomb", PACKING,
           Obs("col", ("zeta_summary", "mean", "", "", "wall_top"), "wall-top mean zeta"), Test("below", hi=0.5))),
    # ---- 3.2 upward motion: during the movement ---------------------------------------------
    c(7, "3.2", "Sec. III, Fig. 2", "The linear (hydrostatic) region disappears almost immediately once the wall moves",
      "fig02_profiles_<run>",
      Part("sigma_base half-way down within 0.1 d of travel at 1e-2", "almost immediately",
           st((1e-2,), 0.3, "series", "v_s = 1e-2, the first 0.3 d of the move", **UP),
           Obs("travel_half_drop", label="travel to half the drop (d)"), Test("below", hi=0.1))),
    c(8, "3.2", "Figs. 2, 3", "The saturation stress first falls to a minimum, ~11 mg/d^2 at R = 10 d "
      "(sigma / (rho g R) = 0.92-0.96, derived in section 1)", "series_heights; heights (series)",
      Part("a minimum more than 3x below the original", "drop > 3x",
           st((1e-2, 5e-4), 0.3, "series", "v_s = 1e-2 (Fig. 2) and 5e-4 (Fig. 3b)", **UP),
           Obs("drop", label="original / minimum sigma_base"), Test("above", lo=3.0)),
      Part("the minimum, scaled", "11 mg/d^2, 0.92-0.96 rho g R",
           st((1e-2, 5e-4), 0.3, "series", "v_s = 1e-2 (Fig. 2) and 5e-4 (Fig. 3b)", **UP),
           Obs("series_min_scaled", label="minimum sigma_base / (rho g R)"), Test("between", lo=0.83, hi=1.06),
           scale="scaled")),
    c(9, "3.2", "Sec. III", "The minimum is independent of v_s (11 mg/d^2 at 1e-2 and 1e-4: 'controlled purely by "
      "geometric factors')", "series_heights",
      Part("the minimum is the same at every v_s", "independent of v_s",
           st((), 0.3, "series", "every upward v_s, the first 0.3 d", **UP),
           Obs("series_min", label="minimum sigma_base (mg/d^2)"), Test("constant", tol=0.1))),
    c(10, "3.2", "Sec. III; Fig. 3a", "The drop to the minimum happens at Delta z ~ 0.3 d for all wall velocities; at "
      "1e-4 the whole profile is Janssen by Delta z = 0.22 d", "series_heights",
      Part("the drop ends at ~0.3 d of travel", "Delta z ~ 0.3 d",
           st((0.1, 1e-2, 1e-3, 5e-4), 0.3, "series", "every v_s, the first 0.3 d", **UP),
           Obs("travel_drop_done", label="travel where sigma_base has made 90 % of its drop to the minimum (d; the first sample where it was over before)"),
           Test("between", lo=0.2, hi=0.4)),
      Part("at 1e-4 the profile is Janssen by 0.22 d", "Janssen by 0.22 d",
           st((1e-4,), 0.22, "series", "v_s = 1e-4 (Fig. 3a)", **UP),
           Obs("series_janssen_rms", (0.22,), "Janssen rms at 0.22 d (mg/d^2)"), Test("below", hi=1.0))),
    c(11, "3.2", "abstract; Sec. III; Figs. 2, 3b", "The saturation stress rises again from the minimum once Delta z ~ "
      "1.6 d, to a steady state that depends on v_s (steady for t >= 700 tau at 1e-2, Delta z = 7 d)",
      "series_heights",
      Part("it rises from the minimum by 5 d of travel", "rises after ~1.6 d",
           st((1e-2,), 5.0, "series", "v_s = 1e-2 over 5 d (Fig. 2)", **UP),
           Obs("rise_from_min", label="end-of-move sigma_base / minimum - 1"), Test("above", lo=0.2)),
      Part("steady at 1e-2 from Delta z = 7 d", "steady for t >= 700 tau",
           st((1e-2,), 10.0, "series", "v_s = 1e-2 for 1e3 tau (Fig. 2)", **UP),
           Obs("late_change", (7.0,), "sigma_base change from 7 d to the end (relative)"), Test("below", hi=0.05))),
    c(12, "3.2", "Sec. III, Fig. 3", "Changes propagate from the bottom of the pile upwards, both the drop and the rise",
      "report table fronts (Fig. 3)",
      Part("the drop goes bottom-up", "bottom up", st((5e-4, 1e-2), 0.3, "series", "v_s = 5e-4 (Fig. 3b), 1e-2", **UP),
           Obs("front_order", ("travel_half_drop",), "rank correlation of band height and half-drop travel"),
           Test("above", lo=0.8)),
      Part("the rise goes bottom-up", "bottom up", st((5e-4,), 5.7, "series", "v_s = 5e-4 over 5.7 d (Fig. 3b)", **UP),
           Obs("front_order", ("travel_half_rise",), "rank correlation of band height and half-rise travel"),
           Test("above", lo=0.8))),
    c(13, "3.2", "Sec. III", "At 5e-4 the stress changes abruptly, then stays for ~3e3 tau; the height grows smoothly "
      "to 140.5 d by ~9e3 tau (+3.3 %)", "series_heights",
      Part("the height grows by 3.3 % by 9e3 tau at 5e-4", "+3.3 %",
           st((5e-4,), 4.5, "move_wall", "v_s = 5e-4 for 9e3 tau (4.5 d)", **UP),
           Obs("height_change", label="pile height change (%)"), Test("between", lo=3.0, hi=3.6))),
    c(14, "3.2", "Sec. III", "Intermediate profiles between the minimum and the final stress are not Janssen; their "
      "kappa means nothing", "fits (source = series)",
      Part("series profiles after the minimum fit Janssen worse than the relaxed one", "not Janssen",
           st((1e-2,), 5.0, "series", "v_s = 1e-2 over 5 d (Fig. 2)", **UP),
           Obs("series_rms_ratio", label="median series Janssen rms after the minimum / relaxed Janssen rms"),
           Test("above", lo=1.5))),
    c(15, "3.2", "Sec. III", "The more wall contacts at Coulomb, the lower the saturation stress", "zeta_summary, heights",
      Part("at the end of the 0.3 d moves", "more at Coulomb, lower sigma",
           st((), 0.3, "move_wall", "upward moves over 0.3 d, end of the move", **UP),
           Obs("col", ("zeta_summary", "coulomb_fraction", "", "", "wall"), "wall share at Coulomb"),
           Test("anticorrelated", other=Obs("col", ("heights", "sigma_base"), "sigma_base"))),
      Part("after relaxation", "more at Coulomb, lower sigma",
           st((), 0.3, "relax", "upward moves over 0.3 d, relaxed", **UP),
           Obs("col", ("zeta_summary", "coulomb_fraction", "", "", "wall"), "wall share at Coulomb"),
           Test("anticorrelated", other=Obs("col", ("heights", "sigma_base"), "sigma_base")))),
)
