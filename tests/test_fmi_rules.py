"""The FMI rules of issue 25 on every FMU we ship, through the C API, by ``tests/native/fmi_rules.c``
(a C host written against FMI, not against our runtime; each rule in its own child process).

For every native FMU (FMI 2.0 and 3.0 co-simulation, FMI 2.0 and 3.0 Model Exchange of the plants)
and every Python FMU, each illegal call returns Error (3), logs a message that begins with the FMI
function's name, and leaves the FMU usable per FMI: fmiReset and a new run give the same values,
bit for bit, as a fresh instance. Every function given a NULL instance returns Error (the void
ones do nothing): no child crashes or hangs. The rules that concern a variable (an unknown value
reference, a NULL array, setting an output, a local, a calculated parameter, a fixed parameter after
initialization, a tunable parameter or an input that stays settable, the getters in the states FMI
allows them in and not in the others) run with every type the FMU declares (TYPED_RULES), on a
variable of that type with the causality and variability the rule needs; COVERED_BY_OURS records
which types some FMU of ours has such a variable of.

The control: the same program on Modelica's Reference FMUs (``tests/reference_fmus``, compiled
from their sources). They keep most rules; the ones they break are listed in REFERENCE_BREAKS
(and in the README), which this test checks too: the harness finds real breaks, and ours have none.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import pytest

from ftc_fmu.backends.build import ensure_built
from ftc_fmu.backends.native.build import RUNTIME_DIR
from ftc_fmu.fmu.registry import available_scripts, has_kernels, is_plant

from .fmi_fuzz_run import write_spec
from .fmi_helpers import extracted
from .native_fmu import REFERENCE, build_reference_fmu

NATIVE = Path(__file__).resolve().parent / "native"
KERNEL_FMUS = [name for name in available_scripts() if has_kernels(name)]
PLANTS = [name for name in available_scripts() if is_plant(name)]
PYTHON_FMUS = list(available_scripts())

#: The FMI function each rule's illegal call is, by FMI version.
FUNCTIONS = {
    "step": ("fmi2DoStep", "fmi3DoStep"),
    "set_fixed_parameter_after_initialization": ("fmi2SetReal", "fmi3SetFloat64"),
    "set_tunable_parameter_after_initialization": ("fmi2SetReal", "fmi3SetFloat64"),
    "set_parameter_in_continuous_time_mode": ("fmi2SetReal", "fmi3SetFloat64"),
    "set_output": ("fmi2SetReal", "fmi3SetFloat64"),
    "set_unknown_value_reference": ("fmi2SetReal", "fmi3SetFloat64"),
    "get_unknown_value_reference": ("fmi2GetReal", "fmi3GetFloat64"),
    "get_null_array": ("fmi2GetReal", "fmi3GetFloat64"),
    "enter_initialization_twice": ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    "set_state_null": ("fmi2SetFMUstate", "fmi3SetFMUState"),
    "set_state_of_another_fmu": ("fmi2SetFMUstate", "fmi3SetFMUState"),
    "deserialize_flipped_bit": ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    "deserialize_truncated": ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    "set_states_before_initialization": ("fmi2SetContinuousStates", "fmi3SetContinuousStates"),
    "set_states_wrong_count": ("fmi2SetContinuousStates", "fmi3SetContinuousStates"),
    "derivatives_null_array": ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"),
    "completed_integrator_step_in_event_mode": ("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep"),
    "continuous_time_mode_before_initialization": ("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode"),
    "new_discrete_states_in_continuous_time_mode": ("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"),
}
#: Rules whose call is legal: it must succeed (a tunable parameter stays settable).
ALLOWED_CALLS = {"set_tunable_parameter_after_initialization"}

#: The typed rules (``tests/native/fmi_rules.c``, one child for all): each rule that concerns a variable, checked
#: with every type, as "<rule>.<type>" (FMI 2.0: Real, Integer, Boolean, String; FMI 3.0: Float64, Int32, Boolean,
#: String), on the first variable of that type with what the rule needs; by rule: (co-simulation, Model Exchange,
#: also with the Real type (False: a rule above checks Real), the variable it needs: "any", "settable" (an input
#: or a parameter), "output", "local", "calculatedParameter", "fixed", "tunable", "input", or None).
TYPED_RULES = {
    "get_unknown_value_reference": (True, True, False, None),
    "set_unknown_value_reference": (True, True, False, None),
    "get_null_array": (True, True, False, "any"),
    "set_null_array": (True, True, True, "settable"),
    "set_output": (True, True, False, "output"),
    "set_local": (True, True, True, "local"),
    "set_calculated_parameter": (True, True, True, "calculatedParameter"),
    "set_fixed_parameter_after_initialization": (True, True, False, "fixed"),
    "set_tunable_parameter_after_initialization": (True, True, False, "tunable"),
    "set_input_after_initialization": (True, True, True, "input"),
    "set_discrete_input_in_continuous_time_mode": (False, True, False, "input"),
    "get_before_initialization": (True, True, True, "any"),
    "get_in_initialization_mode": (True, True, True, "any"),
    "get_after_initialization": (True, True, True, "any"),
    "get_in_event_mode": (False, True, True, "any"),
    "get_after_terminate": (True, True, True, "any"),
    "get_after_error": (True, True, True, "any"),
}
TYPE_NAMES = {2: ("Real", "Integer", "Boolean", "String"), 3: ("Float64", "Int32", "Boolean", "String")}
#: FMI 3.0's other types: our FMUs declare no variable of them; the rules that need no variable (an unknown
#: value reference) check their getters and setters too.
OTHER_FMI3_TYPES = ("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "Binary")
#: Typed rules whose call is legal (FMI 2.0 and 3.0): it must succeed. FMI 3.0 allows the getters in the
#: instantiated state too, FMI 2.0 does not (the Reference FMUs' masks: MASK_fmi2GetReal, MASK_fmi3GetFloat64).
ALLOWED_TYPED = {"set_tunable_parameter_after_initialization", "set_input_after_initialization",
                 "get_in_initialization_mode", "get_after_initialization", "get_in_event_mode", "get_after_terminate",
                 "get_after_error"}
ALLOWED_TYPED_FMI3 = ALLOWED_TYPED | {"get_before_initialization"}
#: Typed rules whose call is made in a state its function is allowed in (Model Exchange: event mode, or
#: continuous-time mode for the floating-point types' unknown value reference): the refusal must say what is wrong
#: with the arguments (the value reference, the array), not with the state.
REFUSED_FOR_THE_ARGUMENTS = {"get_unknown_value_reference", "set_unknown_value_reference", "get_null_array",
                            "set_null_array", "set_output", "set_local", "set_calculated_parameter",
                            "set_fixed_parameter_after_initialization"}

_SPEC_CAUSALITY = {"o": "output", "i": "input", "p": "parameter", "l": "local", "c": "calculatedParameter",
                   "x": "independent"}


def typed_rules_expected(spec: Path, version: int, interface: str) -> List[str]:
    """The typed rules the host checks on an FMU, from its SPEC (the modelDescription's variables): each rule
    with each type that has a variable the rule needs."""
    kinds: Dict[str, set] = {letter: set() for letter in "RIBS"}
    fixed, tunable = set(), set()
    for line in spec.read_text().splitlines():
        words = line.split()
        if words[0] in ("fixed", "tunable"):
            (fixed if words[0] == "fixed" else tunable).add(words[1])
        elif words[0] in kinds:
            kinds[words[0]].add((words[1], _SPEC_CAUSALITY[words[2]]))
    expected = []
    for rule, (cs, me, real, needs) in TYPED_RULES.items():
        if not (cs if interface == "cs" else me):
            continue
        for letter, type_name in zip("RIBS", TYPE_NAMES[version]):
            have = {causality for _, causality in kinds[letter]}
            parameters = {vr for vr, causality in kinds[letter] if causality == "parameter"}
            present = {None: True, "any": bool(have - {"independent"}),
                       "settable": bool(have & {"input", "parameter"}), "fixed": bool(parameters & fixed),
                       "tunable": bool(parameters & tunable)}.get(needs, needs in have)
            if (letter != "R" or real) and present:
                expected.append(f"{rule}.{type_name}")
        if version == 3 and needs is None:
            expected += [f"{rule}.{type_name}" for type_name in OTHER_FMI3_TYPES]
    return expected
#: The rules every co-simulation / Model Exchange FMU is checked against (more when it has a
#: fixed parameter, a tunable one, an output).
CS_RULES = {"step_before_initialization", "step_in_initialization_mode", "step_after_terminate", "step_negative",
            "step_zero", "step_nan", "step_inf", "step_wrong_communication_point", "step_after_error",
            "get_unknown_value_reference", "set_unknown_value_reference", "enter_initialization_twice",
            "set_state_null", "set_state_of_another_fmu", "deserialize_flipped_bit", "deserialize_truncated"}
ME_RULES = {"get_unknown_value_reference", "set_unknown_value_reference", "enter_initialization_twice",
            "set_state_null", "set_state_of_another_fmu", "deserialize_flipped_bit", "deserialize_truncated",
            "set_states_before_initialization", "set_states_wrong_count", "derivatives_null_array",
            "completed_integrator_step_in_event_mode", "continuous_time_mode_before_initialization",
            "new_discrete_states_in_continuous_time_mode"}

pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the rules host uses dlopen, fork and binaries/linux64"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed"),
]


@pytest.fixture(scope="module")
def rules_hosts(tmp_path_factory) -> Dict[int, Path]:
    folder = tmp_path_factory.mktemp("rules")
    hosts = {}
    for version in (2, 3):
        hosts[version] = folder / f"fmi_rules{version}"
        subprocess.run(["gcc", "-O1", "-g", "-Wall", "-Werror", f"-DRULES_FMI={version}",
                        f"-I{RUNTIME_DIR / f'fmi{version}'}", str(NATIVE / "fmi_rules.c"), "-o", str(hosts[version]),
                        "-ldl", "-lm"], check=True, capture_output=True, text=True)
    return hosts


class Unpacked:
    """An FMU file extracted: its binary, token, resources and the rules' SPEC."""

    def __init__(self, path: Path, version: int, interface: str) -> None:
        self.folder = Path(extracted(path))
        root = ElementTree.parse(self.folder / "modelDescription.xml").getroot()
        kind = root.find("CoSimulation" if interface == "cs" else "ModelExchange")
        platform = "linux64" if version == 2 else "x86_64-linux"
        self.binary = self.folder / "binaries" / platform / f"{kind.get('modelIdentifier')}.so"
        self.token, self.spec = write_spec(self.folder / "modelDescription.xml",
                                           self.folder / f"rules_{interface}.spec")
        resources = self.folder / "resources"
        self.resources = resources.as_uri() if version == 2 else f"{resources}/"


def run_rules(host: Path, fmu: Unpacked, interface: str, other: Optional[Unpacked] = None,
              hang_seconds: int = 30) -> Dict[str, Dict[str, str]]:
    """Every rule's result, by rule id: {"status": ..., "reuse": ..., "log": ...} or {"crash": ...}
    or {"hang": ...} (a rule's child still running after ``hang_seconds``)."""
    arguments = [str(host), str(fmu.binary), fmu.token, interface, str(fmu.spec)]
    env = {**os.environ, "FMI_RULES_RESOURCES": fmu.resources, "FMI_RULES_TIMEOUT": str(hang_seconds)}
    if other is not None:
        arguments += [str(other.binary), other.token]
        env["FMI_RULES_OTHER_RESOURCES"] = other.resources
    done = subprocess.run(arguments, capture_output=True, text=True, timeout=900, env=env, cwd=fmu.folder)
    assert done.returncode == 0, done.stderr
    results: Dict[str, Dict[str, str]] = {}
    for line in done.stdout.splitlines():
        if not line.startswith("RULE "):
            continue
        _, rule, rest = line.split(" ", 2)
        fields: Dict[str, str] = {}
        head, _, log = rest.partition(" log=")
        for item in head.split():
            key, _, value = item.partition("=")
            fields[key] = value
        fields["log"] = log
        results[rule] = fields
    return results


def _function(rule: str, version: int) -> str:
    if "." in rule:  # a typed rule: fmi2Get<Type>, fmi3Set<Type>, ...
        base, type_name = rule.split(".")
        return f"fmi{version}{'Get' if base.startswith('get_') else 'Set'}{type_name}"
    key = "step" if rule.startswith("step_") else rule
    return FUNCTIONS[key][version - 2]


def _allowed(rule: str, version: int) -> bool:
    if "." in rule:
        return rule.split(".")[0] in (ALLOWED_TYPED_FMI3 if version == 3 else ALLOWED_TYPED)
    return rule in ALLOWED_CALLS


def broken_rules(results: Dict[str, Dict[str, str]], version: int, wording: bool = True) -> List[str]:
    """The rules an FMU breaks, each as 'rule: what happened' (``wording``: also a refusal whose
    message does not begin with the function's name, which ours do and FMI does not demand)."""
    broken = []
    for rule, fields in sorted(results.items()):
        if "crash" in fields or "hang" in fields or "exit" in fields:
            broken.append(f"{rule}: {'crash' if 'crash' in fields else 'hang' if 'hang' in fields else 'exit'}")
            continue
        status = fields["status"]
        if rule.startswith("null_instance_"):
            if status not in ("3", "absent"):
                broken.append(f"{rule}: status {status}")
            continue
        if _allowed(rule, version):
            if status != "0":
                broken.append(f"{rule}: status {status}")
            elif fields.get("reuse") != "same":
                broken.append(f"{rule}: after fmiReset a run differs from a fresh instance's ({fields.get('reuse')})")
            continue
        if status in ("-2", "-3"):
            broken.append(f"{rule}: could not be set up ({fields['log']})")
        elif status != "3":
            broken.append(f"{rule}: status {status}")
        elif wording and not fields["log"].startswith(f"{_function(rule, version)}:"):
            broken.append(f"{rule}: the message does not name {_function(rule, version)}: {fields['log']!r}")
        elif (wording and rule.split(".")[0] in REFUSED_FOR_THE_ARGUMENTS and "." in rule
              and "not allowed in state" in fields["log"]):
            # a typed rule's call is made in a state its function is allowed in: the arguments are what is wrong
            broken.append(f"{rule}: refused for the state, not for its arguments: {fields['log']!r}")
        if status == "3" and fields.get("reuse") != "same":
            broken.append(f"{rule}: after fmiReset a run differs from a fresh instance's ({fields.get('reuse')})")
    return broken


def _check_ours(results: Dict[str, Dict[str, str]], version: int, interface: str, fmu: "Unpacked") -> None:
    expected = CS_RULES if interface == "cs" else ME_RULES
    expected = expected | set(typed_rules_expected(fmu.spec, version, interface))
    assert expected <= set(results), sorted(expected - set(results))
    assert sum(rule.startswith("null_instance_") for rule in results) == 20
    assert broken_rules(results, version) == []


def _other(names: List[str], name: str) -> str:
    return names[0] if names[0] != name else names[1]


# ------------------------------------------------------------------------------ our FMUs
@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_fmi2_cs_keeps_every_rule(rules_hosts, name):
    path, other = ensure_built([name, _other(KERNEL_FMUS, name)], backend="native")
    fmu = Unpacked(path, 2, "cs")
    results = run_rules(rules_hosts[2], fmu, "cs", Unpacked(other, 2, "cs"))
    _check_ours(results, 2, "cs", fmu)


@pytest.mark.parametrize("name", KERNEL_FMUS)
def test_native_fmi3_cs_keeps_every_rule(rules_hosts, name):
    path, other = ensure_built([name, _other(KERNEL_FMUS, name)], backend="native", fmi_version=3)
    fmu = Unpacked(path, 3, "cs")
    results = run_rules(rules_hosts[3], fmu, "cs", Unpacked(other, 3, "cs"))
    _check_ours(results, 3, "cs", fmu)


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("name", PLANTS)
def test_native_model_exchange_keeps_every_rule(rules_hosts, name, version):
    path, other = ensure_built([name, _other(PLANTS, name)], backend="native", fmi_version=version, interface="me")
    fmu = Unpacked(path, version, "me")
    results = run_rules(rules_hosts[version], fmu, "me", Unpacked(other, version, "me"))
    _check_ours(results, version, "me", fmu)


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_python_fmu_keeps_every_rule(rules_hosts, name):
    path, other = ensure_built([name, _other(PYTHON_FMUS, name)], backend="python")
    fmu = Unpacked(path, 2, "cs")
    results = run_rules(rules_hosts[2], fmu, "cs", Unpacked(other, 2, "cs"))
    _check_ours(results, 2, "cs", fmu)


@pytest.mark.parametrize("name", ["mass_spring_damper", "actuator_fault_1"])
def test_native_and_python_fmus_refuse_with_the_same_messages(rules_hosts, name):
    """Both backends of one block: the same statuses and refusals, word for word (the function, the state,
    the hint), except where the message names what only one backend has. actuator_fault_1 has variables of
    every type (Integer output and parameters, Boolean input, output and parameters, String parameters)."""
    native = ensure_built([name], backend="native")[0]
    python = ensure_built([name], backend="python")[0]
    other_native = ensure_built(["pid_controller"], backend="native")[0]
    other_python = ensure_built(["pid_controller"], backend="python")[0]
    a = run_rules(rules_hosts[2], Unpacked(native, 2, "cs"), "cs", Unpacked(other_native, 2, "cs"))
    b = run_rules(rules_hosts[2], Unpacked(python, 2, "cs"), "cs", Unpacked(other_python, 2, "cs"))
    assert set(a) == set(b)
    assert {rule: a[rule]["status"] for rule in a} == {rule: b[rule]["status"] for rule in a}
    same = [rule for rule in a if a[rule]["log"] == b[rule]["log"]]
    differ = sorted(set(a) - set(same))
    # the messages about state bytes say what the payload is (a struct, or codec bytes): only the
    # truncated state's byte counts differ
    assert differ == ["deserialize_truncated"], {rule: (a[rule]["log"], b[rule]["log"]) for rule in differ}


#: What the typed rules check on our FMUs, by rule: the types some FMU has a variable of for it (FMI 2.0's names;
#: FMI 3.0's Float64 and Int32 count as Real and Integer). None of our FMUs has a local or calculated parameter
#: other than Real states and derivatives (Model Exchange), a tunable parameter other than Real, a String
#: input or output, or a discrete input in Model Exchange: the control (Feedthrough) checks those.
EVERY_TYPE = {"Real", "Integer", "Boolean", "String"}
COVERED_BY_OURS = {
    "get_unknown_value_reference": (EVERY_TYPE - {"Real"}) | set(OTHER_FMI3_TYPES),
    "set_unknown_value_reference": (EVERY_TYPE - {"Real"}) | set(OTHER_FMI3_TYPES),
    "get_null_array": EVERY_TYPE - {"Real"},
    "set_null_array": EVERY_TYPE,
    "set_output": {"Integer", "Boolean"},
    "set_local": {"Real"},
    "set_fixed_parameter_after_initialization": EVERY_TYPE - {"Real"},
    "set_input_after_initialization": {"Real", "Boolean"},
    "get_before_initialization": EVERY_TYPE,
    "get_in_initialization_mode": EVERY_TYPE,
    "get_after_initialization": EVERY_TYPE,
    "get_in_event_mode": EVERY_TYPE,
    "get_after_terminate": EVERY_TYPE,
    "get_after_error": EVERY_TYPE,
}


def _typed_coverage(paths: List[Tuple[Path, int, str]], folder: Path) -> Dict[str, set]:
    covered: Dict[str, set] = {}
    for k, (path, version, interface) in enumerate(paths):
        with zipfile.ZipFile(path) as archive:
            (folder / f"{k}.xml").write_bytes(archive.read("modelDescription.xml"))
        _, spec = write_spec(folder / f"{k}.xml", folder / f"{k}.spec")
        for rule in typed_rules_expected(spec, version, interface):
            base, type_name = rule.split(".")
            covered.setdefault(base, set()).add({"Float64": "Real", "Int32": "Integer"}.get(type_name, type_name))
    return covered


def test_every_type_is_checked_on_some_fmu(tmp_path):
    """Each typed rule runs with each type on at least one of our FMUs wherever one has such a variable (each
    FMU's test asserts its own typed rules ran): the union over all FMUs and interfaces, from their
    modelDescription.xml, is COVERED_BY_OURS."""
    paths = [(path, 2, "cs") for path in ensure_built(KERNEL_FMUS, backend="native")]
    paths += [(path, 3, "cs") for path in ensure_built(KERNEL_FMUS, backend="native", fmi_version=3)]
    paths += [(path, version, "me") for version in (2, 3)
              for path in ensure_built(PLANTS, backend="native", fmi_version=version, interface="me")]
    paths += [(path, 2, "cs") for path in ensure_built(PYTHON_FMUS, backend="python")]
    assert _typed_coverage(paths, tmp_path) == COVERED_BY_OURS


# ------------------------------------------------------------------------------ the control
REFERENCE_MODELS = ("BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol")


@pytest.fixture(scope="module")
def reference_fmus(tmp_path_factory) -> Dict[Tuple[str, int], Path]:
    folder = tmp_path_factory.mktemp("reference")
    return {(model, version): build_reference_fmu(model, version, folder / f"fmi{version}")
            for model in REFERENCE_MODELS for version in (2, 3)}


def reference_breaks(rules_hosts, reference_fmus, version: int, interface: str) -> Dict[str, List[str]]:
    """The rules each Reference FMU breaks (a refusal's wording aside), by model."""
    found = {}
    for model in REFERENCE_MODELS:
        if interface == "me" and model == "Stair":
            continue  # co-simulation only
        other = "Dahlquist" if model != "Dahlquist" else "VanDerPol"
        fmu = Unpacked(reference_fmus[(model, version)], version, interface)
        results = run_rules(rules_hosts[version], fmu, interface,
                            Unpacked(reference_fmus[(other, version)], version, interface), hang_seconds=5)
        # the typed rules its variables allow all ran (Feedthrough: also String inputs and outputs, and
        # discrete inputs in continuous-time mode, which none of ours has)
        assert set(typed_rules_expected(fmu.spec, version, interface)) <= set(results), model
        found[model] = sorted({line.split(":")[0] for line in broken_rules(results, version, wording=False)})
    return found


#: What the Reference FMUs (the vendored version, 1258711a) break, measured by this harness:
#: expected, not fixed there (README, "Using our FMUs in other tools"). Ours break none of these.
_CS = ["deserialize_flipped_bit", "set_state_of_another_fmu", "step_inf", "step_nan"]
_ME = ["deserialize_flipped_bit", "set_state_of_another_fmu"]
#: Feedthrough's Boolean variables (the typed rules): its FMI 2.0 binary writes through a NULL value array of
#: fmi2GetBoolean and reads through one of fmi2SetBoolean (a segmentation fault: no NULL check in
#: GET_BOOLEAN_VARIABLES, SET_BOOLEAN_VARIABLES), and both versions accept setting the Boolean output.
_BOOLEAN2 = ["get_null_array.Boolean", "set_null_array.Boolean", "set_output.Boolean"]
_BOOLEAN3 = ["set_output.Boolean"]
REFERENCE_EXPECTED: Dict[Tuple[int, str], Dict[str, List[str]]] = {
    (2, "cs"): {"BouncingBall": sorted(_CS + ["set_fixed_parameter_after_initialization", "set_state_null"]),
                "Dahlquist": sorted(_CS + ["set_fixed_parameter_after_initialization", "set_output", "set_state_null"]),
                "Feedthrough": sorted(_CS + _BOOLEAN2 + ["set_fixed_parameter_after_initialization", "set_state_null"]),
                "Stair": sorted(_CS + ["set_state_null"]),
                "VanDerPol": sorted(_CS + ["set_fixed_parameter_after_initialization", "set_output", "set_state_null"])},
    (3, "cs"): {"BouncingBall": sorted(_CS + ["set_fixed_parameter_after_initialization"]),
                "Dahlquist": sorted(_CS + ["set_fixed_parameter_after_initialization", "set_output"]),
                "Feedthrough": sorted(_CS + _BOOLEAN3 + ["set_fixed_parameter_after_initialization"]),
                "Stair": _CS,
                "VanDerPol": sorted(_CS + ["set_fixed_parameter_after_initialization", "set_output"])},
    (2, "me"): {"BouncingBall": sorted(_ME + ["set_output", "set_state_null"]),
                "Dahlquist": sorted(_ME + ["set_output", "set_state_null"]),
                "Feedthrough": sorted(_ME + _BOOLEAN2 + ["set_state_null"]),
                "VanDerPol": sorted(_ME + ["set_output", "set_state_null"])},
    (3, "me"): {"BouncingBall": sorted(_ME + ["new_discrete_states_in_continuous_time_mode", "set_output"]),
                "Dahlquist": sorted(_ME + ["new_discrete_states_in_continuous_time_mode", "set_output"]),
                "Feedthrough": sorted(_ME + _BOOLEAN3 + ["new_discrete_states_in_continuous_time_mode"]),
                "VanDerPol": sorted(_ME + ["new_discrete_states_in_continuous_time_mode", "set_output"])},
}


@pytest.mark.parametrize("version,interface", [(2, "cs"), (3, "cs"), (2, "me"), (3, "me")])
def test_reference_fmus_as_the_control_break_the_recorded_rules(rules_hosts, reference_fmus, version, interface):
    found = reference_breaks(rules_hosts, reference_fmus, version, interface)
    assert found == REFERENCE_EXPECTED[(version, interface)]
