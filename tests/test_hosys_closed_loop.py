"""Monolithic closed loops of the hosys system (spec ``high_order_deadzone.md`` §6, §7).

The diagrams are those of spec §6 (reference -> controller -> dead zone -> plant -> controller),
run with :class:`ftc_fmu.core.BlockDiagram`, i.e. the Gauss-Seidel master of ``CONVENTIONS.md``.
The dead zone is the fault library's ``dead_zone`` effect (``ftc_fmu.faults.ActuatorFault1/2``),
the extra faults of spec §4 a second fault block in series behind it.

Tests: every acceptance criterion of spec §7.2 (E2-1..E2-7 at the full 40 s, E1-1..E1-7 at the
full 30 s), a regression against the reference implementation's measurements of §7.1, the
no-dead-zone loops, the robustness cases of §4 and the known-fail parameter sets of §7.
"""

from __future__ import annotations

import math
import platform as platform_module
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np
import pytest

from ftc_fmu.controllers import hosys_ppf_nn as ctrl_sets
from ftc_fmu.controllers.hosys_ppf_nn import PpfNnController3, PpfNnController4, parameter_values
from ftc_fmu.core import BlockDiagram
from ftc_fmu.faults import ActuatorFault1, ActuatorFault2
from ftc_fmu.plants import hosys_coupled_pendulum, hosys_plant3
from ftc_fmu.plants.hosys_coupled_pendulum import CoupledPendulumCartPlant
from ftc_fmu.plants.hosys_plant3 import HighOrderPlant3
from ftc_fmu.sources import hosys_two_tone as ref_sets
from ftc_fmu.sources.hosys_two_tone import TwoToneReference

EX1_STEP, EX1_STOP, EX1_T1 = 1e-4, 30.0, 25.6724
EX2_STEP, EX2_STOP, EX2_T1 = 1e-3, 40.0, 31.2559
PENDULUM_STATES = ("theta", "omega", "z", "zdot")


def channel(i: int, **values) -> Dict[str, object]:
    """Fault-library parameters of channel ``i`` (``{"b_l": -0.2}`` -> ``{"b_l_1": -0.2}``)."""
    return {f"{name}_{i}": value for name, value in values.items()}


def dead_zone_parameters(*channels: Dict[str, float]) -> Dict[str, object]:
    """An actuator fault block's parameters that make channel i the dead zone ``channels[i-1]``."""
    parameters: Dict[str, object] = {}
    for i, values in enumerate(channels, start=1):
        parameters.update(channel(i, effect="dead_zone", activation="always", **values))
    return parameters


# ---------------------------------------------------------------------------- diagrams
@dataclass
class LoopSpec:
    """A closed loop as components and connections, to run as a BlockDiagram or as FMUs.

    ``components`` maps a name to ``(block class, parameters, FMU name)``; ``connections`` lists
    ``("a.y", "b.u")`` pairs in the order they are made.
    """

    components: Dict[str, Tuple[type, Dict[str, object], str]] = field(default_factory=dict)
    connections: List[Tuple[str, str]] = field(default_factory=list)

    def add(self, name: str, block_class: type, parameters: Dict[str, object], fmu_name: str) -> None:
        self.components[name] = (block_class, dict(parameters), fmu_name)

    def connect(self, source: str, target: str) -> None:
        self.connections.append((source, target))

    def diagram(self) -> BlockDiagram:
        diagram = BlockDiagram()
        for name, (block_class, parameters, _) in self.components.items():
            diagram.add(name, block_class(**parameters))
        for source, target in self.connections:
            diagram.connect(source, target)
        return diagram


