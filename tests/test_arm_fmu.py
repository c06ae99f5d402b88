"""One-link arm FMUs through FMPy (spec ``pure_feedback_arm.md`` §6, unit tests U1–U5).

``fmpy validate`` with zero problems is checked for every FMU by ``tests/test_fmu_layer.py``; here:
the variables of the spec's §6 tables with their causality and variability (U5), the plant open
loop (U1), the reference (U3), the controller at t = 0 (U4), the plant's refusal to produce NaN,
and state save/restore of the controller's hidden states.
"""

from __future__ import annotations

import csv
import math

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from .fmi_helpers import open_fmu
from .test_arm_blocks import CASE2_CONTROLLER, CASE_IC

PLANT, REFERENCE, CONTROLLER = "arm_one_link", "arm_reference_sine", "arm_ft_fuzzy_controller"

#: Spec §6 tables: name -> (causality, variability) (variability None: not checked).
SPEC_TABLES = {
    REFERENCE: {**{p: ("parameter", "fixed") for p in ("amplitude", "omega", "phase", "offset")},
                **{o: ("output", "continuous") for o in ("y_d", "y_d_dot", "y_d_ddot")}},
    CONTROLLER: {**{i: ("input", "continuous") for i in ("y_d", "y_d_dot", "q_meas", "q_dot_meas")},
                 **{o: ("output", "continuous") for o in ("u", "s1", "s2", "alpha1", "alpha1_f", "theta_hat",
                                                          "phi_hat", "r_dyn", "sts1", "sts2")},
                 **{p: ("parameter", "tunable") for p in ("k1", "k2", "l1", "l2", "beta", "a1", "a2", "tau",
                                                          "gamma_theta", "sigma_theta", "gamma_phi", "sigma_phi",
                                                          "nu1", "nu2", "c_r", "rho_min")},
                 **{p: ("parameter", "fixed") for p in ("theta_hat0", "phi_hat0", "r0", "fuzzy_width",
                                                        "theta_hat_max", "phi_hat_max", "u_limit", "n_substeps")}},
    PLANT: {"u_f": ("input", "continuous"),
            **{o: ("output", "continuous") for o in ("q", "q_dot", "y", "z_unmod", "delta_torque")},
            **{p: ("parameter", "fixed") for p in ("inertia", "viscous_friction", "mass", "gravity", "link_length",
                                                   "unmod_decay", "unmod_gain", "unmod_offset", "delta_c1",
                                                   "delta_c2", "q0", "q_dot0", "z0", "h_internal")}},
}
SPEC_UNITS = {PLANT: dict(q="rad", q_dot="rad/s", u_f="N.m", delta_torque="N.m", inertia="kg.m2",
                          viscous_friction="N.m.s/rad", gravity="m/s2", h_internal="s"),
              CONTROLLER: dict(u="N.m", y_d="rad", y_d_dot="rad/s", q_meas="rad", q_dot_meas="rad/s", tau="s",
                               nu1="rad", nu2="rad/s", u_limit="N.m"),
              REFERENCE: dict(y_d="rad", y_d_dot="rad/s", y_d_ddot="rad/s2", omega="rad/s")}


@pytest.mark.parametrize("name", [REFERENCE, CONTROLLER, PLANT])
def test_u5_spec_variables_exist_with_their_causality_variability_and_unit(fmu, name):
    description = fmpy.read_model_description(str(fmu(name)))
    variables = {v.name: v for v in description.modelVariables}
    for variable, (causality, variability) in SPEC_TABLES[name].items():
        assert variable in variables, f"{name}: missing {variable}"
        assert variables[variable].causality == causality, variable
        assert variables[variable].variability == variability, variable
    for variable, unit in SPEC_UNITS[name].items():
        assert variables[variable].unit == unit, variable
    if name == CONTROLLER:
        assert variables["n_substeps"].type == "Integer"
    dependencies = {u.variable.name: sorted(v.name for v in u.dependencies) for u in description.outputs}
    if name == PLANT:
        assert all(d == [] for d in dependencies.values())  # no feedthrough: no algebraic loop
    if name == CONTROLLER:
        assert dependencies["u"] == sorted(["y_d", "y_d_dot", "q_meas", "q_dot_meas"])
        assert dependencies["theta_hat"] == dependencies["phi_hat"] == dependencies["r_dyn"] == []
        assert dependencies["s1"] == ["q_meas", "y_d"]


