"""The half-car closed loop run monolithically (``BlockDiagram``, no FMI): spec 7.2 and 7.3.

Road -> plant; plant -> controller -> (fault) -> plant, Gauss-Seidel at DT = 1 ms over T = 5 s, RK4 x 10
in the plant, explicit Euler in the controller, the fault library's two-channel Markov actuator fault
(one RNG, draw order front then rear).

Row k of a diagram result holds every output at t_k; the forces there are the ones applied over
[t_k, t_k+1). The reference CSVs write those forces (and the Markov modes that scaled them) into row
k+1 (reference README), so forces and modes are compared one row shifted.
"""

from __future__ import annotations

import functools
from typing import Dict

import numpy as np
import pytest

from ftc_fmu.controllers.halfcar_ftc import HalfCarFtcController
from ftc_fmu.core import BlockDiagram
from ftc_fmu.plants.halfcar import HalfCarPlant
from ftc_fmu.sources.halfcar_road import HalfCarRoad

from .conftest import REFERENCE_DIR

DT = 1e-3
T = 5.0
SEEDS = (0, 1, 2, 3, 4)
HALFCAR_REFERENCE = REFERENCE_DIR / "halfcar"

#: Spec 4.1 Markov parameters: (q12, q21, rho in mode 2) front and rear.
MARKOV_FRONT = (1.0, 2.0, 0.6)
MARKOV_REAR = (1.5, 2.0, 0.7)

BODY = ("z_c", "dz_c", "phi", "dphi")
ROAD = ("z0_f", "z0_r", "dz0_f", "dz0_r")


# ---------------------------------------------------------------------------------------------- faults
def fault_parameters(case: str, seed: int = 0) -> Dict[str, object]:
    """Parameters of the fault library's two-channel actuator fault for a fault ``case``.

    ``markov``: spec 4.1 (front q12 = 1, q21 = 2, rho 0.6; rear 1.5, 2, 0.7; both start in mode 1);
    ``loe``: constant loss of effectiveness 0.5 on both actuators (spec 7.3 C);
    ``dead_rear``: the rear actuator delivers nothing (float: ``u = 0``), the front is healthy (7.3 C).
    """
    if case == "markov":
        parameters: Dict[str, object] = {"seed": seed}
        for i, (q12, q21, rho) in ((1, MARKOV_FRONT), (2, MARKOV_REAR)):
            parameters.update({f"effect_{i}": "markov_loe", f"markov_q_{i}": f"{-q12:g} {q12:g}; {q21:g} {-q21:g}",
                               f"markov_scaling_{i}": f"1 {rho:g}", f"markov_mode0_{i}": 1})
        return parameters
    if case == "loe":
        return {"effect_1": "loe", "rho_offset_1": 0.5, "effect_2": "loe", "rho_offset_2": 0.5, "seed": seed}
    if case == "dead_rear":
        return {"effect_1": "none", "effect_2": "stuck_value", "stuck_value_2": 0.0, "seed": seed}
    raise ValueError(f"unknown fault case {case!r}")


def make_fault(case: str, seed: int = 0):
    from ftc_fmu.faults import actuator_fault_block

    return actuator_fault_block(2)(**fault_parameters(case, seed))