def example2_loop(controller: Optional[Dict] = None, dead_zone: bool = True, fault: Optional[Dict] = None,
                  n_substeps: int = 10) -> LoopSpec:
    """Example 2: ``ref -> ctrl -> dz -> [fault] -> plant``; ``controller`` a parameter set such
    as :data:`ftc_fmu.controllers.hosys_ppf_nn.EXAMPLE2` (default: the validated set), ``fault``
    the parameters of an ``ActuatorFault1`` in series behind the dead zone."""
    loop = LoopSpec()
    loop.add("ref", TwoToneReference, ref_sets.EXAMPLE2, "hosys_two_tone_reference")
    loop.add("ctrl", PpfNnController3, parameter_values(controller or ctrl_sets.EXAMPLE2), "hosys_ppf_nn_controller3")
    line = "ctrl.u"
    if dead_zone:
        loop.add("dz", ActuatorFault1, dead_zone_parameters(hosys_plant3.ACTUATOR_DEAD_ZONE), "actuator_fault_1")
        loop.connect(line, "dz.u_1")
        line = "dz.y_1"
    if fault is not None:
        loop.add("fault", ActuatorFault1, fault, "actuator_fault_1")
        loop.connect(line, "fault.u_1")
        line = "fault.y_1"
    loop.add("plant", HighOrderPlant3, {"n_substeps": n_substeps}, "hosys_plant3")
    loop.connect(line, "plant.f")
    for i in (1, 2, 3):
        loop.connect(f"plant.x_{i}", f"ctrl.x_{i}")
    loop.connect("ref.y_d", "ctrl.y_d")
    return loop


def example1_loop(controllers: Tuple[Dict, Dict] = (ctrl_sets.EXAMPLE1_SUBSYSTEM1, ctrl_sets.EXAMPLE1_SUBSYSTEM2),
                  dead_zone: bool = True, fault: Optional[Dict] = None, n_substeps: int = 3) -> LoopSpec:
    """Example 1: per subsystem s, ``ref_s -> ctrl_s -> dz[s] -> [fault[s]] -> plant.f_s``; one plant,
    one two-channel dead-zone block (and optionally one two-channel fault block behind it)."""
    loop = LoopSpec()
    loop.add("ref1", TwoToneReference, ref_sets.EXAMPLE1_SUBSYSTEM1, "hosys_two_tone_reference")
    loop.add("ref2", TwoToneReference, ref_sets.EXAMPLE1_SUBSYSTEM2, "hosys_two_tone_reference")
    loop.add("ctrl1", PpfNnController4, parameter_values(controllers[0]), "hosys_ppf_nn_controller4")
    loop.add("ctrl2", PpfNnController4, parameter_values(controllers[1]), "hosys_ppf_nn_controller4")
    if dead_zone:
        loop.add("dz", ActuatorFault2, dead_zone_parameters(hosys_coupled_pendulum.ACTUATOR_DEAD_ZONE[1],
                                                            hosys_coupled_pendulum.ACTUATOR_DEAD_ZONE[2]),
                 "actuator_fault_2")
    if fault is not None:
        loop.add("fault", ActuatorFault2, fault, "actuator_fault_2")
    loop.add("plant", CoupledPendulumCartPlant, {"n_substeps": n_substeps}, "hosys_coupled_pendulum_plant")
    for s in (1, 2):
        line = f"ctrl{s}.u"
        if dead_zone:
            loop.connect(line, f"dz.u_{s}")
            line = f"dz.y_{s}"
        if fault is not None:
            loop.connect(line, f"fault.u_{s}")
            line = f"fault.y_{s}"
        loop.connect(line, f"plant.f_{s}")
        for i, state in enumerate(PENDULUM_STATES, start=1):
            loop.connect(f"plant.{state}_{s}", f"ctrl{s}.x_{i}")
        loop.connect(f"ref{s}.y_d", f"ctrl{s}.y_d")
    return loop


def example2_diagram(**options) -> BlockDiagram:
    """:func:`example2_loop` as a BlockDiagram."""
    return example2_loop(**options).diagram()


def example1_diagram(**options) -> BlockDiagram:
    """:func:`example1_loop` as a BlockDiagram."""
    return example1_loop(**options).diagram()