def test_u1_plant_fmu_open_loop(fmu):
    """Spec §2.2 open-loop values at H = 1 ms, h_internal = 1e-4 s: |dq| <= 1e-5 rad."""
    h = 1e-3
    with open_fmu(fmu(PLANT)) as plant:
        plant.initialize(q0=0.5, q_dot0=0.0, z0=0.5, h_internal=1e-4, u_f=0.0)
        samples = {}
        for k in range(10000):
            plant.fmu.doStep(k * h, h)
            if k + 1 in (1000, 2000, 5000, 10000):
                samples[k + 1] = plant.get("q", "z_unmod")
    for k, q_expected in ((1000, -0.307055), (2000, 0.189396), (5000, -0.044559), (10000, 0.003953)):
        assert abs(samples[k][0] - q_expected) <= 1e-5, k
    assert abs(samples[10000][1] - 0.500075) <= 1e-5

    result = fmpy.simulate_fmu(str(fmu(PLANT)), start_values=dict(q0=0.0, z0=0.5, u_f=5.0), stop_time=60.0,
                               step_size=h, output_interval=1.0, output=["q", "q_dot", "z_unmod"])
    assert abs(result["q"][-1] - 0.530757) <= 1e-5 and abs(result["q_dot"][-1]) <= 1e-5
    assert abs(result["z_unmod"][-1] - 0.781703) <= 1e-5


def test_plant_fmu_reports_a_runaway_as_an_error_not_nan(fmu):
    with open_fmu(fmu(PLANT), "arm") as plant:
        plant.initialize(u_f=1e200)
        with pytest.raises(FMICallException):
            plant.fmu.doStep(0.0, 1e-3)
        values = plant.get("q", "q_dot", "z_unmod")
    assert values == [0.5, 0.0, 0.5]
    assert any("non-finite" in line and "'arm'" in line for line in plant.log), plant.log


def test_u3_reference_fmu(fmu):
    with open_fmu(fmu(REFERENCE)) as ref:
        ref.initialize()
        assert ref.get("y_d", "y_d_dot", "y_d_ddot") == [0.0, 1.0, -0.0]
        ref.fmu.doStep(0.0, math.pi / 2)
        y_d, y_d_dot, y_d_ddot = ref.get("y_d", "y_d_dot", "y_d_ddot")
    assert y_d == 1.0 and abs(y_d_dot) < 1e-15 and y_d_ddot == -1.0


@pytest.mark.parametrize("case, expected", [
    (1, dict(alpha1=-3.070046, s2=3.070046, u=-84.028613, sts1=0.482334, sts2=0.514193)),
    (2, dict(alpha1=1.883730, s2=-1.583730, u=35.998536)),
])
def test_u4_controller_fmu_outputs_at_t0(fmu, case, expected):
    """Spec §5.7 check values (6 decimals printed: compared to half a unit of the last decimal),
    and the inputs set in initialization mode give the same outputs as those set after it."""
    ic = CASE_IC[case]
    inputs = dict(y_d=0.0, y_d_dot=1.0, q_meas=ic["q0"], q_dot_meas=ic["q_dot0"])
    parameters = CASE2_CONTROLLER if case == 2 else {}
    names = list(expected) + ["alpha1_f", "theta_hat", "phi_hat", "r_dyn"]
    with open_fmu(fmu(CONTROLLER)) as ctrl:
        ctrl.initialize(**parameters, **inputs)
        values = dict(zip(names, ctrl.get(*names)))
    for name, value in expected.items():
        assert abs(values[name] - value) <= 5e-7 * max(1.0, abs(value)), (name, values[name])
    assert values["alpha1_f"] == values["alpha1"]
    assert (values["theta_hat"], values["phi_hat"], values["r_dyn"]) == (
        (0.5, 0.1, 0.5) if case == 1 else (0.2, 0.0, 0.5))
    with open_fmu(fmu(CONTROLLER)) as ctrl:
        ctrl.initialize(**parameters)
        ctrl.set(**inputs)
        assert ctrl.get(*names) == [values[n] for n in names]


