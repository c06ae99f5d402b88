"""The AGV FMUs in co-simulation: FMPy-driven closed loops against the monolithic diagram, state
save/restore, the scenario files and the orchestrator (spec ``agv_path_following.md`` §6, §7).

Every FMU's ``fmpy validate`` with zero problems is checked for all FMUs by
``tests/test_fmu_layer.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ftc_fmu.controllers.agv_comparison import (BLOCKS, CONNECTIONS, COMPONENT_ORDER, FMUS, MANEUVERS, all_cases,
                                                build_diagram, case_metrics, case_name, component_parameters,
                                                expanded_connections, run_case, scenario_record, scenario_toml)

from .fmi_helpers import open_fmu

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "agv"
H = 1e-3


class FmuLoop:
    """The six FMUs of a case driven through FMPy in the Gauss-Seidel order of ``BlockDiagram``."""

    def __init__(self, fmu, case, stack):
        self.diagram = build_diagram(*case)
        parameters = component_parameters(*case)
        self.handles = {}
        for name in COMPONENT_ORDER:
            handle = stack.enter_context(open_fmu(fmu(FMUS[name]), instance_name=name))
            handle.initialize(**parameters[name])
            self.handles[name] = handle
        self.source_of = {target: source for source, target in expanded_connections()}
        self.actions = self.diagram.schedule()
        self.values = {}

    def read(self, component, names):
        handle = self.handles[component]
        reals = [n for n in names if handle.types[n] == "Real"]
        flags = [n for n in names if handle.types[n] == "Boolean"]
        for n, v in zip(reals, handle.fmu.getReal([handle.vr[n] for n in reals])):
            self.values[f"{component}.{n}"] = v
        if flags:
            for n, v in zip(flags, handle.fmu.getBoolean([handle.vr[n] for n in flags])):
                self.values[f"{component}.{n}"] = float(v)

    def evaluate(self):
        for action in self.actions:
            if action.kind == "get":
                self.read(action.component, action.variables)
            else:
                handle = self.handles[action.component]
                names = action.variables
                values = [self.values[self.source_of[f"{action.component}.{n}"]] for n in names]
                handle.fmu.setReal([handle.vr[n] for n in names], values)

    def run(self, k0, steps, signals):
        rows = []
        for k in range(k0, k0 + steps + 1):
            self.evaluate()
            for component in {s.split(".")[0] for s in signals}:
                self.read(component, [s.split(".")[1] for s in signals if s.startswith(component + ".")])
            rows.append([self.values[s] for s in signals])
            if k == k0 + steps:
                break
            for handle in self.handles.values():
                handle.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        return np.array(rows)


def all_signals():
    signals = []
    for name in COMPONENT_ORDER:
        block = BLOCKS[name]
        signals += [f"{name}.{o.name}" for o in block.outputs if o.kind in (float, bool)]
    return signals


@pytest.mark.parametrize("case", [("dlc", "+", "PPC-FTC"), ("scurve", "-", "CBC")], ids="_".join)
def test_fmus_driven_by_fmpy_equal_the_monolithic_diagram_bit_for_bit(fmu, case):
    """0.4 s of the closed loop (400 steps, every Real and Boolean output of the six FMUs) in the
    same Gauss-Seidel order: identical to the last bit. The first 0.4 s include the torque
    saturation, the funnel's fastest shrinking and the fault's rise."""
    from contextlib import ExitStack

    signals = all_signals()
    expected = build_diagram(*case).run(0.0, 0.4, H, record=signals)
    with ExitStack() as stack:
        loop = FmuLoop(fmu, case, stack)
        got = loop.run(0, 400, signals)
    for i, signal in enumerate(signals):
        assert np.array_equal(got[:, i], expected[signal].astype(float)), signal
    assert np.ptp(expected["vehicle.y"]) > 0.01 and np.ptp(expected["steering.b_hat"]) > 0.0


def test_fmu_state_save_and_restore_of_the_whole_loop(fmu):
    """getFMUstate / setFMUstate and their serialized form (the path table pickles as its builder call)
    reproduce the rest of the run bit for bit."""
    from contextlib import ExitStack

    signals = ["vehicle.y", "path.s_path", "path.e_d", "steering.steer_column_cmd", "steering.b_hat",
               "steering.a_hat_1", "speed.wheel_torque_cmd", "speed.bv_hat", "steer_fault.y_1"]
    with ExitStack() as stack:
        loop = FmuLoop(fmu, ("scurve", "+", "PPC-FTC"), stack)
        loop.run(0, 150, signals)
        states = {name: h.fmu.getFMUstate() for name, h in loop.handles.items()}
        first = loop.run(150, 100, signals)
        for name, h in loop.handles.items():
            h.fmu.setFMUstate(states[name])
        second = loop.run(150, 100, signals)
        for name, h in loop.handles.items():
            blob = h.fmu.serializeFMUstate(states[name])
            h.fmu.setFMUstate(h.fmu.deSerializeFMUstate(blob))
            h.fmu.freeFMUstate(states[name])
        third = loop.run(150, 100, signals)
    assert np.array_equal(first, second) and np.array_equal(first, third)
    assert np.ptp(first[:, 0]) > 0.0


def test_fmus_refuse_bad_parameters_with_a_named_error(fmu):
    """A value outside its range is refused at set time (fmi2Error from the setter); a relation
    between parameters (here the S-curve speed plan reaching v_d^2 <= 0) at initialization
    (fmi2Error from fmi2ExitInitializationMode); both logged by name; the FMU then refuses to step."""
    with open_fmu(fmu("agv_path_controller")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match="fmi2SetInteger.*error"):
            handle.set(mode=7)
        assert any("AgvPathController.mode = 7 is not allowed: expected one of 0, 1, 2, 3" in line
                   for line in handle.log), handle.log
    with open_fmu(fmu("agv_path_reference")) as handle:
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode.*error"):
            handle.initialize(v_d0=5.0)
        assert any("v_d0 = 5 m/s" in line and "v_d^2" in line for line in handle.log), handle.log
        with pytest.raises(FMICallException, match="error"):
            handle.fmu.doStep(0.0, H)


# ---------------------------------------------------------------------------------------------- scenario files
@pytest.mark.parametrize("case", all_cases(), ids=lambda c: case_name(*c))
def test_scenario_file_is_current_and_consistent_with_the_blocks(case):
    """The 16 files of scenarios/agv (written by generate_scenarios.py) equal the case data; every
    parameter is accepted by its block, every signal exists, every link matches CONNECTIONS."""
    path = SCENARIO_DIR / f"{case_name(*case)}.toml"
    text = path.read_text(encoding="utf-8")
    assert text == scenario_toml(*case), "regenerate with: python scenarios/agv/generate_scenarios.py"
    data = tomllib.loads(text)
    assert data["experiment"]["stop"] == MANEUVERS[case[0]].duration and data["experiment"]["step"] == H
    outputs = {}
    for name, table in data["components"].items():
        block = BLOCKS[name](**table.get("parameters", {}))  # range-checked like the FMU would
        outputs[name] = {o.name for o in block.outputs}
        assert table["fmu"] == FMUS[name]
    assert [(c["from"], c["to"], c.get("through")) for c in data["connections"]] == list(CONNECTIONS)
    signals = list(data["output"]["record"])
    for figure in data["figures"]:
        for panel in figure["panels"]:
            signals += panel["signals"] + list(panel.get("x", []))
    for metric in data["metrics"].values():
        signals += [metric[k] for k in ("signal", "lower", "upper") if isinstance(metric.get(k), str)]
    for signal in signals:
        component, variable = signal.split(".")
        assert variable in outputs[component], signal
    assert {f["name"] for f in data["figures"]} == {"track", "preview_error", "speed", "commands", "estimates"}
    # the track is a plane plot: the path reference's foot point (y_ref against x_ref) and the
    # vehicle's Y against its X on the same axes; true scales on the S-curve
    track = next(f for f in data["figures"] if f["name"] == "track")
    plane = [(p["x"], p["signals"], p["equal_aspect"]) for p in track["panels"] if "x" in p]
    assert plane == [(["path.x_ref", "vehicle.x"], ["path.y_ref", "vehicle.y"], case[0] == "scurve")]
    assert all(signal in data["output"]["record"] for xs, signals, _ in plane for signal in xs + signals)


# ---------------------------------------------------------------------------------------------- orchestrator
@pytest.fixture(scope="module")
def orchestrator():
    import orchestrator as package
    return package


def test_every_scenario_validates_in_the_orchestrator(orchestrator, fmu):
    for name in set(FMUS.values()):
        fmu(name)
    for case in all_cases():
        system = orchestrator.load_scenario(SCENARIO_DIR / f"{case_name(*case)}.toml")
        system.validate()


def test_orchestrator_cosimulation_equals_the_monolithic_run(orchestrator, fmu, tmp_path):
    """Spec §6 / issue: co-simulation and the monolithic run of the same blocks agree to 1e-9 (here:
    exactly) with the same step order, over the whole 20 s DLC run with PPC-FTC; the scenario's
    metrics then hold the §7.3 verdicts (no funnel violation)."""
    for name in set(FMUS.values()):
        fmu(name)
    case = ("dlc", "-", "PPC-FTC")
    result = orchestrator.run_scenario(SCENARIO_DIR / f"{case_name(*case)}.toml", out=tmp_path, plots=False)
    expected = run_case(*case, record=scenario_record())
    assert np.array_equal(np.asarray(result.time), expected["time"])
    for signal in scenario_record():
        assert np.max(np.abs(np.asarray(result[signal], dtype=float) - expected[signal])) <= 1e-9, signal
        assert np.array_equal(np.asarray(result[signal], dtype=float), expected[signal].astype(float)), signal
    summary = json.loads((tmp_path / "summary.json").read_text())
    metrics = summary["metrics"]
    assert metrics["ep_funnel"]["count"] == 0 and metrics["ev_funnel"]["count"] == 0
    ours = case_metrics(expected, MANEUVERS["dlc"].duration)
    # the orchestrator's RMS includes the point at the stop time, ours (like the reference) does not
    assert metrics["rms_ep_t10"] == pytest.approx(ours["rms_ep_t10"], rel=1e-3)


def test_ppc_ftc_under_a_jacobi_master_keeps_the_funnel(orchestrator, fmu):
    """§6: a Jacobi master (each direct-feedthrough link then adds one step of delay, up to three in the
    steering loop) is fine at h = 1 ms: the DLC with PPC-FTC stays inside both funnels."""
    for name in set(FMUS.values()):
        fmu(name)
    system = orchestrator.load_scenario(SCENARIO_DIR / "dlc_pos_ppc_ftc.toml")
    system.algorithm = "jacobi"
    result = orchestrator.run_scenario(system, write=False)
    monolithic = run_case("dlc", "+", "PPC-FTC", record=scenario_record())
    e_p = np.asarray(result["steering.e_p"])
    assert np.all((e_p > np.asarray(result["steering.bound_lo_p"])) & (e_p < np.asarray(result["steering.bound_up_p"])))
    e_v = np.asarray(result["speed.e_v"])
    assert np.all((e_v > np.asarray(result["speed.bound_lo_v"])) & (e_v < np.asarray(result["speed.bound_up_v"])))
    assert not np.array_equal(e_p, monolithic["steering.e_p"])  # the delays are really there
    assert np.sqrt(np.mean(e_p[10000:] ** 2)) < 2.0 * np.sqrt(np.mean(monolithic["steering.e_p"][10000:] ** 2))


def test_native_fmus_reproduce_the_python_closed_loop_bit_for_bit(orchestrator, tmp_path):
    """The DLC with PPC-FTC through the orchestrator, first 1 s (the torque saturation, the funnel's
    fastest shrinking, some 280 projection-sample crossings): every component whose FMU has kernels
    on its native FMU gives a results.csv (``%.17g``) identical to the run on the Python FMUs.
    Components without kernels keep their Python FMU in both runs."""
    from ftc_fmu.backends.build import ensure_built
    from ftc_fmu.fmu.registry import has_kernels

    results = {}
    switched = set()
    for backend in ("python", "native"):
        system = orchestrator.load_scenario(SCENARIO_DIR / "dlc_pos_ppc_ftc.toml")
        system.metrics = {}  # windows such as t >= 10 s are empty in this short run
        for name, spec in system.components.items():
            native = backend == "native" and has_kernels(spec.fmu)
            if native:
                switched.add(name)
            spec.fmu = str(ensure_built([spec.fmu], backend="native" if native else "python")[0])
        orchestrator.run_scenario(system, out=tmp_path / backend, stop=1.0, plots=False)
        results[backend] = (tmp_path / backend / "results.csv").read_text()
    assert {"vehicle", "path", "steering", "speed"} <= switched
    assert results["native"] == results["python"]
    rows = np.loadtxt(tmp_path / "native" / "results.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == 1001 and np.ptp(rows[:, 1:], axis=0).max() > 0.0