# ---------------------------------------------------------------------------- evaluation helpers
def band_entry_time(time: np.ndarray, error: np.ndarray, band: float) -> float:
    """First time from which ``|error| < band`` holds to the end (s); ``inf`` if never."""
    outside = np.flatnonzero(np.abs(error) >= band)
    if outside.size == 0:
        return float(time[0])
    return math.inf if outside[-1] == len(time) - 1 else float(time[outside[-1] + 1])


def all_finite(result: Dict[str, np.ndarray]) -> bool:
    return all(np.all(np.isfinite(values)) for values in result.values())


def run_until_failure(diagram: BlockDiagram, step: float, stop: float, controllers: List[str],
                      chunk: int = 200) -> Tuple[Dict[str, float], Optional[str]]:
    """Run a loop that is expected to leave its funnel; return the first violation time per
    controller and the error that ended the run (None if it reached ``stop``).

    An escaping loop overflows a few steps after leaving its funnel, which makes a block raise
    (``BlockDiagram`` stops at the exception and keeps nothing). So the run goes in chunks from
    saved block states; a chunk that raises is redone step by step to keep the last good points.
    """
    for block in diagram.blocks.values():
        block.reset(0.0)
    record = [f"{c}.funnel_violation" for c in controllers]
    first: Dict[str, float] = {}
    n_total = int(round(stop / step))
    k = 0
    while k < n_total:
        saved = {name: block.get_state() for name, block in diagram.blocks.items()}
        n = min(chunk, n_total - k)
        try:
            pieces = [diagram.run(k * step, (k + n) * step, step, record=record, reset=False)]
        except Exception:
            for name, block in diagram.blocks.items():
                block.set_state(saved[name])
            pieces = []
            error = None
            for j in range(k, k + n):
                try:
                    pieces.append(diagram.run(j * step, (j + 1) * step, step, record=record, reset=False))
                except Exception as exc:
                    error = f"{type(exc).__name__} at t = {j * step:.6g} s: {exc}"
                    break
            _first_violations(pieces, controllers, first)
            return first, error
        _first_violations(pieces, controllers, first)
        k += n
    return first, None


def _first_violations(pieces, controllers, first) -> None:
    for piece in pieces:
        for c in controllers:
            count = piece[f"{c}.funnel_violation"]
            if c not in first and count[-1] > 0:
                first[c] = float(piece["time"][np.argmax(count > 0)])


# ---------------------------------------------------------------------------- Example 2
@pytest.fixture(scope="module")
def ex2():
    """The validated Example 2 loop, h = 1e-3 s, 10 plant sub-steps, 0-40 s (spec §7.2)."""
    return example2_diagram().run(0.0, EX2_STOP, EX2_STEP)


def test_e2_1_funnels_hold_at_every_sample(ex2):
    assert ex2["ctrl.funnel_violation"][-1] == 0
    for i in (1, 2, 3):
        assert np.max(np.abs(ex2[f"ctrl.xi_{i}"])) < 1.0
        assert np.all(np.abs(ex2[f"ctrl.e_{i}"]) < ex2[f"ctrl.rho_{i}"])
        assert np.all(ex2[f"ctrl.neg_rho_{i}"] == -ex2[f"ctrl.rho_{i}"])


def test_e2_2_normalised_error_regression_bounds(ex2):
    limits = (0.25, 0.55, 0.85)
    for i, limit in enumerate(limits, start=1):
        assert np.max(np.abs(ex2[f"ctrl.xi_{i}"])) <= limit


def test_e2_3_and_e2_4_final_band_by_the_designed_settling_time(ex2):
    t, e1 = ex2["time"], ex2["ctrl.e_1"]
    T1 = ex2["ctrl.settling_time_1"][0]
    assert T1 == pytest.approx(EX2_T1, abs=1e-4)
    assert np.all(np.abs(e1[t >= 1.0]) < 0.35)
    assert np.all(np.abs(e1[t >= T1]) < 0.35)
    assert np.max(np.abs(e1[t >= T1])) <= 0.08
    # rho_1 falls to rhoinf_1 (reached in floating point long before T_1: the exp(-l t) factor),
    # equals it from T_1 on, and the settled flag marks T_1
    settled, rho1 = ex2["ctrl.ppf_settled_1"], ex2["ctrl.rho_1"]
    assert np.all(settled[t >= T1] == 1.0) and np.all(settled[t < T1] == 0.0)
    assert np.all(rho1[t >= T1] == 0.35) and np.all(rho1 >= 0.35) and np.all(np.diff(rho1) <= 0.0)


