"""Acceptance criteria of spec ``agv_path_following.md`` §7 on the monolithic closed loop.

The sixteen runs of §7.2 (2 maneuvers x 2 initial conditions x 4 steering controllers, 1 ms,
faults c_t = 0.8 sin t and eta_T = 0.2) run once per session through ``BlockDiagram`` (the same
Gauss-Seidel step order as the co-simulation master; ``tests/test_agv_fmus.py`` shows the FMUs
reproduce it bit for bit). About 45 s on one core.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from ftc_fmu.controllers.agv_comparison import (CONTROLLERS, CSV_COLUMNS, MANEUVERS, all_cases, case_metrics,
                                                comparison_markdown, component_parameters, run_case)

from .conftest import REFERENCE_DIR

SPEC_RESULTS = REFERENCE_DIR.parent / "specs" / "agv_path_following_reference_results.json"
SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "agv"
CASES_PPC_FTC = [(m, ic) for m in MANEUVERS for ic in ("+", "-")]


@pytest.fixture(scope="module")
def runs():
    """Every case: (metrics, the first communication point of the recorded signals)."""
    out = {}
    for case in all_cases():
        result = run_case(*case)
        out[case] = (case_metrics(result, MANEUVERS[case[0]].duration),
                     {name: float(values[0]) for name, values in result.items()})
    return out


@pytest.fixture(scope="module")
def reference():
    rows = json.loads(SPEC_RESULTS.read_text())
    return {(r["maneuver"], r["ic"], r["controller"]): r for r in rows}


def metrics(runs, maneuver, ic, controller):
    return runs[(maneuver, ic, controller)][0]


# ---------------------------------------------------------------------------------------------- §7.3
@pytest.mark.parametrize("maneuver,ic", CASES_PPC_FTC)
def test_criterion_1_ppc_ftc_keeps_both_funnels_without_divergence_or_saturation(runs, maneuver, ic):
    m = metrics(runs, maneuver, ic, "PPC-FTC")
    assert m["ep_within_bounds"] and m["first_ep_violation_t"] is None
    assert m["ev_within_bounds"] and m["first_ev_violation_t"] is None
    assert not m["diverged"]
    assert m["frac_u_saturated"] == 0.0 and m["max_u"] < 9.6


@pytest.mark.parametrize("maneuver,ic", CASES_PPC_FTC)
def test_criterion_2_ppc_ftc_figures_within_the_spec_tolerances(runs, reference, maneuver, ic):
    """RMS e_p (t >= 10 s) within 25 %, max|e_p| over the second half <= 1.5 x, max|delta_f| <= 0.25 rad,
    RMS e_d and RMS e_psi over the whole run within 10 % of the reference table (§7.2)."""
    m, ref = metrics(runs, maneuver, ic, "PPC-FTC"), reference[(maneuver, ic, "PPC-FTC")]
    assert m["rms_ep_t10"] == pytest.approx(ref["rms_ep_t10"], rel=0.25)
    assert m["max_ep_2nd_half"] <= 1.5 * ref["max_ep_2nd_half"]
    assert m["max_delta"] <= 0.25
    assert m["rms_ed"] == pytest.approx(ref["rms_ed"], rel=0.10)
    assert m["rms_epsi"] == pytest.approx(ref["rms_epsi"], rel=0.10)


@pytest.mark.parametrize("maneuver,ic", CASES_PPC_FTC)
def test_criterion_3_ppc_ftc_has_the_smallest_preview_rms(runs, maneuver, ic):
    rms = {c: metrics(runs, maneuver, ic, c)["rms_ep_t10"] for c in CONTROLLERS}
    assert min(rms, key=rms.get) == "PPC-FTC", rms


@pytest.mark.parametrize("maneuver,ic", CASES_PPC_FTC)
def test_criterion_4_cbc_ftc_leaves_the_preview_funnel(runs, maneuver, ic):
    m = metrics(runs, maneuver, ic, "CBC-FTC")
    assert not m["ep_within_bounds"] and m["first_ep_violation_t"] > 0.0
    assert not m["diverged"]  # it converges to a neighbourhood of zero (spec §7.1)


@pytest.mark.parametrize("ic", ["+", "-"])
@pytest.mark.parametrize("controller", ["PPC", "CBC"])
def test_criterion_5_no_ftc_variants_are_degraded_on_the_scurve(runs, controller, ic):
    m = metrics(runs, "scurve", ic, controller)
    base = metrics(runs, "scurve", ic, "PPC-FTC")
    assert (m["rms_ep_t10"] >= 1.3 * base["rms_ep_t10"] or not m["ep_within_bounds"]
            or m["frac_u_saturated"] > 0.0)


FUNNEL_T0 = {  # spec §5.1 (rho(0), lower and upper bound at t = 0) and §2.6 (e_p(0))
    "scurve": {"p": (0.87203, -2.6161, 3.4881), "v": (1.68193, -16.819, 33.639), "e_p": {"+": 2.952, "-": -1.968}},
    "dlc": {"p": (0.87203, -1.7441, 0.8720), "v": (1.64193, -16.419, 32.839), "e_p": {"+": 0.672, "-": -1.088}},
}


@pytest.mark.parametrize("maneuver,ic", CASES_PPC_FTC)
def test_criterion_6_exact_constants_in_the_recorded_signals(runs, reference, maneuver, ic):
    """rho(0), the funnel bounds at t = 0 and e_p(0), read from the runs' first communication point, to
    1e-4 (criterion 6) where the spec gives 4 or 5 decimals; the 3-decimal bounds of the speed funnel to
    half a unit of their last digit (5e-4). e_v(0) = vx(0) - v_d (1 - e_d kappa(0)) is the run's largest
    speed error (§7.2 notes), -25 km/h on the S-curve (kappa(0) = 0) and the reference's value on the
    DLC (kappa(0) = 3e-5 1/m), to 1e-9 m/s."""
    first = runs[(maneuver, ic, "PPC-FTC")][1]
    rho_p, lo_p, up_p = FUNNEL_T0[maneuver]["p"]
    rho_v, lo_v, up_v = FUNNEL_T0[maneuver]["v"]
    bound = first["steering.bound_up_p"] / MANEUVERS[maneuver].preview_funnel.alpha_up
    assert abs(bound - rho_p) <= 1e-4
    assert abs(first["steering.bound_lo_p"] - lo_p) <= 1e-4 and abs(first["steering.bound_up_p"] - up_p) <= 1e-4
    assert abs(first["speed.bound_up_v"] / 20.0 - rho_v) <= 1e-4
    assert abs(first["speed.bound_lo_v"] - lo_v) <= 5e-4 and abs(first["speed.bound_up_v"] - up_v) <= 5e-4
    assert abs(first["steering.e_p"] - FUNNEL_T0[maneuver]["e_p"][ic]) <= 1e-4
    assert first["speed.e_v"] == pytest.approx(-reference[(maneuver, ic, "PPC-FTC")]["max_ev"], abs=1e-9)
    if maneuver == "scurve":
        assert first["speed.e_v"] == pytest.approx(-25.0 / 3.6, abs=1e-12)


def test_speed_loop_of_the_ppc_ftc_runs(runs, reference):
    """§7.2 notes: T_a starts at its 2000 N m limit in every run; RMS e_v after 10 s is 0.081 m/s on
    the S-curve (within 10 %: the speed loop is the same in all runs) and below 1e-4 m/s on the DLC."""
    for case, (m, first) in runs.items():
        assert m["max_Ta"] == 2000.0 and first["speed.wheel_torque_cmd"] == 2000.0, case
    for ic in ("+", "-"):
        assert metrics(runs, "scurve", ic, "PPC-FTC")["rms_ev_t10"] == pytest.approx(0.081, rel=0.10)
        assert metrics(runs, "dlc", ic, "PPC-FTC")["rms_ev_t10"] < 1e-4


# ---------------------------------------------------------------------------------------------- regression
#: The speed-error figures that follow the bang-bang steering of the saturating runs (~2e-3 m/s).
CHATTERING = ("rms_ev_t10", "max_ev_2nd_half")
NUMERIC = ("max_ed", "rms_ed", "max_epsi", "rms_epsi", "max_ep", "rms_ep", "max_ev", "rms_ev", "rms_ed_t10",
           "rms_epsi_t10", "rms_ep_t10", "max_ed_2nd_half", "max_ep_2nd_half", "max_u", "frac_u_saturated",
           "max_delta", "max_Ta")


@pytest.mark.parametrize("case", all_cases(), ids=lambda c: "_".join(c))
def test_every_run_reproduces_the_reference_implementation(runs, reference, case):
    """Regression against the reference script's JSON for all sixteen runs (beyond §7.3's PPC-FTC bounds).

    Our runs agree with the independent implementation to about 1e-5 relative (the remaining
    difference is floating-point order); 1 % tolerance leaves room for that while any change of the
    model or the laws (e.g. the printed g_e, another ax hold, a different projection) moves these
    figures by more. Funnel verdicts must be the same and first-exit times within 10 ms.

    DLC + PPC is the spec's "informative" case (§7.3, known mismatch with the paper): here, as in
    the reference script, the vehicle spins out (|e_d| > 20 m, where both stop the metrics) at
    15.56 s; after the first saturations the trajectory is sensitive, so its figures get 3 % and its
    spin-out time 0.1 s. The speed-error figures of the second half are tiny (below 1e-5 m/s on the
    DLC with PPC-FTC and CBC-FTC, about 2e-3 m/s in the DLC runs whose steering saturates for 8-13 %
    of the time, where they follow the bang-bang steering through e_d kappa): they get an absolute
    1e-6 m/s. In the runs whose steering saturates they move by percent when the initial state or
    the path table moves by one ulp, so one run says little about them: they are compared through
    the mean of an ensemble of runs (test_chattering_figures_against_an_ensemble).
    """
    m, ref = metrics(runs, *case), reference[case]
    diverged = case == ("dlc", "+", "PPC")
    assert m["diverged"] == ref["diverged"] == diverged
    assert m["t_end"] == pytest.approx(ref["t_end"], abs=0.1 if diverged else 0.0)
    rel = 0.03 if diverged else 0.01
    for key in NUMERIC:
        assert m[key] == pytest.approx(ref[key], rel=rel, abs=1e-12), key
    if ref["frac_u_saturated"] <= 0.01:
        for key in CHATTERING:
            assert m[key] == pytest.approx(ref[key], rel=rel, abs=1e-6), key
    assert m["ep_within_bounds"] == ref["ep_within_bounds"]
    assert m["ev_within_bounds"] == ref["ev_within_bounds"]
    if ref["first_ep_violation_t"] is None:
        assert m["first_ep_violation_t"] is None
    else:
        assert m["first_ep_violation_t"] == pytest.approx(ref["first_ep_violation_t"], abs=0.01)


def test_the_checked_in_comparison_table_is_current(runs):
    """scenarios/agv/comparison.csv and comparison.md (written by scenarios/agv/compare.py) hold these runs,
    every figure of every run to 1e-9 and every Markdown line as written.

    Exact for the runs whose steering saturates too: their figures are sensitive to the last bit of
    every value, and no value depends on the CPU, the operating system or the C library any more
    (the path tables and the kernels compute with ftc_fmu.core.libm; tests/test_cpu_dispatch.py,
    tests/test_platforms.py).
    """
    rows = list(csv.DictReader((SCENARIO_DIR / "comparison.csv").open()))
    assert [(r["maneuver"], r["ic"], r["controller"]) for r in rows] == all_cases()
    assert list(rows[0]) == list(CSV_COLUMNS)
    for row in rows:
        m = metrics(runs, row["maneuver"], row["ic"], row["controller"])
        for key in NUMERIC + ("rms_ev_t10", "t_end"):
            assert float(row[key]) == pytest.approx(m[key], rel=1e-9, abs=1e-15), (row["controller"], key)
        assert row["ep_within_bounds"] == str(m["ep_within_bounds"])
    table_rows = [dict(maneuver=c[0], ic=c[1], controller=c[2], **metrics(runs, *c)) for c in all_cases()]
    reference_rows = json.loads(SPEC_RESULTS.read_text())
    assert (SCENARIO_DIR / "comparison.md").read_text().endswith(comparison_markdown(table_rows, reference_rows))


# ---------------------------------------------------------------------------------------------- ensemble
#: Runs per ensemble: the initial Y of the vehicle moved by +-1 .. +-ENSEMBLE_SIZE/2 ulp.
ENSEMBLE_SIZE = 12
#: The runs whose steering saturates (DLC with PPC or CBC; test_the_saturating_runs_are_the_ensembles').
SATURATING = [case for case in all_cases() if case[0] == "dlc" and case[2] in ("PPC", "CBC")]


def _ulps(x: float, k: int) -> float:
    """``x`` moved by ``k`` units in the last place (towards +inf for k > 0)."""
    for _ in range(abs(k)):
        x = math.nextafter(x, math.inf if k > 0 else -math.inf)
    return x


@pytest.fixture(scope="module")
def ensembles():
    """For every run whose steering saturates: the figures of ENSEMBLE_SIZE runs whose initial
    world Y differs from the case's by a few ulp (about 4e-16 m: nothing physical)."""
    out = {}
    for case in SATURATING:
        y0 = component_parameters(*case)["vehicle"]["y0"]
        shifts = [k for j in range(1, ENSEMBLE_SIZE // 2 + 1) for k in (j, -j)]
        out[case] = [case_metrics(run_case(*case, overrides={"vehicle": {"y0": _ulps(y0, k)}}),
                                  MANEUVERS[case[0]].duration) for k in shifts]
    return out


def test_the_saturating_runs_are_the_ensembles(reference):
    """The ensembles cover every run whose steering saturates for more than 1 % of the time."""
    assert SATURATING == [case for case in all_cases() if reference[case]["frac_u_saturated"] > 0.01]


@pytest.mark.parametrize("case", SATURATING, ids=lambda c: "_".join(c))
def test_chattering_figures_against_an_ensemble(ensembles, runs, reference, case, record_property):
    """The speed-error figures of the saturating runs (rms_ev_t10, max_ev_2nd_half: ~2e-3 m/s that
    follow the bang-bang steering) judged by what they are: the ensemble's mean within 5 % of the
    reference implementation's figure (what one run was held to before b558265; one run moves by up
    to 6 % with one ulp of the path table), and the run itself inside the ensemble's range widened
    by one standard deviation. Mean and spread are reported (``record_property``, the message)."""
    ref = reference[case]
    m = metrics(runs, *case)
    for key in CHATTERING:
        values = [figures[key] for figures in ensembles[case]]
        mean = sum(values) / len(values)
        spread = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
        summary = (f"{'_'.join(case)} {key}: {len(values)} runs, mean {mean:.6g}, std {spread:.3g} "
                   f"(range {min(values):.6g} .. {max(values):.6g}); this run {m[key]:.6g}, reference {ref[key]:.6g}")
        record_property(key, summary)
        print(summary)
        assert mean == pytest.approx(ref[key], rel=0.05, abs=1e-6), summary
        assert min(values) - spread <= m[key] <= max(values) + spread, summary


# ---------------------------------------------------------------------------------------------- robustness
ROBUSTNESS = [
    ("phase pi/2", {"steer_fault": {"gain_phase_1": math.pi / 2}}, 1e-3),
    ("phase pi", {"steer_fault": {"gain_phase_1": math.pi}}, 1e-3),
    ("phase 3pi/2", {"steer_fault": {"gain_phase_1": 3 * math.pi / 2}}, 1e-3),
    ("eta_T 0.5", {"traction_fault": {"rho_offset_1": 0.5}}, 1e-3),
    ("step 2 ms", {}, 2e-3),
    ("step 5 ms", {}, 5e-3),
    ("step 10 ms", {}, 1e-2),
    ("printed g_e", {"steering": {"ge_form": 1}}, 1e-3),
]


@pytest.mark.parametrize("ic", ["+", "-"])
@pytest.mark.parametrize("label,overrides,step", ROBUSTNESS, ids=[r[0] for r in ROBUSTNESS])
def test_ppc_ftc_robustness_on_the_dlc(label, overrides, step, ic):
    """§7.2: with every variation PPC-FTC keeps e_p inside its funnel on the DLC, both ICs."""
    result = run_case("dlc", ic, "PPC-FTC", step=step, overrides=overrides)
    m = case_metrics(result, MANEUVERS["dlc"].duration)
    assert m["ep_within_bounds"] and not m["diverged"], m["first_ep_violation_t"]


@pytest.mark.parametrize("ic", ["+", "-"])
def test_ppc_ftc_with_the_printed_ge_on_the_scurve(runs, ic):
    """§2.4 / §7.2: the printed g_e (ge_form = 1) also works on the S-curve, the adaptation of A_hat
    absorbing the missing terms; tracking stays within 25 % of the full form (the same tolerance as
    criterion 2 gives the reproduction)."""
    full = metrics(runs, "scurve", ic, "PPC-FTC")
    printed = case_metrics(run_case("scurve", ic, "PPC-FTC", overrides={"steering": {"ge_form": 1}}), 60.0)
    assert printed["ep_within_bounds"] and printed["ev_within_bounds"] and not printed["diverged"]
    assert printed["frac_u_saturated"] == 0.0
    assert printed["rms_ed"] == pytest.approx(full["rms_ed"], rel=0.25)