# ---------------------------------------------------------------------------------------------- the loop
def build_diagram(road_case: int, case: str, seed: int = 0, plant_parameters=None) -> BlockDiagram:
    """The closed loop of spec 6.1 for ``road_case`` (1 = S1, 2 = S2) and ``case``.

    ``case``: ``"faultfree"`` (controller on, no fault block), ``"passive"`` (controller
    ``enabled = false``), or a fault case of :func:`fault_parameters` (controller on, fault block on
    the command lines: ``ctrl.v_f -> fault.u_1 -> fault.y_1 -> plant.u_f``, same for rear on channel 2).
    """
    diagram = BlockDiagram()
    diagram.add("road", HalfCarRoad(road_case=road_case))
    diagram.add("ctrl", HalfCarFtcController(enabled=case != "passive"))
    diagram.add("plant", HalfCarPlant(**(plant_parameters or {})))
    for name in BODY:
        diagram.connect(f"plant.{name}", f"ctrl.{name}")
    for name in ROAD:
        diagram.connect(f"road.{name}", f"plant.{name}")
    if case in ("faultfree", "passive"):
        diagram.connect("ctrl.v_f", "plant.u_f")
        diagram.connect("ctrl.v_r", "plant.u_r")
    else:
        diagram.add("fault", make_fault(case, seed))
        diagram.connect("ctrl.v_f", "fault.u_1")
        diagram.connect("ctrl.v_r", "fault.u_2")
        diagram.connect("fault.y_1", "plant.u_f")
        diagram.connect("fault.y_2", "plant.u_r")
    return diagram


def run_case(road_case: int, case: str, seed: int = 0) -> Dict[str, np.ndarray]:
    """One 5 s run at DT = 1 ms (cached per module); adds ``applied_f``/``applied_r`` (the forces into the
    plant) and, with a fault block, ``mode_f``/``mode_r``. Fault-free and passive runs ignore ``seed``."""
    return _run_case(road_case, case, seed if case not in ("faultfree", "passive") else 0)


@functools.lru_cache(maxsize=None)
def _run_case(road_case: int, case: str, seed: int) -> Dict[str, np.ndarray]:
    diagram = build_diagram(road_case, case, seed)
    result = diagram.run(0.0, T, DT)
    if "fault" in diagram.blocks:
        result["applied_f"], result["applied_r"] = result["fault.y_1"], result["fault.y_2"]
        result["mode_f"], result["mode_r"] = result["fault.mode_1"], result["fault.mode_2"]
    else:
        result["applied_f"], result["applied_r"] = result["ctrl.v_f"], result["ctrl.v_r"]
    return result


# ---------------------------------------------------------------------------------------------- figures
def settling(time: np.ndarray, signals, fraction: float, floor: float) -> float:
    """Spec 7.2 settling: the sample after the last exit from the band max(fraction * peak, floor),
    the latest over ``signals`` (s)."""
    latest = float(time[0])
    for signal in signals:
        band = max(fraction * np.max(np.abs(signal)), floor)
        outside = np.flatnonzero(np.abs(signal) > band)
        if outside.size:
            latest = max(latest, float(time[min(outside[-1] + 1, len(time) - 1)]))
    return latest


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def figures(result: Dict[str, np.ndarray]) -> Dict[str, float]:
    """The figures of the spec 7.2 table, from a diagram result (forces u_0 .. u_{N-1})."""
    t = result["time"]
    late = t >= 2.0 - 1e-9
    z_c, phi = result["plant.z_c"], result["plant.phi"]
    acc, pacc = result["plant.ddz_c"], result["plant.ddphi"]
    u_f, u_r = result["applied_f"][:-1], result["applied_r"][:-1]
    return {
        "zc_min": z_c.min(), "zc_max": z_c.max(), "phi_min": phi.min(), "phi_max": phi.max(),
        "acc_max": np.abs(acc).max(), "pacc_max": np.abs(pacc).max(),
        "acc_rms_late": rms(acc[late]), "pacc_rms_late": rms(pacc[late]),
        "uf_max": np.abs(u_f).max(), "ur_max": np.abs(u_r).max(), "uf_rms": rms(u_f), "ur_rms": rms(u_r),
        "defl_f": np.abs(result["plant.defl_f"]).max(), "defl_r": np.abs(result["plant.defl_r"]).max(),
        "tl_f": result["plant.tire_load_ratio_f"].max(), "tl_r": result["plant.tire_load_ratio_r"].max(),
        "settle_acc": settling(t, (acc, pacc), 0.05, 0.05),
        "settle_pos": settling(t, (z_c, phi), 0.05, 1e-3),
        "m_hat": result["ctrl.m_hat"][-1], "i_hat": result["ctrl.i_hat"][-1],
        "nn1": result["ctrl.nn_norm_heave"][-1], "nn2": result["ctrl.nn_norm_pitch"][-1],
    }