def test_e2_5_control_effort(ex2):
    t, u = ex2["time"], ex2["ctrl.u"]
    assert np.max(np.abs(u)) <= 15.0
    assert np.max(np.abs(ex2["dz.y_1"])) <= 12.0
    assert np.max(np.abs(u[t >= 5.0])) <= 8.0


def test_e2_6_estimates_dynamic_signal_bounded_and_everything_finite(ex2):
    for i in (1, 2, 3):
        theta = ex2[f"ctrl.theta_hat_{i}"]
        assert np.min(theta) >= -1e-9 and np.max(theta) <= 12.0
    assert np.max(ex2["ctrl.psi"]) <= 1.0
    assert all_finite(ex2)


def test_e2_7_half_step_cross_check(ex2):
    """Same loop at h = 5e-4 s: E2-1 holds and max|xi_3| agrees within +-0.1."""
    half = example2_diagram().run(0.0, EX2_STOP, 5e-4, record=["ctrl.xi_1", "ctrl.xi_2", "ctrl.xi_3",
                                                                 "ctrl.funnel_violation"])
    assert half["ctrl.funnel_violation"][-1] == 0
    assert all(np.max(np.abs(half[f"ctrl.xi_{i}"])) < 1.0 for i in (1, 2, 3))
    assert np.max(np.abs(half["ctrl.xi_3"])) == pytest.approx(np.max(np.abs(ex2["ctrl.xi_3"])), abs=0.1)


def test_example2_matches_the_reference_implementations_measurements(ex2):
    """Spec §7.1, column "Ex2 co-sim h = 1e-3": the reference implementation ran exactly this
    scheme (ZOH, Gauss-Seidel, Euler controller, RK4 x 10), so each number must agree to the
    digits printed: tolerance one unit of the last printed digit (times: one step, 1e-3 s)."""
    t, u = ex2["time"], ex2["ctrl.u"]
    assert [np.max(np.abs(ex2[f"ctrl.xi_{i}"])) for i in (1, 2, 3)] == pytest.approx([0.165, 0.389, 0.639], abs=1e-3)
    entries = [band_entry_time(t, ex2[f"ctrl.e_{i}"], band) for i, band in zip((1, 2, 3), (0.35, 0.3, 0.5))]
    assert entries == pytest.approx([0.121, 0.818, 2.208], abs=1.01e-3)
    assert np.max(np.abs(ex2["ctrl.e_1"][t >= EX2_T1])) == pytest.approx(0.054, abs=1e-3)
    assert np.max(np.abs(u)) == pytest.approx(10.88, abs=0.01) and t[np.argmax(np.abs(u))] == pytest.approx(0.001)
    assert np.max(np.abs(ex2["dz.y_1"])) == pytest.approx(9.39, abs=0.01)
    assert np.percentile(np.abs(u), [50, 90, 99]) == pytest.approx([3.13, 4.54, 8.16], abs=0.01)
    assert np.max(np.abs(u[t >= 5.0])) == pytest.approx(5.82, abs=0.01)
    for i, expected, tolerance in ((1, 0.357, 1e-3), (2, 2.09, 0.01), (3, 8.13, 0.01)):
        assert np.max(ex2[f"ctrl.theta_hat_{i}"]) == pytest.approx(expected, abs=tolerance)
    assert min(np.min(ex2[f"ctrl.theta_hat_{i}"]) for i in (1, 2, 3)) >= 1.6e-7 - 1e-8
    assert np.max(ex2["ctrl.psi"]) == pytest.approx(0.677, abs=1e-3)


