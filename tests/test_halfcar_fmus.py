"""The half-car FMUs through FMPy: the co-simulated closed loop equals the monolithic diagram bit for bit.

Each FMU's ``fmpy validate`` (zero problems) and model-description checks run in
``tests/test_fmu_layer.py`` for every FMU in ``fmus/``, these included.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import has_kernels, load_slave_class

from .fmi_helpers import open_fmu
from .test_halfcar_closed_loop import (BODY, DT, ROAD, build_diagram, fault_parameters,
                                       load_reference)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "halfcar"
PLANT_OUTPUTS = ("z_c", "dz_c", "phi", "dphi", "ddz_c", "ddphi", "defl_f", "defl_r", "tire_load_ratio_f",
                 "tire_load_ratio_r")
CTRL_OUTPUTS = ("v_f", "v_r", "m_hat", "i_hat", "nn_norm_heave", "nn_norm_pitch")
FAULT_FMU = "actuator_fault_2"


class Component:
    """An FMU instance with batched value references for the loop below."""

    def __init__(self, handle, inputs, outputs):
        self.handle = handle
        self.fmu = handle.fmu
        self.input_refs = [handle.vr[n] for n in inputs]
        self.output_refs = [handle.vr[n] for n in outputs]
        self.outputs = list(outputs)

    def set(self, values) -> None:
        if self.input_refs:
            self.fmu.setReal(self.input_refs, list(values))

    def get(self) -> List[float]:
        return self.fmu.getReal(self.output_refs)


def cosimulate(fmu, road_case: int, case: str, steps: int, seed: int = 0) -> Dict[str, np.ndarray]:
    """The spec 6.1 loop through FMPy in the Gauss-Seidel order of ``BlockDiagram``.

    At each t_k: read the road and the plant's state outputs, set the controller's inputs and read its
    commands, (set the fault's inputs and read the faulty forces), set the plant's inputs, then step
    every FMU from t_k, with t_k = k * DT as the diagram computes it.
    """
    with open_fmu(fmu("halfcar_road"), "road") as road_h, \
            open_fmu(fmu("halfcar_ftc_controller"), "ctrl") as ctrl_h, \
            open_fmu(fmu("halfcar_plant"), "plant") as plant_h:
        road_h.initialize(road_case=road_case)
        ctrl_h.initialize(enabled=case != "passive")
        plant_h.initialize()
        road = Component(road_h, (), ROAD)
        ctrl = Component(ctrl_h, BODY, CTRL_OUTPUTS)
        plant = Component(plant_h, ("u_f", "u_r") + ROAD, PLANT_OUTPUTS)
        components = [road, ctrl, plant]
        fault = None
        fault_context = open_fmu(fmu(FAULT_FMU), "fault") if case not in ("faultfree", "passive") else None
        if fault_context is not None:
            fault_h = fault_context.__enter__()
            fault_h.initialize(**fault_parameters(case, seed))
            fault = Component(fault_h, ("u_1", "u_2"), ("y_1", "y_2"))
            mode_refs = [fault_h.vr["mode_1"], fault_h.vr["mode_2"]]
            components.append(fault)
        rows = []
        try:
            for k in range(steps + 1):
                road_values = road.get()
                plant_values = plant.get()
                ctrl.set(plant_values[:4])
                ctrl_values = ctrl.get()
                forces = ctrl_values[:2]
                modes = [0, 0]
                if fault is not None:
                    fault.set(forces)
                    forces = fault.get()
                    modes = fault.fmu.getInteger(mode_refs)
                plant.set(list(forces) + list(road_values))
                rows.append(plant_values + ctrl_values + list(forces) + list(modes))
                if k == steps:
                    break
                t = k * DT
                for component in components:
                    component.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
        finally:
            if fault_context is not None:
                fault_context.__exit__(None, None, None)
    data = np.array(rows)
    names = ([f"plant.{n}" for n in PLANT_OUTPUTS] + [f"ctrl.{n}" for n in CTRL_OUTPUTS]
             + ["applied_f", "applied_r", "mode_f", "mode_r"])
    return {name: data[:, i] for i, name in enumerate(names)}


def diagram_run(road_case: int, case: str, steps: int, seed: int = 0) -> Dict[str, np.ndarray]:
    diagram = build_diagram(road_case, case, seed)
    record = [f"plant.{n}" for n in PLANT_OUTPUTS] + [f"ctrl.{n}" for n in CTRL_OUTPUTS]
    faulty = "fault" in diagram.blocks
    record += ["fault.y_1", "fault.y_2", "fault.mode_1", "fault.mode_2"] if faulty else ["ctrl.v_f", "ctrl.v_r"]
    result = diagram.run(0.0, steps * DT, DT, record=record)
    result["applied_f"], result["applied_r"] = result[record[-4 if faulty else -2]], result[record[-3 if faulty else -1]]
    if faulty:
        result["mode_f"], result["mode_r"] = result["fault.mode_1"], result["fault.mode_2"]
    return result


def assert_identical(cosim, mono, names) -> None:
    for name in names:
        assert np.array_equal(cosim[name], mono[name]), (
            f"{name}: co-simulation and diagram differ by {np.max(np.abs(cosim[name] - mono[name])):.3g}")


COMPARED = [f"plant.{n}" for n in PLANT_OUTPUTS] + [f"ctrl.{n}" for n in CTRL_OUTPUTS] + ["applied_f", "applied_r"]


@pytest.mark.parametrize("road_case,case", [(1, "faultfree"), (2, "passive")])
def test_cosimulation_equals_the_monolithic_diagram_bit_for_bit(fmu, road_case, case):
    """Same blocks, same step order: the FMPy loop and BlockDiagram agree exactly (spec 7.3, issue 5),
    and the co-simulated heave is within 1e-6 m of the reference trace (spec 7.3 B)."""
    steps = 5000 if road_case == 1 else 1500
    cosim = cosimulate(fmu, road_case, case, steps)
    mono = diagram_run(road_case, case, steps)
    assert_identical(cosim, mono, COMPARED)
    reference = load_reference(f"S{road_case}_{'active_faultfree' if case == 'faultfree' else case}")
    assert np.max(np.abs(cosim["plant.z_c"] - reference["zc"][:steps + 1])) <= 1e-6


def test_cosimulation_with_the_markov_fault_fmu_equals_the_diagram_and_the_reference_modes(fmu):
    """S1 with the fault library's two-channel Markov FMU, seed 0, full 5 s: bit for bit, same modes."""
    cosim = cosimulate(fmu, 1, "markov", 5000, seed=0)
    mono = diagram_run(1, "markov", 5000, seed=0)
    assert_identical(cosim, mono, COMPARED + ["mode_f", "mode_r"])
    reference = load_reference("S1_active_faulty")
    assert np.array_equal(cosim["mode_f"][:-1], reference["mf"][1:])
    assert np.array_equal(cosim["mode_r"][:-1], reference["mr"][1:])
    assert np.max(np.abs(cosim["plant.z_c"] - reference["zc"])) <= 1e-6


def test_controller_and_random_road_fmu_state_restore_reproduces_the_run(fmu):
    """getFMUstate/setFMUstate capture the adaptive estimates and counters (controller) and the RNG and
    delay buffer (random road)."""
    def drive(handle, k0, n, inputs, outputs):
        trace = []
        for k in range(k0, k0 + n):
            if inputs:
                handle.set(**{name: value(k) for name, value in inputs.items()})
            trace.append(handle.get(*outputs))
            handle.fmu.doStep(k * DT, DT)
        return trace

    body = {"z_c": lambda k: 0.02 * np.sin(0.01 * k), "dz_c": lambda k: 0.2 * np.cos(0.01 * k),
            "phi": lambda k: 0.01 * np.sin(0.02 * k), "dphi": lambda k: 0.2 * np.cos(0.02 * k)}
    cases = [("halfcar_ftc_controller", {}, body, ["v_f", "v_r", "m_hat", "i_hat", "nn_norm_heave"]),
             ("halfcar_road", {"road_case": 3, "seed": 4}, {}, ["z0_f", "z0_r", "dz0_f"])]
    for name, parameters, inputs, outputs in cases:
        with open_fmu(fmu(name)) as handle:
            handle.initialize(**parameters)
            drive(handle, 0, 400, inputs, outputs)
            state = handle.fmu.getFMUstate()
            first = drive(handle, 400, 400, inputs, outputs)
            handle.fmu.setFMUstate(state)
            second = drive(handle, 400, 400, inputs, outputs)
            handle.fmu.setFMUstate(handle.fmu.deSerializeFMUstate(handle.fmu.serializeFMUstate(state)))
            third = drive(handle, 400, 400, inputs, outputs)
            handle.fmu.freeFMUstate(state)
        assert first == second == third, name
        assert len({tuple(row) for row in first}) > 100, name


def test_inconsistent_controller_parameters_are_refused_through_fmi(fmu):
    """A relation between parameters (m_hat0 within [m_min, m_max]) is checked at initialization: the
    error is logged by name, fmi2ExitInitializationMode returns fmi2Error and the FMU refuses to step."""
    with open_fmu(fmu("halfcar_ftc_controller")) as handle:
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode.*error"):
            handle.initialize(m_hat0=950.0)
        assert any("m_hat0 = 950 kg must lie in [m_min, m_max] = [500, 900] kg" in line for line in handle.log), handle.log
        with pytest.raises(FMICallException, match="error"):
            handle.fmu.doStep(0.0, DT)
    with open_fmu(fmu("halfcar_plant")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match="fmi2SetReal.*error"):  # refused at set time
            handle.set(defl_max=0.0)
        assert any("HalfCarPlant.defl_max = 0.0 m is not allowed" in line for line in handle.log), handle.log


# ---------------------------------------------------------------------------------------------- native FMUs
#: The scenario of the native closed-loop test and its shortened horizon (s): the front bump (0 to 0.4 s),
#: the rear one (from 0.224 s) and the first Markov mode switches of seed 0.
NATIVE_SCENARIO = "s1_active_faulty"
NATIVE_STOP = 0.6


def test_native_closed_loop_results_equal_the_python_ones_bit_for_bit(tmp_path):
    """S1 with Markov actuator faults through the orchestrator, first 0.6 s: every component whose block is
    written as kernels runs on its native FMU (the others stay on their Python FMU in both runs), and
    results.csv is byte for byte the one of the all-Python run."""
    import orchestrator

    def run(backend: str):
        system = orchestrator.load_scenario(SCENARIO_DIR / f"{NATIVE_SCENARIO}.toml")
        system.metrics = {}  # several read the signals after 2 s, beyond the shortened horizon
        switched = set()
        for name, spec in system.components.items():
            native = backend == "native" and has_kernels(spec.fmu)
            spec.fmu = str(ensure_built([spec.fmu], backend="native" if native else "python")[0])
            if native:
                switched.add(name)
        result = orchestrator.run_scenario(system, out=tmp_path / backend, stop=NATIVE_STOP, plots=False)
        return result, (tmp_path / backend / "results.csv").read_bytes(), switched

    python, python_csv, _ = run("python")
    native, native_csv, switched = run("native")
    assert {"road", "ctrl", "plant"} <= switched
    assert len(python.time) == round(NATIVE_STOP / DT) + 1
    for name in python.signals:
        assert np.array_equal(native[name], python[name]), (
            f"{name}: native and Python runs differ by {np.max(np.abs(native[name] - python[name])):.3g}")
    assert native_csv == python_csv


# ---------------------------------------------------------------------------------------------- scenarios
def scenario_files():
    return sorted(SCENARIO_DIR.glob("*.toml"))


def ports_of(fmu_name: str):
    block = load_slave_class(fmu_name).block_class
    return ({p.name for p in block.parameters}, {i.name for i in block.inputs}, {o.name for o in block.outputs})


def test_every_spec_case_has_a_scenario():
    """Issue 5: S1 and S2 x {active with faults, active fault-free, passive} and the 7.3 C cases."""
    names = {p.stem for p in scenario_files()}
    assert {"s1_active_faulty", "s1_active_faultfree", "s1_passive", "s2_active_faulty", "s2_active_faultfree",
            "s2_passive", "s1_loe_0_5", "s2_loe_0_5", "s1_dead_rear"} <= names


@pytest.mark.parametrize("path", scenario_files(), ids=lambda p: p.stem)
def test_scenario_names_match_the_fmus(path):
    """Every component, parameter, start value, connection, figure signal and metric signal of a scenario
    names a real variable of its FMU (checked against the blocks, without building)."""
    data = tomllib.loads(path.read_text())
    experiment = data["experiment"]
    assert (experiment["start"], experiment["stop"], experiment["step"]) == (0.0, 5.0, 0.001)
    components = {}
    for name, table in data["components"].items():
        components[name] = ports_of(table["fmu"])
        parameters, inputs, _ = components[name]
        assert set(table.get("parameters", {})) <= parameters, (name, set(table.get("parameters", {})) - parameters)
        assert set(table.get("start", {})) <= inputs, (name, set(table.get("start", {})) - inputs)

    def output(signal: str) -> None:
        component, _, variable = signal.partition(".")
        assert variable in components[component][2], signal

    for connection in data.get("connections", []):
        output(connection["from"])
        component, _, variable = connection["to"].partition(".")
        assert variable in components[component][1], connection["to"]
        through = connection.get("through")
        if through:
            fault, _, channel = through.partition("[")
            channel = channel.rstrip("]") or "1"
            assert f"u_{channel}" in components[fault][1] and f"y_{channel}" in components[fault][2]
    for signal in data.get("output", {}).get("record", []):
        output(signal)
    for figure in data.get("figures", []):
        for panel in figure["panels"]:
            for signal in panel["signals"]:
                output(signal)
    for metric in data.get("metrics", {}).values():
        for key in ("signal", "reference", "lower", "upper"):
            if isinstance(metric.get(key), str):
                output(metric[key])