def test_controller_fmu_state_restore_includes_filter_and_estimates(fmu):
    """getFMUstate/setFMUstate (and serialization) bring back alpha1_f, theta_hat, phi_hat, r."""
    h = 1e-3
    names = ("u", "alpha1_f", "theta_hat", "phi_hat", "r_dyn")
    with open_fmu(fmu(CONTROLLER)) as ctrl:
        ctrl.initialize()

        def run(k0, n):
            trace = []
            for k in range(k0, k0 + n):
                t = k * h
                ctrl.set(y_d=math.sin(t), y_d_dot=math.cos(t), q_meas=math.sin(t) + 0.05 * math.cos(3 * t),
                         q_dot_meas=math.cos(t) - 0.15 * math.sin(3 * t))
                trace.append(ctrl.get(*names))
                ctrl.fmu.doStep(t, h)
            return trace

        run(0, 200)
        state = ctrl.fmu.getFMUstate()
        first = run(200, 300)
        ctrl.fmu.setFMUstate(state)
        second = run(200, 300)
        ctrl.fmu.setFMUstate(ctrl.fmu.deSerializeFMUstate(ctrl.fmu.serializeFMUstate(state)))
        third = run(200, 300)
        ctrl.fmu.freeFMUstate(state)
    assert first == second == third
    assert len({tuple(row) for row in first}) == len(first)


def test_controller_fmu_escape_is_a_logged_error_with_safeguard_advice(fmu):
    """A constant large error drives the bare laws to a finite escape (spec §4.2): the FMU logs it
    and fails the step instead of returning inf/NaN."""
    with open_fmu(fmu(CONTROLLER), "ctrl") as ctrl:
        ctrl.initialize(y_d=0.0, y_d_dot=0.0, q_meas=1.5, q_dot_meas=2.0)
        with pytest.raises(FMICallException):
            for k in range(2000):
                ctrl.get("u")
                ctrl.fmu.doStep(k * 1e-3, 1e-3)
    assert any("theta_hat_max" in line for line in ctrl.log), ctrl.log[-3:]


# ------------------------------------------------------------------------- co-simulation = monolithic
def cosimulate(fmu, data: dict, stop: float, h: float = 1e-3):
    """Drive the scenario's FMUs through FMPy with the Gauss-Seidel schedule of the monolithic
    diagram (same order: set a component's inputs just before reading its outputs, then doStep
    every component); return every Real output at every communication point."""
    from .test_arm_closed_loop import diagram_from_scenario, scenario_links

    diagram = diagram_from_scenario(data)
    split = lambda signal: tuple(signal.split("."))
    sources = {split(target): split(source) for source, target in scenario_links(data)}
    handles = {}
    try:
        for name, component in data["components"].items():
            handle = open_fmu(fmu(component["fmu"]), name)
            handles[name] = handle.__enter__(), handle
        fmus = {name: pair[0] for name, pair in handles.items()}
        for name, component in data["components"].items():
            fmus[name].initialize(0.0, **component.get("parameters", {}), **component.get("start", {}))
        real_outputs = {name: [o.name for o in block.outputs if o.kind is float]
                        for name, block in diagram.blocks.items()}
        values = {}
        plan = []
        for action in diagram.schedule():
            f = fmus[action.component]
            if action.kind == "set":
                targets = [f.vr[v] for v in action.variables]
                plan.append(("set", f, targets, [sources[(action.component, v)] for v in action.variables]))
            else:
                names = [v for v in action.variables if v in real_outputs[action.component]]
                plan.append(("get", f, [f.vr[v] for v in names], [(action.component, v) for v in names]))
        recorders = [(fmus[name], [fmus[name].vr[v] for v in outputs], [f"{name}.{v}" for v in outputs])
                     for name, outputs in real_outputs.items()]
        n = int(round(stop / h))
        columns = [signal for _, _, signals in recorders for signal in signals]
        data_out = np.empty((n + 1, len(columns)))
        for k in range(n + 1):
            for kind, f, refs, keys in plan:
                if kind == "set":
                    f.fmu.setReal(refs, [values[key] for key in keys])
                elif refs:
                    values.update(zip(keys, f.fmu.getReal(refs)))
            row = []
            for f, refs, _ in recorders:
                row.extend(f.fmu.getReal(refs))
            data_out[k] = row
            if k < n:
                for f in fmus.values():
                    f.fmu.doStep(k * h, h)
        return {signal: data_out[:, i] for i, signal in enumerate(columns)}, diagram
    finally:
        for _, handle in handles.values():
            handle.__exit__(None, None, None)