def test_example2_without_the_dead_zone_meets_the_funnel_claims():
    """The paper's claims do not need the dead zone: with f = u the loop keeps E2-1, E2-3, E2-6."""
    result = example2_diagram(dead_zone=False).run(0.0, EX2_STOP, EX2_STEP)
    t = result["time"]
    assert result["ctrl.funnel_violation"][-1] == 0
    assert all(np.max(np.abs(result[f"ctrl.xi_{i}"])) < 1.0 for i in (1, 2, 3))
    assert np.all(np.abs(result["ctrl.e_1"][t >= 1.0]) < 0.35)
    assert all(np.min(result[f"ctrl.theta_hat_{i}"]) >= -1e-9 for i in (1, 2, 3))
    assert all_finite(result)


@pytest.mark.parametrize("name, fault", [
    ("loss of effectiveness 0.6 from 10 s", channel(1, effect="loe", t_on=10.0, rho_offset=0.6)),
    ("bias +0.5 from 10 s", channel(1, effect="bias", t_on=10.0, bias_offset=0.5)),
    ("time-varying slopes 0.8 + 0.2 sin(0.5 t)", channel(1, effect="loe", activation="always", rho_profile="sine",
                                                        rho_offset=0.8, rho_amplitude=0.2, rho_omega=0.5)),
])
def test_example2_tolerates_the_faults_inside_the_papers_assumptions(name, fault):
    """Spec §4: LOE (scaled slopes), a bias (a bounded d(u) term) and time-varying slopes
    (kappa(t) D(u), kappa in [0.6, 1]) stay within Assumption 4: the funnels (E2-1), the final
    band from 1 s on (E2-3) and boundedness (E2-6, with theta_hat_3 <= 20: a weaker actuator
    needs a larger estimate, 12.32 measured for LOE 0.6, 12.30 to 12.92 over runs with one
    parameter moved by one ulp: the chatter from 12.5 s, see the test below) must hold."""
    result = example2_diagram(fault=fault).run(0.0, EX2_STOP, EX2_STEP)
    t = result["time"]
    if "t_on_1" in fault:
        assert result["fault.active_1"][t >= 10.0].all() and not result["fault.active_1"][t < 10.0].any()
    assert result["ctrl.funnel_violation"][-1] == 0, name
    assert all(np.max(np.abs(result[f"ctrl.xi_{i}"])) < 1.0 for i in (1, 2, 3))
    assert np.all(np.abs(result["ctrl.e_1"][t >= 1.0]) < 0.35)
    assert all(-1e-9 <= np.min(result[f"ctrl.theta_hat_{i}"]) for i in (1, 2, 3))
    assert np.max(result["ctrl.theta_hat_3"]) <= 20.0 and all_finite(result)


LOE_FAULT = channel(1, effect="loe", activation="window", t_on=10.0, rho_offset=0.6)  # scenarios/hosys/ex2_loe.toml


