"""The native C random-number runtime (ftc_fmu/backends/native/runtime/ftc_rng.c) against numpy.

The C file is compiled with gcc into shared libraries in a temporary folder (once per module),
loaded with ctypes and compared with ``numpy.random.default_rng`` bit for bit: every float64
is compared through its uint64 bit pattern, every state field as an integer.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

RUNTIME = Path(__file__).resolve().parents[1] / "ftc_fmu" / "backends" / "native" / "runtime"
SOURCE = RUNTIME / "ftc_rng.c"
#: The math functions ftc_rng.c's ziggurat calls (exp, log1p: ftc_libm.c, musl's, compiled on its own).
PORTABLE_MATH = Path(__file__).resolve().parents[1] / "ftc_fmu" / "core" / "portable_math"
CC = shutil.which("gcc")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off"]

pytestmark = pytest.mark.skipif(CC is None, reason="gcc is needed to compile the C runtime")

SEEDS = [0, 1, 42, 2015, 2016, 2**31 - 1, 2**32, 2**63 - 1, 2**64 - 1]
SEQUENCES = [[0, 1], [7, 3], [2**31 - 1, 4], [], [5], [1, 2, 3, 4, 5, 6],
             [2**32 + 5, 0, 2**64 - 1, 3]]
LONG_SEEDS = [42, 2**63 - 1]
LONG_N = 10**6

# Test-only exports: buffer-filling loops (so that 10**6 draws take milliseconds), the
# compiled ziggurat tables, and which 128-bit path was compiled. It includes the C file
# itself, so the library is exactly ftc_rng.c plus these functions.
SHIM = r"""
#include "ftc_rng.c"