#: Spec 7.2, as printed (strings keep the printed precision). "~0", "—" and "n/a" entries are left out.
TABLE: Dict[str, Dict[str, str]] = {
    "S1_active_faulty": dict(zc_min="-0.0035", zc_max="0.0344", phi_min="-0.0207", phi_max="0.0175",
                             acc_max="1.805", pacc_max="2.517", uf_max="1034", ur_max="1422", uf_rms="181",
                             ur_rms="261", defl_f="0.0665", defl_r="0.0686", tl_f="0.358", tl_r="0.525",
                             settle_acc="0.932", settle_pos="1.001", m_hat="649.1", i_hat="1175.9",
                             nn1="0.029", nn2="0.029"),
    "S1_active_faultfree": dict(zc_min="-0.0019", zc_max="0.0346", phi_min="-0.0194", phi_max="0.0175",
                                acc_max="1.818", pacc_max="2.517", uf_max="1034", ur_max="1400", uf_rms="197",
                                ur_rms="260", defl_f="0.0665", defl_r="0.0686", tl_f="0.365", tl_r="0.524",
                                settle_acc="0.945", settle_pos="0.946", m_hat="645.8", i_hat="1172.0",
                                nn1="0.027", nn2="0.027"),
    "S1_passive": dict(zc_min="-0.0504", zc_max="0.0686", phi_min="-0.0415", phi_max="0.0297",
                       acc_max="3.656", pacc_max="3.756", acc_rms_late="0.155", pacc_rms_late="0.083",
                       defl_f="0.0779", defl_r="0.0980", tl_f="0.440", tl_r="0.700",
                       settle_acc="2.653", settle_pos="2.863"),
    "S2_active_faulty": dict(zc_min="-0.0174", zc_max="0.0149", phi_min="-0.0092", phi_max="0.0100",
                             acc_max="1.355", pacc_max="1.157", acc_rms_late="0.599", pacc_rms_late="0.459",
                             uf_max="726", ur_max="554", uf_rms="257", ur_rms="292", defl_f="0.0277",
                             defl_r="0.0259", tl_f="0.344", tl_r="0.326", m_hat="770.1", i_hat="1169.7",
                             nn1="0.292", nn2="0.100"),
    "S2_active_faultfree": dict(zc_min="-0.0143", zc_max="0.0129", phi_min="-0.0072", phi_max="0.0100",
                                acc_max="1.203", pacc_max="1.069", acc_rms_late="0.551", pacc_rms_late="0.442",
                                uf_max="549", ur_max="535", uf_rms="274", ur_rms="300", defl_f="0.0274",
                                defl_r="0.0255", tl_f="0.279", tl_r="0.325", m_hat="716.8", i_hat="1152.2",
                                nn1="0.210", nn2="0.067"),
    "S2_passive": dict(zc_min="-0.0594", zc_max="0.0568", phi_min="-0.0194", phi_max="0.0194",
                       acc_max="2.969", pacc_max="1.480", acc_rms_late="1.686", pacc_rms_late="0.647",
                       defl_f="0.0582", defl_r="0.0415", tl_f="0.424", tl_r="0.442"),
}
POSITIONS = {"zc_min", "zc_max", "phi_min", "phi_max", "defl_f", "defl_r"}
CASES = {"S1_active_faulty": (1, "markov"), "S1_active_faultfree": (1, "faultfree"), "S1_passive": (1, "passive"),
         "S2_active_faulty": (2, "markov"), "S2_active_faultfree": (2, "faultfree"), "S2_passive": (2, "passive")}


