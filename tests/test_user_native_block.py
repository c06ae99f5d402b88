"""A user's own block written as kernels builds as a native FMU from the user's folder, runs in
FMPy, and agrees with its Python FMU; a block without kernels is refused for --backend native."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import zipfile

import fmpy
import numpy as np

BLOCK = '''
from ftc_fmu.core import Experiment, Input, Output, Parameter
from ftc_fmu.core.kernels import KernelBlock


class Lag(KernelBlock):
    description = "First-order lag T y' = k u - y, explicit Euler."
    parameters = (Parameter("k", 2.0, "1", "gain", min=-1e6, max=1e6, tunable=True),
                  Parameter("T", 0.5, "s", "time constant", min=1e-6, max=1e6))
    inputs = (Input("u", 1.0, "", "input"),)
    outputs = (Output("y", "", "output"),)
    kernel_states = ("state",)
    default_experiment = Experiment(0.0, 2.0, 0.01)

    def kernel_init(self, ops):
        self.state = 0.0

    def kernel_outputs(self, ops):
        self.y = self.state

    def kernel_advance(self, ops, t, h):
        self.state = self.state + h * (self.k * self.u - self.state) / self.T
'''
SCRIPT = '''
from ftc_fmu.fmi import slave_class
from lagpackage.lag import Lag

UserLagSlave = slave_class(Lag, "user_lag")
'''
PLAIN = '''
from ftc_fmu.core import Block, Input, Output


class Plain(Block):
    description = "y = u"
    inputs = (Input("u", 0.0, "", "input"),)
    outputs = (Output("y", "", "output", depends_on=("u",)),)

    def update_outputs(self):
        self.y = self.u
'''


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_a_user_kernel_block_becomes_a_native_fmu(tmp_path):
    (tmp_path / "lagpackage").mkdir()
    (tmp_path / "lagpackage" / "__init__.py").write_text("")
    (tmp_path / "lagpackage" / "lag.py").write_text(textwrap.dedent(BLOCK))
    (tmp_path / "user_lag.py").write_text(textwrap.dedent(SCRIPT))
    built = _cli("build", "user_lag.py", "--backend", "both", cwd=tmp_path)
    assert built.returncode == 0, built.stderr
    native, python = tmp_path / "native" / "user_lag.fmu", tmp_path / "user_lag.fmu"
    with zipfile.ZipFile(native) as archive:
        assert "binaries/linux64/user_lag.so" in archive.namelist() and "sources/model.c" in archive.namelist()
        assert b'needsExecutionTool="false"' in archive.read("modelDescription.xml")
    results = [fmpy.simulate_fmu(str(p), output_interval=0.01) for p in (native, python)]
    assert results[0]["y"].tobytes() == results[1]["y"].tobytes()
    assert abs(results[0]["y"][-1] - 2.0 * (1 - (1 - 0.02) ** 200)) < 1e-12  # Euler of T y' = k u - y


def test_a_block_without_kernels_is_refused_for_the_native_backend(tmp_path):
    (tmp_path / "plain.py").write_text(textwrap.dedent(PLAIN + '''
from ftc_fmu.fmi import slave_class
PlainSlave = slave_class(Plain, "plain")
'''))
    refused = _cli("build", "plain.py", "--backend", "native", cwd=tmp_path)
    assert refused.returncode != 0
    assert "kernels" in refused.stderr and "Traceback" not in refused.stderr
    assert _cli("build", "plain.py", cwd=tmp_path).returncode == 0  # auto: a Python FMU
    assert (tmp_path / "plain.fmu").is_file()