size_t ftc_test_sizeof(void) { return sizeof(ftc_rng); }
int ftc_test_uses_limbs(void) {
#ifdef FTC_RNG_LIMBS
    return 1;
#else
    return 0;
#endif
}
void ftc_test_fill_uint64(ftc_rng *rng, uint64_t *out, size_t n) {
    size_t i; for (i = 0; i < n; i++) out[i] = ftc_rng_next_uint64(rng);
}
void ftc_test_fill_random(ftc_rng *rng, double *out, size_t n) {
    size_t i; for (i = 0; i < n; i++) out[i] = ftc_rng_random(rng);
}
void ftc_test_fill_normal(ftc_rng *rng, double *out, size_t n) {
    size_t i; for (i = 0; i < n; i++) out[i] = ftc_rng_standard_normal(rng);
}
/* Generator.random(dtype=np.float32) = numpy's next_float */
void ftc_test_fill_float32(ftc_rng *rng, float *out, size_t n) {
    size_t i; for (i = 0; i < n; i++) out[i] = (ftc_rng_next_uint32(rng) >> 8) * (1.0f / 16777216.0f);
}
const uint64_t *ftc_test_ki(void) { return ftc_ki_double; }
const double *ftc_test_wi(void) { return ftc_wi_double; }
const double *ftc_test_fi(void) { return ftc_fi_double; }
"""


class Rng(ctypes.Structure):
    _fields_ = [("state_hi", ctypes.c_uint64), ("state_lo", ctypes.c_uint64),
                ("inc_hi", ctypes.c_uint64), ("inc_lo", ctypes.c_uint64),
                ("has_uint32", ctypes.c_uint32), ("uinteger", ctypes.c_uint32)]


def _compile(out_dir: Path, name: str, extra: list[str]) -> ctypes.CDLL:
    shim = out_dir / "ftc_rng_test_shim.c"
    shim.write_text(SHIM)
    lib_path = out_dir / f"{name}.so"
    libm_object = out_dir / f"{name}_libm.o"
    libm = [CC, "-std=c99", "-O2", "-ffp-contract=off", "-fno-builtin", *extra, "-fPIC", "-c",
            str(PORTABLE_MATH / "ftc_libm.c"), "-o", str(libm_object)]
    cmd = [CC, *FLAGS, *extra, "-fPIC", "-shared", f"-I{RUNTIME}", f"-I{PORTABLE_MATH}", str(shim), str(libm_object),
           "-o", str(lib_path)]
    for command in (libm, cmd):
        done = subprocess.run(command, capture_output=True, text=True)
        assert done.returncode == 0, f"{' '.join(command)}\n{done.stdout}{done.stderr}"
    lib = ctypes.CDLL(str(lib_path))
    p = ctypes.POINTER(Rng)
    size_t = ctypes.c_size_t
    u64p = ctypes.POINTER(ctypes.c_uint64)
    dblp = ctypes.POINTER(ctypes.c_double)
    signatures = {
        "ftc_rng_seed": (None, [p, ctypes.c_uint64]),
        "ftc_rng_seed_sequence": (None, [p, u64p, size_t]),
        "ftc_rng_set_state": (None, [p, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_uint64,
                                     ctypes.c_uint64, ctypes.c_uint32, ctypes.c_uint32]),
        "ftc_rng_next_uint64": (ctypes.c_uint64, [p]),
        "ftc_rng_next_uint32": (ctypes.c_uint32, [p]),
        "ftc_rng_random": (ctypes.c_double, [p]),
        "ftc_rng_standard_normal": (ctypes.c_double, [p]),
        "ftc_test_sizeof": (size_t, []),
        "ftc_test_uses_limbs": (ctypes.c_int, []),
        "ftc_test_fill_uint64": (None, [p, u64p, size_t]),
        "ftc_test_fill_random": (None, [p, dblp, size_t]),
        "ftc_test_fill_normal": (None, [p, dblp, size_t]),
        "ftc_test_fill_float32": (None, [p, ctypes.POINTER(ctypes.c_float), size_t]),
        "ftc_test_ki": (u64p, []),
        "ftc_test_wi": (dblp, []),
        "ftc_test_fi": (dblp, []),
    }
    for fname, (restype, argtypes) in signatures.items():
        f = getattr(lib, fname)
        f.restype = restype
        f.argtypes = argtypes
    return lib


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    """{"int128": library with unsigned __int128, "limbs": library built with -DFTC_RNG_NO_INT128}."""
    out = tmp_path_factory.mktemp("ftc_rng")
    return {"int128": _compile(out, "ftc_rng_int128", []),
            "limbs": _compile(out, "ftc_rng_limbs", ["-DFTC_RNG_NO_INT128"])}


@pytest.fixture(scope="module")
def lib(libs):
    return libs["int128"]


def seeded(lib, seed) -> Rng:
    """The C equivalent of default_rng(seed): seed an int or a list of ints."""
    rng = Rng()
    if isinstance(seed, list):
        words = (ctypes.c_uint64 * max(len(seed), 1))(*seed)
        lib.ftc_rng_seed_sequence(ctypes.byref(rng), words, len(seed))
    else:
        lib.ftc_rng_seed(ctypes.byref(rng), seed)
    return rng


def fill(lib, rng: Rng, kind: str, n: int) -> np.ndarray:
    dtype = {"uint64": np.uint64, "random": np.float64, "normal": np.float64, "float32": np.float32}[kind]
    out = np.empty(n, dtype=dtype)
    ctype = {np.uint64: ctypes.c_uint64, np.float64: ctypes.c_double, np.float32: ctypes.c_float}[dtype]
    getattr(lib, f"ftc_test_fill_{kind}")(ctypes.byref(rng), out.ctypes.data_as(ctypes.POINTER(ctype)), n)
    return out


def bits(a) -> np.ndarray:
    """The bit patterns of float64 (or float32) values, for exact comparison."""
    a = np.asarray(a)
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


def numpy_state(gen: np.random.Generator) -> tuple:
    s = gen.bit_generator.state
    return (s["state"]["state"], s["state"]["inc"], s["has_uint32"], s["uinteger"])


def c_state(rng: Rng) -> tuple:
    return (rng.state_hi << 64 | rng.state_lo, rng.inc_hi << 64 | rng.inc_lo, rng.has_uint32, rng.uinteger)


def assert_same_bits(c, ref):
    c, ref = bits(c), bits(ref)
    assert c.shape == ref.shape
    differ = np.flatnonzero(c != ref)
    assert differ.size == 0, f"{differ.size} of {c.size} draws differ, first at index {differ[:5]}"


ALL_SEEDS = SEEDS + SEQUENCES
IDS = [repr(s) for s in ALL_SEEDS]


def test_struct_layout(libs):
    for variant in libs.values():
        assert variant.ftc_test_sizeof() == ctypes.sizeof(Rng) == 40


def test_both_128_bit_paths_are_built(libs):
    assert libs["int128"].ftc_test_uses_limbs() == 0
    assert libs["limbs"].ftc_test_uses_limbs() == 1


@pytest.mark.parametrize("seed", ALL_SEEDS, ids=IDS)
def test_seeding_gives_numpys_pcg64_state(libs, seed):
    expected = numpy_state(np.random.default_rng(seed))
    for variant in libs.values():
        assert c_state(seeded(variant, seed)) == expected


@pytest.mark.parametrize("seed", SEEDS, ids=[repr(s) for s in SEEDS])
def test_int_seed_is_one_element_sequence(lib, seed):
    assert c_state(seeded(lib, seed)) == c_state(seeded(lib, [seed]))


def test_sequence_words_are_concatenated_like_numpy(lib):
    # numpy turns each integer into its 32-bit words and concatenates them: [2**32 + 5, 0]
    # is the word list [5, 1, 0], the same as the sequence [5, 1, 0].
    assert numpy_state(np.random.default_rng([2**32 + 5, 0])) == numpy_state(np.random.default_rng([5, 1, 0]))
    assert c_state(seeded(lib, [2**32 + 5, 0])) == c_state(seeded(lib, [5, 1, 0]))
    assert c_state(seeded(lib, [2**32 + 5, 0])) != c_state(seeded(lib, [5, 0, 1]))


@pytest.mark.parametrize("seed", ALL_SEEDS, ids=IDS)
def test_short_streams(lib, seed):
    n = 2000
    assert np.array_equal(fill(lib, seeded(lib, seed), "uint64", n),
                          np.random.default_rng(seed).bit_generator.random_raw(n))
    assert_same_bits(fill(lib, seeded(lib, seed), "random", n), np.random.default_rng(seed).random(n))
    assert_same_bits(fill(lib, seeded(lib, seed), "normal", n), np.random.default_rng(seed).standard_normal(n))
    assert_same_bits(fill(lib, seeded(lib, seed), "float32", n),
                     np.random.default_rng(seed).random(n, dtype=np.float32))


def test_scalar_calls_equal_fill(lib):
    # the ctypes entry points themselves, one value at a time
    rng = seeded(lib, 7)
    gen = np.random.default_rng(7)
    for _ in range(200):
        assert bits(lib.ftc_rng_random(ctypes.byref(rng))) == bits(gen.random())
        assert bits(lib.ftc_rng_standard_normal(ctypes.byref(rng))) == bits(gen.standard_normal())
        assert lib.ftc_rng_next_uint64(ctypes.byref(rng)) == int(gen.bit_generator.random_raw())


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_million_uniforms(lib, seed):
    rng = seeded(lib, seed)
    gen = np.random.default_rng(seed)
    assert_same_bits(fill(lib, rng, "random", LONG_N), gen.random(LONG_N))
    assert c_state(rng) == numpy_state(gen)


@pytest.mark.parametrize("seed", LONG_SEEDS)
def test_million_normals(lib, seed):
    rng = seeded(lib, seed)
    gen = np.random.default_rng(seed)
    got = fill(lib, rng, "normal", LONG_N)
    assert_same_bits(got, gen.standard_normal(LONG_N))
    # the same number of 64-bit outputs was used, slow branches included
    assert c_state(rng) == numpy_state(gen)
    # the tail branch (|x| beyond ziggurat_nor_r, about 260 times per 10**6) was exercised
    r = 3.6541528853610087963519472518
    assert np.count_nonzero(np.abs(got) > r) > 50


def test_interleaved_calls(libs):
    pattern = "rnnrrnrnnn"  # r: random(), n: standard_normal()
    n = 100_000
    gen = np.random.default_rng(2016)
    expected = np.array([gen.random() if pattern[i % len(pattern)] == "r" else gen.standard_normal()
                         for i in range(n)])
    for variant in libs.values():
        rng = seeded(variant, 2016)
        draw = {"r": variant.ftc_rng_random, "n": variant.ftc_rng_standard_normal}
        got = np.array([draw[pattern[i % len(pattern)]](ctypes.byref(rng)) for i in range(n)])
        assert_same_bits(got, expected)
        assert c_state(rng) == numpy_state(gen)


def test_interleaved_with_32_bit_draws(lib):
    # numpy's 32-bit buffer (has_uint32/uinteger) survives 64-bit draws in between
    pattern = "frfnffrn"  # f: random(dtype=float32)
    n = 20_000
    gen = np.random.default_rng([7, 3])
    rng = seeded(lib, [7, 3])
    for i in range(n):
        kind = pattern[i % len(pattern)]
        if kind == "f":
            got = np.float32(fill(lib, rng, "float32", 1)[0])
            ref = np.float32(gen.random(dtype=np.float32))  # a scalar comes back as a Python float
        elif kind == "r":
            got, ref = lib.ftc_rng_random(ctypes.byref(rng)), gen.random()
        else:
            got, ref = lib.ftc_rng_standard_normal(ctypes.byref(rng)), gen.standard_normal()
        assert bits(got) == bits(ref), f"draw {i} ({kind})"
    assert c_state(rng) == numpy_state(gen)


def test_memcpy_and_bytes_round_trip_continue_identically(lib):
    rng = seeded(lib, 2**31 - 1)
    fill(lib, rng, "normal", 1001)
    fill(lib, rng, "float32", 3)  # leaves a buffered 32-bit half
    assert rng.has_uint32 == 1

    copy = Rng()
    ctypes.memmove(ctypes.byref(copy), ctypes.byref(rng), ctypes.sizeof(Rng))  # FMU get/set state
    restored = Rng.from_buffer_copy(bytes(rng))                                  # serialized state
    before = bytes(rng)

    gen = np.random.default_rng(2**31 - 1)
    gen.standard_normal(1001)
    gen.random(3, dtype=np.float32)
    assert c_state(rng) == numpy_state(gen)

    streams = []
    for r in (rng, copy, restored):
        streams.append((fill(lib, r, "float32", 5), fill(lib, r, "normal", 5000), fill(lib, r, "random", 5000)))
    ref = (gen.random(5, dtype=np.float32), gen.standard_normal(5000), gen.random(5000))
    for s in streams:
        for got, exp in zip(s, ref):
            assert_same_bits(got, exp)
    assert bytes(copy) == bytes(restored) == bytes(rng) != before


def test_set_state_from_numpy(lib):
    gen = np.random.default_rng([2**31 - 1, 4])
    gen.standard_normal(17)
    gen.random(1, dtype=np.float32)
    state, inc, has_uint32, uinteger = numpy_state(gen)
    rng = Rng()
    mask = 2**64 - 1
    lib.ftc_rng_set_state(ctypes.byref(rng), state >> 64, state & mask, inc >> 64, inc & mask,
                          has_uint32, uinteger)
    assert_same_bits(fill(lib, rng, "float32", 3), gen.random(3, dtype=np.float32))
    assert_same_bits(fill(lib, rng, "normal", 3000), gen.standard_normal(3000))


def test_no_int128_fallback_matches(libs):
    wide, limbs = libs["int128"], libs["limbs"]
    for seed in (0, 42, 2**63 - 1, [2**31 - 1, 4]):
        for kind in ("uint64", "random", "normal"):
            a = fill(wide, seeded(wide, seed), kind, 200_000)
            b = fill(limbs, seeded(limbs, seed), kind, 200_000)
            assert_same_bits(a, b)
    rng = seeded(limbs, 2015)
    gen = np.random.default_rng(2015)
    assert_same_bits(fill(limbs, rng, "normal", LONG_N), gen.standard_normal(LONG_N))
    assert c_state(rng) == numpy_state(gen)


@pytest.mark.parametrize("extra", [[], ["-DFTC_RNG_NO_INT128"]], ids=["int128", "limbs"])
def test_compiles_without_warnings(tmp_path, extra):
    strict = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off",
              "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wcast-qual",
              "-Wconversion", "-Wsign-conversion", "-Wdouble-promotion", "-Wundef"]
    cmd = [CC, *strict, *extra, f"-I{PORTABLE_MATH}", "-c", str(SOURCE), "-o", str(tmp_path / "ftc_rng.o")]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0 and not done.stderr, f"{' '.join(cmd)}\n{done.stderr}"


@pytest.mark.skipif(shutil.which("g++") is None, reason="g++ not found")
def test_header_is_valid_cpp(tmp_path):
    src = tmp_path / "use.cpp"
    src.write_text('#include "ftc_rng.h"\nint main() { ftc_rng r; ftc_rng_seed(&r, 1); return 0; }\n')
    cmd = [shutil.which("g++"), "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only",
           f"-I{RUNTIME}", str(src)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def ziggurat_tables():
    """numpy's 256-layer normal ziggurat recomputed in float64 (Marsaglia & Tsang's construction).

    numpy's tables were computed at higher precision by a script of their own: this float64
    version agrees to ~4e-14 (relative), enough to catch any misplaced or mistyped entry.
    """
    r = 3.6541528853610087963519472518
    f = lambda x: math.exp(-0.5 * x * x)  # noqa: E731
    v = r * f(r) + math.sqrt(math.pi / 2) * math.erfc(r / math.sqrt(2))  # area of each layer
    x = [0.0] * 256
    x[255] = r
    for i in range(254, 0, -1):
        x[i] = math.sqrt(-2.0 * math.log(f(x[i + 1]) + v / x[i + 1]))
    scale = 2.0**52
    ki = [round(r * f(r) / v * scale)] + [round(x[i - 1] / x[i] * scale) for i in range(1, 256)]
    wi = [v / f(r) / scale] + [x[i] / scale for i in range(1, 256)]
    fi = [1.0] + [f(x[i]) for i in range(1, 256)]
    return ki, wi, fi


def test_ziggurat_tables(lib):
    ki = np.ctypeslib.as_array(lib.ftc_test_ki(), shape=(256,)).astype(np.int64)
    wi = np.ctypeslib.as_array(lib.ftc_test_wi(), shape=(256,)).copy()
    fi = np.ctypeslib.as_array(lib.ftc_test_fi(), shape=(256,)).copy()
    ki_ref, wi_ref, fi_ref = (np.array(t) for t in ziggurat_tables())
    assert ki[1] == 0 and fi[0] == 1.0
    assert np.all(ki < 2**52) and np.all(np.diff(wi[1:]) > 0) and np.all(np.diff(fi) < 0)
    assert np.max(np.abs(ki - ki_ref)) <= 2**52 * 1e-12
    assert np.max(np.abs(wi / wi_ref - 1)) < 1e-12
    assert np.max(np.abs(fi / fi_ref - 1)) < 1e-12
