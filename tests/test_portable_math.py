"""The portable math functions (ftc_fmu/core/portable_math: musl's libm) against mpmath.

* accuracy: the error of every function, in units in the last place (ulp) of the exact value
  (mpmath at 256 bits), over a seeded random set (``FTC_FMU_LIBM_SAMPLES`` per function, default
  10,000; docs/native.md gives the numbers of 200,000) and hard cases (arguments next to
  multiples of pi/2 up to 2^1000, overflow and underflow thresholds, subnormals, arguments next
  to 1 and 0), within the bounds stated in docs/native.md;
* special values and errors are the math module's (C99 Annex F values, Python's exceptions);
* the exact functions (sqrt both ways, floor, ceil, rint, fmod, copysign, fabs) equal the math
  module's on random bit patterns;
* numpy's ziggurat computed with them (``standard_normal``) gives numpy's draws;
* no math function of the platform is left in the library or in a native FMU's binaries
  (``nm``: ELF imports, the MinGW DLL's statically linked symbols);
* without a C compiler the Python path says so once and uses the math module.
"""

from __future__ import annotations

import math
import os
import random
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Callable, Iterator, List, Tuple

import numpy as np
import pytest

mpmath = pytest.importorskip("mpmath")

from ftc_fmu.core import libm  # noqa: E402

pytestmark = pytest.mark.skipif(not libm.PORTABLE, reason="the portable math extension did not build here "
                                                          "(no C compiler): the Python path uses the math module")

SAMPLES = int(os.environ.get("FTC_FMU_LIBM_SAMPLES", "10000"))
#: The largest error allowed (ulp), as docs/native.md states it; the measured maxima are below.
BOUNDS = {"sin": 1.0, "cos": 1.0, "tan": 1.0, "asin": 1.0, "acos": 1.0, "atan": 1.0, "atan2": 1.5,
          "sinh": 2.0, "cosh": 1.0, "tanh": 2.0, "exp": 1.0, "expm1": 1.0, "log": 1.0, "log1p": 1.0, "pow": 1.0}
REFERENCE = {"sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan, "asin": mpmath.asin, "acos": mpmath.acos,
             "atan": mpmath.atan, "atan2": mpmath.atan2, "sinh": mpmath.sinh, "cosh": mpmath.cosh,
             "tanh": mpmath.tanh, "exp": mpmath.exp, "expm1": mpmath.expm1, "log": mpmath.log,
             "log1p": mpmath.log1p, "pow": mpmath.power}
DBL_MAX = sys.float_info.max


def _bits(x: float) -> int:
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def _double(bits: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def ulp_error(value: float, exact) -> float:
    """|value - exact| in ulp of ``exact`` (the spacing of doubles in its binade; subnormal: 2^-1074)."""
    if exact == 0:
        return 0.0 if value == 0.0 else math.inf
    exponent = max(int(mpmath.floor(mpmath.log(abs(exact), 2))), -1022)
    return float(abs(mpmath.mpf(value) - exact) / mpmath.mpf(2) ** (exponent - 52))


def _log_uniform(rng: random.Random, low: int, high: int) -> float:
    return 2.0 ** rng.uniform(low, high)


def _signed(rng: random.Random, x: float) -> float:
    return x if rng.random() < 0.5 else -x


def random_arguments(name: str, rng: random.Random, n: int) -> Iterator[Tuple[float, ...]]:
    """``n`` argument tuples for ``name``: mostly where the models evaluate it, the rest over its domain."""
    for _ in range(n):
        near = rng.random() < 0.6
        if name in ("sin", "cos", "tan"):
            yield (rng.uniform(-10.0, 10.0) if near else _signed(rng, _log_uniform(rng, -40, 1023)),)
        elif name in ("asin", "acos"):
            yield (rng.uniform(-1.0, 1.0) if near else _signed(rng, _log_uniform(rng, -60, 0)),)
        elif name == "atan":
            yield (rng.uniform(-10.0, 10.0) if near else _signed(rng, _log_uniform(rng, -60, 1023)),)
        elif name == "atan2":
            if near:
                yield rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)
            else:
                yield _signed(rng, _log_uniform(rng, -100, 100)), _signed(rng, _log_uniform(rng, -100, 100))
        elif name in ("sinh", "cosh"):
            yield (rng.uniform(-5.0, 5.0) if near else rng.uniform(-709.0, 709.0),)
        elif name == "tanh":
            yield (rng.uniform(-3.0, 3.0) if near else _signed(rng, _log_uniform(rng, -40, 5)),)
        elif name == "exp":
            yield (rng.uniform(-5.0, 5.0) if near else rng.uniform(-745.0, 709.7),)
        elif name == "expm1":
            yield (rng.uniform(-2.0, 2.0) if near else _signed(rng, _log_uniform(rng, -60, 9.4)),)
        elif name == "log":
            yield (rng.uniform(0.5, 2.0) if near else _log_uniform(rng, -1074, 1023.99),)
        elif name == "log1p":
            yield (rng.uniform(-0.9, 2.0) if near else _log_uniform(rng, -60, 1000),)
        elif name == "pow":
            if near:
                yield rng.uniform(0.0, 10.0), rng.choice((rng.uniform(-4.0, 4.0), 0.5, 1.5, 2.0, 2.5, 3.0, -1.0))
            else:
                base = _log_uniform(rng, -60, 60)
                yield base, rng.uniform(-600.0, 600.0) / max(1.0, abs(math.log2(base)))