def table_tolerance(name: str, printed: str) -> float:
    """Spec 7.3 B: +-1 % relative, or +-1e-4 absolute for positions.

    The table is printed to a few digits, so the printed value itself may be off by half a unit of
    its last digit (e.g. an NN norm printed "0.027" is anywhere in [0.0265, 0.0275], 1.9 %); that
    rounding is added to the tolerance, and nothing else.
    """
    value = float(printed)
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    rounding = 0.5 * 10.0 ** (-decimals)
    allowed = 0.01 * abs(value)
    if name in POSITIONS:
        allowed = max(allowed, 1e-4)
    return allowed + rounding


def assert_table_figures(case: str, measured: Dict[str, float]) -> None:
    problems = []
    for name, printed in TABLE[case].items():
        tolerance = table_tolerance(name, printed)
        if not abs(measured[name] - float(printed)) <= tolerance:
            problems.append(f"{case}.{name}: measured {measured[name]:.6g}, spec {printed} (+-{tolerance:.3g})")
    assert not problems, "\n".join(problems)


def load_reference(case: str) -> Dict[str, np.ndarray]:
    path = HALFCAR_REFERENCE / f"{case}.csv"
    # a missing trace fails (as the other systems' reference tests do): skipping would leave the
    # comparison silently untested
    assert path.is_file(), f"reference trace {path} is missing (the tests read ../shared/reference beside the checkout)"
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


#: reference column -> (diagram signal, rows shifted by one: the force/mode of row k+1 is u_k)
REFERENCE_COLUMNS = {"zc": ("plant.z_c", False), "ph": ("plant.phi", False), "acc": ("plant.ddz_c", False),
                     "pacc": ("plant.ddphi", False), "dyf": ("plant.defl_f", False), "dyr": ("plant.defl_r", False),
                     "tlf": ("plant.tire_load_ratio_f", False), "tlr": ("plant.tire_load_ratio_r", False),
                     "uf": ("applied_f", True), "ur": ("applied_r", True), "vf": ("ctrl.v_f", True),
                     "vr": ("ctrl.v_r", True), "th1": ("ctrl.m_hat", False), "th2": ("ctrl.i_hat", False),
                     "nn1": ("ctrl.nn_norm_heave", False), "nn2": ("ctrl.nn_norm_pitch", False)}


def assert_matches_reference_trace(case: str, result: Dict[str, np.ndarray]) -> None:
    """Spec 7.3 B: z_c within 1e-6 m of the reference; the other columns to the CSV's printing precision.

    The CSVs print 9 significant digits, so a faithful implementation differs from them by about
    5e-10 of each value; the columns are compared with 1e-8 of each column's peak (a 20x margin over
    that rounding, and still 100x tighter than the 1e-6 m the spec asks of z_c).
    """
    reference = load_reference(case)
    assert np.allclose(reference["t"], result["time"], rtol=0, atol=1e-9)
    assert np.max(np.abs(result["plant.z_c"] - reference["zc"])) <= 1e-6
    passive = case.endswith("passive")
    for column, (signal, shifted) in REFERENCE_COLUMNS.items():
        if passive and column in ("th1", "th2", "nn1", "nn2"):
            continue  # the passive reference writes 0 for the estimates of a controller that is off
        ours, theirs = result[signal], reference[column]
        if shifted:
            ours, theirs = ours[:-1], theirs[1:]
        scale = max(np.max(np.abs(theirs)), 1e-12)
        error = np.max(np.abs(ours - theirs))
        assert error <= 1e-8 * scale, f"{case}: column {column} differs by {error:.3g} (peak {scale:.3g})"


# ---------------------------------------------------------------------------------------------- B: reproduction
@pytest.mark.parametrize("case", ["S1_active_faultfree", "S1_passive", "S2_active_faultfree", "S2_passive"])
def test_fault_free_and_passive_runs_reproduce_the_reference(case):
    """Spec 7.3 B for fault-free and passive runs: the 7.2 figures and the reference traces."""
    road, kind = CASES[case]
    result = run_case(road, kind)
    assert_matches_reference_trace(case, result)
    assert_table_figures(case, figures(result))