def test_example2_loe_amplifies_one_ulp_from_12_5_s_as_the_change_of_libm_does(monkeypatch):
    """Why ex2_loe.toml's ``ctrl.u`` moved by up to 11.5 (t = 13.92 s) when musl's libm replaced
    glibc's (issue 26), while the other scenarios moved in their last bits: with kappa = 0.6 the
    loop chatters from about 12.5 s on (u swinging between -11 and +12.5, through the dead zone
    and its non-monotone part), where two trajectories 1e-10 apart separate to O(1) within 0.2 s.

    Shown on the first 15 s: (a) the platform's ``math`` functions in place of the portable ones
    (what 1e30280 computed with; the first difference is one sin of the dead zone at t = 0.103 s,
    musl 0.56 ulp from exact, glibc 0.44) and (b) the LOE factor 0.6 moved by one ulp, with the
    portable functions, each against the portable run: both differences stay below 1e-8 up to
    12.4 s, then grow to the same size (> 5) in [12.5, 15] s. So the move is the loop's
    sensitivity, not a function of the vendored libm gone wrong (every call is within 0.75 ulp,
    README "The same numbers on every machine")."""
    from ftc_fmu.core import libm

    if not libm.PORTABLE:
        pytest.skip("the portable math extension did not build here: nothing to compare with the math module")
    stop, record = 15.0, ["ctrl.u", "ctrl.funnel_violation"]

    def run(kappa: float) -> Dict[str, np.ndarray]:
        fault = dict(LOE_FAULT, rho_offset_1=kappa)
        return example2_diagram(fault=fault).run(0.0, stop, EX2_STEP, record=record)

    portable = run(0.6)
    one_ulp = run(math.nextafter(0.6, 1.0))
    with monkeypatch.context() as patch:
        for name in libm.COMPUTED:  # the generated kernels look the functions up at each call
            patch.setattr(libm.FUNCTIONS, name, getattr(math, name))
        platform = run(0.6)
    t = portable["time"]
    calm, chatter = t < 12.4, (t >= 12.5) & (t <= stop)
    comparisons = [(one_ulp, "kappa + 1 ulp")]
    # glibc's math differs from musl's (measured); a platform whose libm is musl's gives no difference
    if platform_module.libc_ver()[0] == "glibc" or not np.array_equal(platform["ctrl.u"], portable["ctrl.u"]):
        comparisons.append((platform, "platform math"))
    for other, what in comparisons:
        difference = np.abs(other["ctrl.u"] - portable["ctrl.u"])
        assert 0.0 < np.max(difference[calm]) < 1e-8, what
        assert np.max(difference[chatter]) > 5.0, what
        assert other["ctrl.funnel_violation"][-1] == 0, what
    # the regime change: within E2-5's bound for t >= 5 s (|u| <= 8) until 12 s, beyond it in the chatter
    assert np.max(np.abs(portable["ctrl.u"][(t >= 5.0) & (t < 12.0)])) <= 8.0 < np.max(np.abs(portable["ctrl.u"][chatter]))


@pytest.mark.parametrize("name, fault, before", [
    ("saturation |f| <= 5", channel(1, effect="saturation", t_on=0.0, sat_min=-5.0, sat_max=5.0), 2.0),
    ("stuck actuator from 10 s", channel(1, effect="stuck_hold", t_on=10.0), 12.0),
])
def test_example2_leaves_its_funnel_under_faults_outside_the_theory(name, fault, before):
    """Spec §4: saturation is not covered by the theory and a stuck actuator breaks
    controllability: both are negative tests (the funnel is left soon after the fault acts)."""
    first, _ = run_until_failure(example2_diagram(fault=fault), EX2_STEP, before, ["ctrl"])
    assert "ctrl" in first, name
    assert first["ctrl"] < before


# ---------------------------------------------------------------------------- known-fail sets
def test_paper_example2_with_wider_rho3_escapes_even_at_small_steps():
    """Spec §7.1/§7.2: the printed Example 2 set with rho0_3 = 6 and eps = 0 leaves its funnel
    (xi_3 reaches 1) at t = 0.1189 s with a coupled RK4 at dt = 1e-5. Here at h = 1e-5 (ZOH of
    u over each step, Euler estimates, 1 plant sub-step) it must fail before 0.5 s, and the
    instant must agree with the coupled integration to within 1 ms (the O(h) ZOH/Euler
    difference over 1.2e4 steps is ~0.3 ms here); at h = 1e-4 it fails before 0.5 s as well."""
    paper = dict(ctrl_sets.EXAMPLE2_PAPER, rho0=(3.5, 4.5, 6.0))
    first, _ = run_until_failure(example2_diagram(controller=paper, n_substeps=1), 1e-4, 0.5, ["ctrl"])
    assert first["ctrl"] < 0.5
    first, _ = run_until_failure(example2_diagram(controller=paper, n_substeps=1), 1e-5, 0.2, ["ctrl"], chunk=2000)
    assert first["ctrl"] == pytest.approx(0.1189, abs=1e-3)