def hard_arguments(name: str) -> List[Tuple[float, ...]]:
    """Arguments where an implementation is most likely to go wrong."""
    tiny = [5e-324, 2.2250738585072014e-308, 1e-300, 2.0 ** -27, 2.0 ** -54, 1e-8]
    if name in ("sin", "cos", "tan"):
        cases = [k * math.pi / 2.0 for k in range(-20, 21)] + [math.nextafter(k * math.pi / 2.0, math.inf)
                                                                 for k in range(1, 20)]
        cases += [6381956970095103.0 * 2.0 ** 797, 1.5707963267948966 * 2.0 ** 100,
                  1e22, 2.0 ** 1023, DBL_MAX, 0.7853981633974483, 2.356194490192345, 355.0, 103378831.0]
        return [(x,) for x in cases + tiny + [-x for x in tiny]]
    if name in ("asin", "acos"):
        return [(x,) for x in (1.0, -1.0, 0.5, -0.5, 0.9999999999999999, -0.9999999999999999, 0.4999999999999999,
                               0.5000000000000001, 0.975, *tiny)]
    if name == "atan":
        return [(x,) for x in (1.0, -1.0, 0.4375, 0.6875, 1.1875, 2.4375, 1e16, 2.0 ** 66, DBL_MAX, *tiny)]
    if name == "atan2":
        return [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (1e-300, 1e300), (1e300, 1e-300), (1.0, -1e-300),
                (-1e-300, -1.0), (3.0, 4.0), (5e-324, 5e-324), (1.0, 2.0 ** 60), (-1.0, -(2.0 ** 60))]
    if name in ("sinh", "cosh"):
        return [(x,) for x in (709.0, 710.4758600739439, -710.4758600739439, 22.0, 0.5, 1.0, 2.0 ** -26, *tiny)]
    if name == "tanh":
        return [(x,) for x in (0.5493061443340548, 0.5493061443340549, 0.2554128118829953, 20.0, 22.0, 1e-300,
                               0.1, 0.2, 0.25, *tiny)]
    if name == "exp":
        return [(x,) for x in (709.782712893384, -708.3964185322641, -745.1332191019411, -744.44007192138122,
                               1e-300, -1e-300, 0.5 * math.log(2.0), math.log(2.0), 512.0, -512.0, *tiny)]
    if name == "expm1":
        return [(x,) for x in (709.782712893384, -40.0, -38.0, 0.34657359027997264, 1e-300, *tiny)]
    if name == "log":
        return [(x,) for x in (math.nextafter(1.0, 0.0), math.nextafter(1.0, 2.0), 1.0 - 2.0 ** -4,
                               float.fromhex("0x1.109p+0"), 2.0, 0.5, DBL_MAX, 5e-324, 2.2250738585072014e-308, math.e, 10.0)]
    if name == "log1p":
        return [(x,) for x in (-0.9999999999999999, -0.5, 0.41421356237309503, -0.2928932188134524, 2.0 ** 53,
                               DBL_MAX, *tiny)]
    if name == "pow":
        return [(2.0, -1074.0), (2.0, 1023.0), (0.5, 1074.0), (10.0, 308.0), (10.0, -323.0), (-2.0, 3.0),
                (-2.0, -1073.0), (1.0000000000000002, 2.0 ** 52), (0.9999999999999999, -(2.0 ** 53)), (3.0, 0.5),
                (1e-300, 1.0000000000000002), (7.0, 1.0 / 3.0), (1.5, 2.5), (2.0, 0.5)]
    raise KeyError(name)