@pytest.mark.parametrize("case", ["S1_active_faulty", "S2_active_faulty"])
def test_faulty_seed0_runs_reproduce_the_reference_modes_and_figures(case):
    """Spec 7.3 B for the faulty seed-0 runs: identical mode sequences, figures within +-1 %."""
    road, kind = CASES[case]
    result = run_case(road, kind, 0)
    reference = load_reference(case)
    assert np.array_equal(result["mode_f"][:-1], reference["mf"][1:])
    assert np.array_equal(result["mode_r"][:-1], reference["mr"][1:])
    assert_matches_reference_trace(case, result)
    assert_table_figures(case, figures(result))


# ---------------------------------------------------------------------------------------------- A: paper level
def active_cases():
    return [(road, "faultfree", 0) for road in (1, 2)] + [(road, "markov", seed) for road in (1, 2) for seed in SEEDS]


def case_id(case) -> str:
    road, kind, seed = case
    return f"S{road}-{kind}" + (f"-seed{seed}" if kind == "markov" else "")


@pytest.mark.parametrize("case", active_cases(), ids=case_id)
def test_active_runs_meet_the_paper_level_criteria(case):
    """Spec 7.3 A1, A2, A3, A4, A5, A6 and A8 for one active run (seeds 0 to 4 for the Markov faults)."""
    road, kind, seed = case
    result = run_case(road, kind, seed)
    measured = figures(result)
    passive = figures(run_case(road, "passive"))
    z_c, phi = result["plant.z_c"], result["plant.phi"]
    # A1: output constraints at every sample, no BLF violation
    assert np.all((-0.05 < z_c) & (z_c < 0.06)), (z_c.min(), z_c.max())
    assert np.all((-0.03 < phi) & (phi < 0.035)), (phi.min(), phi.max())
    assert result["ctrl.blf_violation_count"][-1] == 0
    if road == 1:
        # A2: the paper's envelope and a clear improvement over passive
        assert measured["acc_max"] <= 4.0 and measured["pacc_max"] <= 5.0
        assert measured["acc_max"] <= 0.70 * passive["acc_max"]
        assert measured["pacc_max"] <= 0.85 * passive["pacc_max"]
        # A3: settling of the accelerations
        assert measured["settle_acc"] <= 1.3
    else:
        # A4: RMS heave acceleration after 2 s at most half of passive
        assert measured["acc_rms_late"] <= 0.5 * passive["acc_rms_late"]
    # A5: forces "about 300 N" (RMS), peaks below 2 kN, never saturated
    for side in ("f", "r"):
        assert 100.0 <= measured[f"u{side}_rms"] <= 400.0, measured[f"u{side}_rms"]
        assert measured[f"u{side}_max"] < 2000.0
    assert not np.any(result["ctrl.saturated"]) and result["ctrl.saturation_count"][-1] == 0
    # A6: suspension deflection and road holding
    assert measured["defl_f"] < 0.1 and measured["defl_r"] < 0.1
    assert measured["tl_f"] < 1.0 and measured["tl_r"] < 1.0
    # A8: adaptive signals bounded
    assert np.all((500.0 <= result["ctrl.m_hat"]) & (result["ctrl.m_hat"] <= 900.0))
    assert np.all((900.0 <= result["ctrl.i_hat"]) & (result["ctrl.i_hat"] <= 1600.0))
    for name in ("ctrl.nn_norm_heave", "ctrl.nn_norm_pitch"):
        assert np.all((0.0 <= result[name]) & (result[name] <= 5.0))