@pytest.mark.parametrize("name, stop", [("case1", 6.0), ("case2", 6.0), ("saturation_15", 2.0), ("sensor_bias", 5.5)])
def test_fmus_through_fmpy_equal_the_monolithic_diagram_bit_for_bit(fmu, name, stop):
    """The four FMUs (five or six with a second fault or the sensor fault) driven through FMPy give
    every Real output bit for bit equal to the monolithic BlockDiagram of the same scenario, across
    the fault onset at 5 s (the orchestrator's Gauss-Seidel master uses this same order)."""
    from .test_arm_closed_loop import read_scenario

    data = read_scenario(name)
    cosim, diagram = cosimulate(fmu, data, stop)
    mono = diagram.run(0.0, stop, 1e-3, record=list(cosim))
    differing = [s for s in cosim if not np.array_equal(cosim[s], mono[s])]
    assert not differing, differing
    assert len(cosim["plant.q"]) == int(round(stop * 1000)) + 1 and np.ptp(cosim["plant.q"]) > 0.5


def test_orchestrator_runs_case1_with_the_fmus_and_meets_the_criteria(tmp_path):
    """The 4 FMUs under the project's orchestrator (spec §7.3 is stated for this closed loop):
    bit for bit the monolithic diagram, hence A1–A7 and the §7.2 co-sim numbers, written to
    summary.json, with the paper's figure set as PNGs."""
    import orchestrator
    from .test_arm_closed_loop import SCENARIOS, close_to_printed, reference_trace, run

    result = orchestrator.run_scenario(SCENARIOS / "case1.toml", out=tmp_path)
    assert result.completed, result.info
    mono = run("case1")
    differing = [s for s in mono if s != "time" and s in result and not np.array_equal(result[s], mono[s])]
    assert not differing, differing
    assert np.array_equal(result.time, mono["time"])
    assert np.max(np.abs(result["plant.q"] - reference_trace(1)["x1"])) <= 1e-9
    metrics = result.metrics
    assert metrics["max_e_after_tconv"] <= 0.05 and metrics["rms_e_after_tconv"] <= 0.03     # A1, A2
    assert metrics["band_entry_0_05"] <= 10.0                                                # A3
    assert metrics["max_u_after_1s"] <= 30.0 and metrics["max_u"] <= 150.0                  # A4
    for name in ("a5_theta_hat_range", "a5_phi_hat_range", "a6_r_bound", "a6_z_bound"):     # A5, A6
        assert metrics[name]["count"] == 0, name
    for name, printed in (("max_e_after_tconv", "0.03474"), ("rms_e_after_tconv", "0.01911"),
                          ("max_e_fault_window", "0.04138"), ("band_entry_0_05", "3.732"),
                          ("band_entry_0_02", "29.14"), ("max_u_after_1s", "11.20"), ("theta_hat_final", "3.552"),
                          ("phi_hat_final", "1.727")):
        assert close_to_printed(metrics[name], printed), (name, metrics[name])
    for figure in ("states", "tracking_error", "control", "estimates"):
        assert (tmp_path / f"{figure}.png").stat().st_size > 10_000
    assert (tmp_path / "summary.json").exists()