def _errors(name: str) -> Tuple[float, Tuple[float, ...]]:
    function = getattr(libm.FUNCTIONS, name)
    reference = REFERENCE[name]
    rng = random.Random(f"ftc_libm {name}")
    worst, worst_at = 0.0, ()
    with mpmath.workprec(256):
        for arguments in [*hard_arguments(name), *random_arguments(name, rng, SAMPLES)]:
            exact = reference(*(mpmath.mpf(a) for a in arguments))
            if isinstance(exact, mpmath.mpc) or abs(exact) > DBL_MAX or not mpmath.isfinite(exact):
                continue  # a domain error or an overflow: the math module's exception (test_errors...)
            value = function(*arguments)
            error = ulp_error(value, exact)
            if error > worst:
                worst, worst_at = error, arguments
    return worst, worst_at


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_accuracy_against_mpmath(name):
    worst, arguments = _errors(name)
    assert worst < BOUNDS[name], f"{name}{arguments}: {worst:.3f} ulp (bound {BOUNDS[name]})"


SPECIAL = [math.inf, -math.inf, math.nan, 0.0, -0.0, 1.0, -1.0, 5e-324, -5e-324, DBL_MAX, -DBL_MAX, 1000.0,
           -1000.0, 2.0, 0.5]


def _outcome(function: Callable, *arguments: float):
    try:
        value = function(*arguments)
    except (ValueError, OverflowError) as exc:
        return type(exc).__name__, str(exc)
    return ("nan",) if math.isnan(value) else ("value", _bits(value))


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_special_values_and_errors_are_the_math_modules(name):
    """At the special values (zeros, infinities, NaN, overflow, domain errors) the result or the
    exception, with its message, is the math module's; signed zeros included."""
    ours, theirs = getattr(libm.FUNCTIONS, name), getattr(math, name)
    if name in ("atan2", "pow"):
        cases = [(x, y) for x in SPECIAL for y in SPECIAL] + [(-8.0, 1.0 / 3.0), (0.0, -1.0), (-0.0, -3.0)]
    else:
        cases = [(x,) for x in SPECIAL]
    for arguments in cases:
        mine, math_module = _outcome(ours, *arguments), _outcome(theirs, *arguments)
        special = any(not math.isfinite(a) or a == 0.0 for a in arguments) or mine[0] != "value" or (
            math_module[0] != "value") or not math.isfinite(_double(mine[1])) or _double(mine[1]) in (0.0, 1.0, -1.0)
        if special:  # elsewhere the two libraries may round differently: test_accuracy_against_mpmath
            assert mine == math_module, f"{name}{arguments}"


def test_arguments_python_takes():
    """ints (also beyond a double's range, for log), bools and numpy floats, as in math."""
    f = libm.FUNCTIONS
    assert f.log(10 ** 400) == math.log(10 ** 400)
    assert f.exp(1) == f.exp(1.0) and f.exp(True) == f.exp(1.0)
    assert f.sin(np.float64(0.5)) == f.sin(0.5) and type(f.sin(np.float64(0.5))) is float
    assert f.pow(2, 10) == 1024.0
    with pytest.raises(TypeError):
        f.sin("1")
    with pytest.raises(TypeError):
        f.pow(1.0)


def test_exact_functions_equal_the_math_modules():
    extension = libm.EXTENSION
    rng = random.Random(7)
    patterns = [rng.getrandbits(64) for _ in range(100_000)] + [0, 1, 2 ** 52, 2 ** 63, 0x7FF0000000000000]
    for bits in patterns:
        x = _double(bits)
        y = _double(rng.getrandbits(64))
        if math.isnan(x) or math.isnan(y):
            continue
        if x >= 0.0:
            assert _bits(extension.sqrt(x)) == _bits(extension.sqrt_portable(x)) == _bits(math.sqrt(x)), x
        assert _bits(extension.fabs(x)) == _bits(math.fabs(x))
        assert _bits(extension.copysign(x, y)) == _bits(math.copysign(x, y))
        if math.isfinite(x):
            assert extension.floor(x) == math.floor(x) and extension.ceil(x) == math.ceil(x)
            assert extension.rint(x) == round(x)
            if y != 0.0 and math.isfinite(y):
                assert _bits(extension.fmod(x, y)) == _bits(math.fmod(x, y)), (x, y)