@pytest.mark.parametrize("road", [1, 2])
def test_passive_runs_violate_a_bound_and_settle_slowly(road):
    """Spec 7.3 A7 (passive violates at least one output bound on each road) and A3 (passive S1 >= 2 s)."""
    result = run_case(road, "passive")
    z_c, phi = result["plant.z_c"], result["plant.phi"]
    outside = (z_c <= -0.05) | (z_c >= 0.06) | (phi <= -0.03) | (phi >= 0.035)
    assert np.any(outside)
    # the (passive) controller still watches the bounds and counts the steps outside them
    assert result["ctrl.blf_violation_count"][-1] == np.count_nonzero(outside[:-1])
    if road == 1:
        assert figures(result)["settle_acc"] >= 2.0


# ---------------------------------------------------------------------------------------------- integrator
def test_rk4_substeps_and_solve_ivp_agree_with_the_reference_integration():
    """Spec 7.2: n_substeps 2 vs 10 agree to 7 significant digits (fault-free S1). Spec 7.3 B: another
    integrator (solve_ivp RK45, rtol 1e-8, per step) within +-5 % on peaks and RMS, +-0.05 s on settling."""
    reference = run_case(1, "faultfree")
    diagram = build_diagram(1, "faultfree", plant_parameters={"n_substeps": 2})
    coarse = diagram.run(0.0, T, DT, record=["plant.z_c", "plant.ddz_c", "plant.ddphi"])
    for signal in ("plant.z_c", "plant.ddz_c", "plant.ddphi"):
        peak = np.max(np.abs(reference[signal]))
        assert np.max(np.abs(coarse[signal])) == pytest.approx(peak, rel=5e-7)
        assert np.max(np.abs(coarse[signal] - reference[signal])) <= 5e-7 * peak
    other = build_diagram(1, "faultfree", plant_parameters={"solver": "RK45"}).run(0.0, T, DT)
    other["applied_f"], other["applied_r"] = other["ctrl.v_f"], other["ctrl.v_r"]
    ours, theirs = figures(other), figures(reference)
    for name in ("acc_max", "pacc_max", "uf_max", "ur_max", "uf_rms", "ur_rms", "zc_max", "phi_min", "defl_f",
                 "defl_r", "tl_f", "tl_r"):
        assert ours[name] == pytest.approx(theirs[name], rel=0.05), name
    for name in ("settle_acc", "settle_pos"):
        assert ours[name] == pytest.approx(theirs[name], abs=0.05), name


# ---------------------------------------------------------------------------------------------- B: Markov statistics
@pytest.mark.parametrize("seed", SEEDS)
def test_markov_fault_statistics_match_the_generators(seed):
    """Spec 7.3 B: the fault block alone, DT = 1 ms, 1000 s: the share of time in mode 2 within +-0.05 of
    q12/(q12 + q21) (0.333 front, 0.429 rear) and the switch rate within +-10 % of 2 q12 q21/(q12 + q21)
    (1.333/s front, 1.714/s rear); the same seed gives the same path."""
    steps = 1_000_000
    block = make_fault("markov", seed)
    modes = np.empty((steps, 2), dtype=np.int8)
    for k in range(steps):
        block.update_outputs()
        modes[k] = block.mode_1, block.mode_2
        block.step(k * DT, DT)
    horizon = steps * DT
    for column, (q12, q21, _) in enumerate((MARKOV_FRONT, MARKOV_REAR)):
        share = np.mean(modes[:, column] == 2)
        rate = np.count_nonzero(np.diff(modes[:, column])) / horizon
        assert abs(share - q12 / (q12 + q21)) <= 0.05, (column, share)
        assert rate == pytest.approx(2.0 * q12 * q21 / (q12 + q21), rel=0.10), (column, rate)
    again = make_fault("markov", seed)
    for k in range(5000):
        again.update_outputs()
        assert (again.mode_1, again.mode_2) == tuple(modes[k])
        again.step(k * DT, DT)