def test_paper_example1_escapes_within_the_first_millisecond():
    """Spec §7.1/§7.2: the printed Example 1 gains (stage-4 PPF assumed (100, 0.1, 1)) leave the
    funnel before 0.01 s (the reference measured 1.69e-4 s at dt = 1e-6)."""
    paper = (ctrl_sets.EXAMPLE1_PAPER_SUBSYSTEM1, ctrl_sets.EXAMPLE1_PAPER_SUBSYSTEM2)
    first, _ = run_until_failure(example1_diagram(controllers=paper), EX1_STEP, 0.01, ["ctrl1", "ctrl2"], chunk=10)
    assert first and min(first.values()) < 0.01


# ---------------------------------------------------------------------------- Example 1
@pytest.fixture(scope="module")
def ex1():
    """The validated Example 1 loop, h = 1e-4 s, 3 plant sub-steps, 0-30 s (spec §7.2), ~50 s."""
    return example1_diagram().run(0.0, EX1_STOP, EX1_STEP)


def test_e1_1_funnels_hold_at_every_sample(ex1):
    for s in (1, 2):
        assert ex1[f"ctrl{s}.funnel_violation"][-1] == 0
        for j in (1, 2, 3, 4):
            assert np.max(np.abs(ex1[f"ctrl{s}.xi_{j}"])) < 1.0
            assert np.all(np.abs(ex1[f"ctrl{s}.e_{j}"]) < ex1[f"ctrl{s}.rho_{j}"])


def test_e1_2_normalised_error_regression_bounds(ex1):
    for s in (1, 2):
        assert np.max(np.abs(ex1[f"ctrl{s}.xi_1"])) <= 0.85
        assert all(np.max(np.abs(ex1[f"ctrl{s}.xi_{j}"])) <= 0.5 for j in (2, 3, 4))


def test_e1_3_and_e1_4_final_band_by_the_designed_settling_time(ex1):
    t = ex1["time"]
    for s in (1, 2):
        T1 = ex1[f"ctrl{s}.settling_time_1"][0]
        assert T1 == pytest.approx(EX1_T1, abs=1e-4)
        e1 = ex1[f"ctrl{s}.e_1"]
        assert np.all(np.abs(e1[t >= 3.0]) < 0.05)
        assert np.all(np.abs(e1[t >= T1]) < 0.05)
        assert np.max(np.abs(e1[t >= T1])) <= 0.045


def test_e1_5_pendulums_stay_in_the_model_domain(ex1):
    assert not ex1["plant.out_of_domain"].any()
    for s in (1, 2):
        assert np.max(np.abs(ex1[f"plant.theta_{s}"])) < math.pi / 2


def test_e1_6_control_effort(ex1):
    for s in (1, 2):
        u = np.abs(ex1[f"ctrl{s}.u"])
        assert np.max(u) <= 1.0e4
        assert np.percentile(u, 99) <= 3000.0
        assert np.median(u) <= 30.0


def test_e1_7_estimates_dynamic_signals_bounded_and_everything_finite(ex1):
    for s in (1, 2):
        for j in (1, 2, 3, 4):
            theta = ex1[f"ctrl{s}.theta_hat_{j}"]
            assert np.min(theta) >= -1e-9 and np.max(theta) <= 3.0
        assert np.max(ex1[f"ctrl{s}.psi"]) <= 2.0
    assert all_finite(ex1)