def test_standard_normal_is_numpys_ziggurat():
    """numpy's draws (1,000,000 per seed, about 260 of them in the tail's slow branch) and the
    generator's state after them."""
    for seed in (0, 42, 2 ** 63 - 1):
        ours, numpy = np.random.default_rng(seed), np.random.default_rng(seed)
        draws = np.array([libm.FUNCTIONS.standard_normal(ours) for _ in range(1_000_000)])
        assert draws.tobytes() == numpy.standard_normal(1_000_000).tobytes()
        assert ours.bit_generator.state == numpy.bit_generator.state


MATH_NAMES = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "expm1", "log",
              "log10", "log2", "log1p", "pow", "sqrt", "floor", "ceil", "fabs", "fmod", "copysign", "rint", "round",
              "trunc", "hypot", "cbrt", "exp2", "frexp", "ldexp", "modf", "fma", "nearbyint", "lround", "lrint",
              "atanh", "asinh", "acosh", "erf", "erfc", "tgamma", "lgamma", "fmin", "fmax", "remainder", "scalbn"}


def _nm(tool: str, *arguments: str) -> List[str]:
    completed = subprocess.run([tool, *arguments], capture_output=True, text=True, check=True)
    return completed.stdout.splitlines()


@pytest.mark.skipif(shutil.which("nm") is None or shutil.which("cc") is None, reason="needs nm and cc")
def test_the_library_calls_no_math_function(tmp_path):
    source = libm.SOURCE_DIR / "ftc_libm.c"
    subprocess.run(["cc", "-c", *libm.EXACT_FLAGS, "-I", str(libm.SOURCE_DIR), str(source), "-o",
                    str(tmp_path / "ftc_libm.o")], check=True)
    assert _nm("nm", "--undefined-only", str(tmp_path / "ftc_libm.o")) == []


@pytest.mark.skipif(sys.platform != "linux" or shutil.which("nm") is None, reason="ELF binaries, nm")
def test_native_fmus_use_no_platform_math_function(native_fmu, tmp_path):
    """The linux64 library imports no math function (``nm -D``); the win64 DLL (MinGW-w64 links
    its libm statically) defines none (its symbol table)."""
    path = native_fmu("arm_one_link")  # sin, cos, exp ... and random normals
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        archive.extractall(tmp_path)
    shared = next(tmp_path / n for n in names if n.startswith("binaries/linux64/"))
    imported = {line.split()[-1].split("@")[0] for line in _nm("nm", "-D", "--undefined-only", str(shared))}
    assert not imported & MATH_NAMES, sorted(imported & MATH_NAMES)
    mingw_nm = shutil.which("x86_64-w64-mingw32-nm")
    dll = [tmp_path / n for n in names if n.startswith("binaries/win64/")]
    if mingw_nm and dll:
        defined = {line.split()[-1] for line in _nm(mingw_nm, "--defined-only", str(dll[0])) if len(line.split()) == 3}
        assert not defined & MATH_NAMES, sorted(defined & MATH_NAMES)


def test_without_a_compiler_the_math_module_with_one_warning(tmp_path):
    """No compiler on PATH, an empty cache: one RuntimeWarning, and the math module's functions."""
    code = ("import math, warnings\n"
            "warnings.simplefilter('always')\n"
            "with warnings.catch_warnings(record=True) as caught:\n"
            "    from ftc_fmu.core import libm\n"
            "print(libm.PORTABLE, libm.FUNCTIONS.sin is math.sin, len(caught), caught[0].message if caught else '')\n")
    environment = {**os.environ, "PATH": str(tmp_path), "CC": "", "FTC_FMU_CACHE": str(tmp_path / "cache")}
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=environment,
                               cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    portable, is_math, count, message = completed.stdout.strip().split(" ", 3)
    assert (portable, is_math, count) == ("False", "True", "1")
    assert "no C compiler" in message and "math module" in message
    chosen = subprocess.run([sys.executable, "-W", "error", "-c",
                             "from ftc_fmu.core import libm; import math; print(libm.FUNCTIONS.exp is math.exp)"],
                            capture_output=True, text=True, env={**os.environ, libm.ENVIRONMENT: "math"})
    assert chosen.stdout.strip() == "True", chosen.stderr