def test_markov_seed0_path_over_5s_matches_spec_4_1():
    """Spec 4.1: seed 0, DT = 1 ms, 5 s: front 61.2 % of the time in mode 2 with 7 switches, rear 22.9 % with 9.

    The spec's shares are counted over the reference's 5001 rows, which hold mode 1 at t0 and the mode
    m_k of step k in row k + 1 (3063 of 5001 rows front, 1144 rear); over the 5000 steps m_0 .. m_4999
    the same path gives 61.26 % and 22.88 %.
    """
    result = run_case(1, "markov", 0)
    modes_f, modes_r = result["mode_f"][:-1], result["mode_r"][:-1]
    rows_f, rows_r = np.concatenate(([1], modes_f)), np.concatenate(([1], modes_r))
    assert round(100 * np.mean(rows_f == 2), 1) == 61.2 and np.count_nonzero(np.diff(modes_f)) == 7
    assert round(100 * np.mean(rows_r == 2), 1) == 22.9 and np.count_nonzero(np.diff(modes_r)) == 9
    # the force applied is rho(mode) times the command, front 0.6 and rear 0.7 in mode 2
    rho_f = np.where(modes_f == 2, 0.6, 1.0)
    np.testing.assert_allclose(result["applied_f"][:-1], rho_f * result["ctrl.v_f"][:-1], rtol=1e-15, atol=0)


# ---------------------------------------------------------------------------------------------- C: fault library
def close_to(measured: float, printed: str) -> bool:
    """Within 1 % of the spec's printed number, plus half a unit of its last printed digit."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(measured - float(printed)) <= 0.01 * abs(float(printed)) + 0.5 * 10.0 ** (-decimals)


def test_constant_loss_of_effectiveness_is_tolerated():
    """Spec 7.3 C (informational, checked to the 7.3 B tolerance): LOE 0.5 on both actuators.

    S1: bounds held, peaks 2.33 m/s2 and 3.32 rad/s2, settling 1.29 s, RMS u 147/194 N, M_hat rises to
    712 kg, pitch peak only 12 % below passive. S2: RMS ddz_c after 2 s 0.671 m/s2 (0.40 x passive),
    M_hat reaches its projection bound 900 kg.
    """
    s1, s1_passive = run_case(1, "loe"), figures(run_case(1, "passive"))
    f = figures(s1)
    assert np.all((-0.05 < s1["plant.z_c"]) & (s1["plant.z_c"] < 0.06))
    assert np.all((-0.03 < s1["plant.phi"]) & (s1["plant.phi"] < 0.035))
    for name, printed in (("acc_max", "2.33"), ("pacc_max", "3.32"), ("settle_acc", "1.29"), ("uf_rms", "147"),
                          ("ur_rms", "194")):
        assert close_to(f[name], printed), (name, f[name], printed)
    assert close_to(s1["ctrl.m_hat"].max(), "712")
    assert close_to(100 * (1 - f["pacc_max"] / s1_passive["pacc_max"]), "12")
    s2, s2_passive = run_case(2, "loe"), figures(run_case(2, "passive"))
    f = figures(s2)
    assert close_to(f["acc_rms_late"], "0.671")
    assert close_to(f["acc_rms_late"] / s2_passive["acc_rms_late"], "0.40")
    assert s2["ctrl.m_hat"].max() == 900.0


def test_dead_rear_actuator_is_a_negative_case():
    """Spec 7.3 C: with the rear actuator dead (u_r = 0, outside the paper's rho >= rho_min > 0), S1 fails
    A1 (z_c reaches 0.074 m) and A6 (front tyre-load ratio 2.7) and the front command saturates at 5 kN."""
    result = run_case(1, "dead_rear")
    f = figures(result)
    assert np.all(result["applied_r"] == 0.0)
    assert close_to(f["zc_max"], "0.074") and f["zc_max"] > 0.06          # A1 fails
    assert result["ctrl.blf_violation_count"][-1] > 0
    assert close_to(f["tl_f"], "2.7") and f["tl_f"] > 1.0                # A6 fails
    assert f["uf_max"] == 5000.0 and result["ctrl.saturation_count"][-1] > 0