def test_example1_matches_the_reference_implementations_measurements(ex1):
    """Spec §7.1, columns "Ex1 co-sim h = 1e-4, sub 1 / sub 2": same scheme as the reference
    implementation, so each number agrees to the digits printed (one unit of the last digit;
    entry times: one step plus the rounding, 1e-3 s)."""
    t = ex1["time"]
    expected = {
        1: dict(xi=[0.709, 0.101, 0.097, 0.299], entry=[1.940, 0.000, 0.913, 0.898], e1_after=0.0355,
                u_max=3856.0, u_max_t=18.35, d_max=2699.0, pct=[7.8, 103.0, 1626.0], theta=[1.55, 0.10, 0.20, 0.62],
                psi=1.44, theta_max=1.50, z_max=0.87, zdot_max=15.0),
        2: dict(xi=[0.740, 0.065, 0.119, 0.372], entry=[1.893, 0.000, 1.008, 0.967], e1_after=0.0370,
                u_max=4888.0, u_max_t=0.88, d_max=3910.0, pct=[10.4, 84.0, 1563.0], theta=[1.03, 0.010, 0.020, 0.071],
                psi=1.22, theta_max=1.44, z_max=0.38, zdot_max=18.0),
    }
    bands = (0.05, 1.0, 0.1, 1.0)
    for s, ref in expected.items():
        c = f"ctrl{s}"
        u = np.abs(ex1[f"{c}.u"])
        assert [np.max(np.abs(ex1[f"{c}.xi_{j}"])) for j in (1, 2, 3, 4)] == pytest.approx(ref["xi"], abs=1e-3)
        assert [band_entry_time(t, ex1[f"{c}.e_{j}"], b) for j, b in zip((1, 2, 3, 4), bands)] == \
            pytest.approx(ref["entry"], abs=1e-3)
        assert np.max(np.abs(ex1[f"{c}.e_1"][t >= EX1_T1])) == pytest.approx(ref["e1_after"], abs=1e-4)
        assert np.max(u) == pytest.approx(ref["u_max"], abs=1.0)
        assert t[np.argmax(u)] == pytest.approx(ref["u_max_t"], abs=0.01)
        assert np.max(np.abs(ex1[f"dz.y_{s}"])) == pytest.approx(ref["d_max"], abs=1.0)
        for value, expected, tolerance in zip(np.percentile(u, [50, 90, 99]), ref["pct"], (0.1, 1.0, 1.0)):
            assert value == pytest.approx(expected, abs=tolerance)
        for j, expected in enumerate(ref["theta"], start=1):
            assert np.max(ex1[f"{c}.theta_hat_{j}"]) == pytest.approx(expected, abs=1e-2 if expected >= 0.1 else 1e-3)
        assert np.max(ex1[f"{c}.psi"]) == pytest.approx(ref["psi"], abs=0.01)
        assert np.max(np.abs(ex1[f"plant.theta_{s}"])) == pytest.approx(ref["theta_max"], abs=0.01)
        assert np.max(np.abs(ex1[f"plant.z_{s}"])) == pytest.approx(ref["z_max"], abs=0.01)
        assert np.max(np.abs(ex1[f"plant.zdot_{s}"])) == pytest.approx(ref["zdot_max"], abs=1.0)


def test_example1_without_the_dead_zone_ci_horizon():
    """Spec §7.2 allows a 5 s CI horizon checking E1-1, E1-3 and E1-5: used here for f = u."""
    result = example1_diagram(dead_zone=False).run(0.0, 5.0, EX1_STEP, record=[
        *(f"ctrl{s}.{v}" for s in (1, 2) for v in ("funnel_violation", "xi_1", "xi_2", "xi_3", "xi_4", "e_1")),
        "plant.out_of_domain", "plant.theta_1", "plant.theta_2"])
    t = result["time"]
    for s in (1, 2):
        assert result[f"ctrl{s}.funnel_violation"][-1] == 0
        assert all(np.max(np.abs(result[f"ctrl{s}.xi_{j}"])) < 1.0 for j in (1, 2, 3, 4))
        assert np.all(np.abs(result[f"ctrl{s}.e_1"][t >= 3.0]) < 0.05)
    assert not result["plant.out_of_domain"].any()


def test_example1_saturated_actuator_breaks_the_funnel():
    """Spec §4: the validated set peaks at 4.9 kN, so a realistic limit (|f| <= 1 kN) is a stress
    test the theory does not cover: the funnel is left before 2 s (measured: 0.676 s)."""
    fault = {**channel(1, effect="saturation", t_on=0.0, sat_min=-1000.0, sat_max=1000.0),
             **channel(2, effect="saturation", t_on=0.0, sat_min=-1000.0, sat_max=1000.0)}
    first, _ = run_until_failure(example1_diagram(fault=fault), EX1_STEP, 2.0, ["ctrl1", "ctrl2"])
    assert first and min(first.values()) < 2.0