# ------------------------------------------------------------------------ native FMUs = Python FMUs
#: The arm's FMUs written as kernels (their native FMUs are built from the same source).
ARM_KERNEL_FMUS = {PLANT, REFERENCE, CONTROLLER}


def scenario_on_backend(name: str, backend: str):
    """Scenario ``name`` as an orchestrator ``System`` whose components with kernels run their
    ``backend`` FMU; the others (e.g. fault blocks not yet ported) run their Python FMU."""
    from orchestrator.sim.scenario import load_scenario

    from ftc_fmu.backends.build import ensure_built
    from ftc_fmu.fmu.registry import has_kernels
    from .test_arm_closed_loop import SCENARIOS

    system = load_scenario(SCENARIOS / f"{name}.toml")
    for spec in system.components.values():
        spec.fmu = str(ensure_built([spec.fmu], backend=backend if has_kernels(spec.fmu) else "python")[0])
    system.metrics = {}  # their windows lie beyond the shortened horizon; results.csv is what is compared
    return system


def test_orchestrator_case1_with_the_native_fmus_equals_the_python_fmus_bit_for_bit(tmp_path):
    """Case 1 (paper case: actuator fault from 5 s) through the orchestrator for 5.5 s, once with
    the native FMUs of every component that has kernels and once with the Python FMUs: the two
    results.csv files (every recorded signal as %.17g) are identical."""
    import orchestrator
    from ftc_fmu.fmu.registry import has_kernels

    from .test_arm_closed_loop import read_scenario

    names = {component["fmu"] for component in read_scenario("case1")["components"].values()}
    assert ARM_KERNEL_FMUS <= names and all(has_kernels(name) for name in ARM_KERNEL_FMUS)
    tables = {}
    for backend in ("python", "native"):
        result = orchestrator.run_scenario(scenario_on_backend("case1", backend), out=tmp_path / backend, stop=5.5,
                                           plots=False)
        assert result.completed, result.info
        tables[backend] = (tmp_path / backend / "results.csv").read_bytes()
    if tables["native"] != tables["python"]:
        python, native = (tables[b].decode().splitlines() for b in ("python", "native"))
        names = next(csv.reader(python[:1]))
        python, native = (np.loadtxt(lines[1:], delimiter=",", ndmin=2) for lines in (python, native))
        differing = [n for k, n in enumerate(names) if python.shape != native.shape
                     or not np.array_equal(python[:, k], native[:, k])]
        pytest.fail(f"native and Python FMUs differ in {differing or 'the CSV text'}")
    assert tables["python"].count(b"\n") == 5501 + 1  # header and t = 0, 0.001, ..., 5.5 s


@pytest.mark.parametrize("u_f", [1e100, 1e200])
def test_native_plant_refuses_a_runaway_like_the_python_plant(u_f):
    """The same refusal, message and kept state in both FMUs; with u_f = 1e100 the Python step
    meets math.sin(inf) (a ValueError, where C's sin gives NaN), with 1e200 only NaN."""
    from ftc_fmu.backends.build import ensure_built

    seen = {}
    for backend in ("python", "native"):
        with open_fmu(ensure_built([PLANT], backend=backend)[0], "arm") as plant:
            plant.initialize(u_f=u_f)
            with pytest.raises(FMICallException):
                plant.fmu.doStep(0.0, 1e-3)
            seen[backend] = (list(plant.log), plant.get("q", "q_dot", "z_unmod"))
    assert seen["native"] == seen["python"]
    assert seen["native"][1] == [0.5, 0.0, 0.5] and "ArmDivergedError" in seen["native"][0][-1]
