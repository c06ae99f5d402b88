"""Run the call-sequence fuzzer ``tests/native/fmi_fuzz.c`` on a native FMU built from its sources
under ``-fsanitize=address,undefined -fno-sanitize-recover=all`` (LeakSanitizer included).

Used by ``tests/test_fmi_fuzz.py`` (bounded, every native FMU and interface) and
``benchmarks/fmi_fuzz.py`` (long runs).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Tuple

from ftc_fmu.backends.native.build import (RUNTIME_DIR, native_me_model_description_bytes,
                                           native_model_description3_bytes, native_model_description_bytes,
                                           runtime_sources, write_sources)
from ftc_fmu.fmu.registry import load_slave_class

NATIVE = Path(__file__).resolve().parent / "native"
SANITIZE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1")
#: What a sanitizer run must print nothing of (and the exit code must be 0).
SANITIZER_MARKS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:", "SUMMARY:")
_CAUSALITY = {"parameter": "p", "input": "i", "output": "o", "calculatedParameter": "c", "local": "l",
              "independent": "x"}
_TYPES = {"Real": "R", "Float64": "R", "Integer": "I", "Int32": "I", "Boolean": "B", "String": "S"}


@dataclass
class FuzzResult:
    """One fuzzer run: its exit code, output, and the counts it printed."""
    returncode: int
    stdout: str
    stderr: str
    calls: int

    @property
    def clean(self) -> bool:
        """Exit code 0 and no sanitizer report."""
        return self.returncode == 0 and not any(mark in self.stderr for mark in SANITIZER_MARKS)


def _environment() -> Dict[str, str]:
    env = dict(os.environ)
    env["ASAN_OPTIONS"] = "detect_leaks=1:abort_on_error=0:exitcode=23:allocator_may_return_null=1"
    env["UBSAN_OPTIONS"] = "print_stacktrace=1:halt_on_error=1:exitcode=24"
    env.pop("LD_PRELOAD", None)
    return env


def build_fuzzer(fmi_version: int, out: Path) -> Path:
    """Compile the fuzzer for FMI ``fmi_version`` (2 or 3) with the sanitizers into ``out``."""
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", *SANITIZE, "-Wall", f"-DFUZZ_FMI={fmi_version}", f"-I{RUNTIME_DIR / f'fmi{fmi_version}'}",
                    str(NATIVE / "fmi_fuzz.c"), "-o", str(out), "-ldl", "-lm"], check=True, capture_output=True,
                   text=True)
    return out


def build_sanitized(name: str, fmi_version: int, interface: str, folder: Path) -> Tuple[Path, Path]:
    """Write FMU ``name``'s sources into ``folder/sources`` and compile them with the sanitizers
    into a shared library; returns (library, modelDescription.xml)."""
    folder = folder.resolve()
    slave_class = load_slave_class(name)
    if interface == "me":
        text = native_me_model_description_bytes(name, fmi_version, slave_class)[0]
    elif fmi_version == 2:
        text = native_model_description_bytes(name, slave_class)[0]
    else:
        text = native_model_description3_bytes(name, slave_class)[0]
    folder.mkdir(parents=True, exist_ok=True)
    description = folder / "modelDescription.xml"
    description.write_bytes(text)
    sources = write_sources(name, folder / "sources", text, fmi_version, slave_class, interface)
    library = folder / f"{name}.so"
    files = [str(sources / f) for f in ("model.c", *runtime_sources(fmi_version, interface))]
    subprocess.run(["gcc", *SANITIZE, "-std=c99", "-shared", "-fPIC", f"-I{sources}", *files, "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    return library, description


def write_spec(description: Path, out: Path) -> Tuple[str, Path]:
    """The SPEC file of a modelDescription.xml for the fuzzer and ``tests/native/fmi_rules.c``
    (variables, their causality and start; fixed and tunable parameters; nx, nz); returns
    (GUID or token, path)."""
    root = ElementTree.parse(description).getroot()
    token = root.get("guid") or root.get("instantiationToken")
    lines: List[str] = []
    for element in root.iter():
        if element.get("valueReference") is None or element.get("name") is None:
            continue
        if element.tag == "ScalarVariable":
            typed = element[0]
            kind, start = typed.tag, typed.get("start")
        else:
            kind, start = element.tag, element.get("start")
            if kind == "String":
                child = element.find("Start")
                start = child.get("value") if child is not None else None
        if kind not in _TYPES:
            continue
        causality = _CAUSALITY.get(element.get("causality", "local"), "l")
        lines.append(f"{_TYPES[kind]} {element.get('valueReference')} {causality} {start if start is not None else '-'}")
        if causality == "p" and element.get("variability") in ("fixed", "tunable"):
            lines.append(f"{element.get('variability')} {element.get('valueReference')}")
    states = root.findall("./ModelStructure/Derivatives/Unknown") or root.findall("./ModelStructure/ContinuousStateDerivative")
    lines.append(f"nx {len(states)}")
    lines.append(f"nz {int(root.get('numberOfEventIndicators', '0'))}")
    out.write_text("\n".join(lines) + "\n")
    return token, out


def run_fuzzer(fuzzer: Path, library: Path, description: Path, interface: str, seed: int, calls: int,
               timeout: float) -> FuzzResult:
    """Run ``fuzzer`` on ``library`` for ``calls`` calls from ``seed`` (a hang past ``timeout`` s
    is a failure: returncode -9)."""
    token, spec = write_spec(description, library.with_suffix(".spec"))
    try:
        done = subprocess.run([str(fuzzer), str(library), token, interface, str(seed), str(calls), str(spec)],
                              capture_output=True, text=True, timeout=timeout, env=_environment())
    except subprocess.TimeoutExpired as exc:
        return FuzzResult(-9, str(exc.stdout or ""), f"HANG: no end within {timeout} s", 0)
    counted = 0
    for line in done.stdout.splitlines():
        if line.startswith("calls "):
            counted = int(line.split()[1])
    return FuzzResult(done.returncode, done.stdout, done.stderr, counted)


def have_sanitizers() -> bool:
    """gcc can build and run an ASan + UBSan program here."""
    return shutil.which("gcc") is not None
