"""Write ``ftc_fmu/core/portable_math/ftc_libm.c`` from musl's math sources (one C file).

The native FMUs and the Python path (:mod:`ftc_fmu.core.libm`) compute their transcendental
functions with this file, so that a result does not depend on the platform's C library. It is
musl's code (MIT; most functions from FreeBSD msun / Sun's fdlibm, exp/log/pow from Arm's
optimized-routines), changed only mechanically, by this script:

* every file's ``#include`` lines replaced by one prelude (the helpers of musl's ``libm.h``,
  with ``asuint64``/``asdouble`` as inline functions of a union);
* ``#if`` branches resolved for a target without fused multiply-add (``__FP_FAST_FMA`` 0),
  without the ``TOINT_INTRINSICS`` and with ``FLT_EVAL_METHOD`` 0 (the prelude refuses a
  compiler with another ``FLT_EVAL_METHOD``: x87 arithmetic would round differently);
* ``double_t`` is ``double``; ``hidden`` data and helpers are ``static``;
* the public functions are named ``ftc_libm_<name>`` (``ftc_libm_sin`` ...), calls between them too, so
  that nothing resolves to the platform's libm (``nm -D --undefined-only`` of an FMU shows no
  math function); ``isnan`` is the prelude's ``ftc_isnan`` (a bit test);
* file-scope names two files share (``toint``, ``T``, ``top12``, ...) get the file's name as a
  prefix, and each file's macros are ``#undef``-ed at its end.

Run ``python tools/amalgamate_musl_libm.py /path/to/musl`` (a checkout of
git://git.musl-libc.org/musl) to regenerate; the musl commit is written into the file's header.
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Dict, List, Set

OUTPUT = Path(__file__).resolve().parents[1] / "ftc_fmu" / "core" / "portable_math" / "ftc_libm.c"

#: musl's src/math files, in the order written (a function before its callers).
FILES = (
    "__math_invalid", "__math_divzero", "__math_xflow", "__math_oflow", "__math_uflow",
    "fabs", "copysign", "floor", "ceil", "rint", "fmod", "scalbn", "sqrt_data", "sqrt",
    "exp_data", "exp", "log_data", "log", "pow_data", "pow", "expm1", "log1p", "__expo2",
    "sinh", "cosh", "tanh", "__rem_pio2_large", "__rem_pio2", "__sin", "__cos", "__tan",
    "sin", "cos", "tan", "atan", "atan2", "asin", "acos",
)
#: Data headers whose struct declarations the data files need.
HEADERS = ("sqrt_data", "exp_data", "log_data", "pow_data")
#: The functions this library provides (each as ftc_<name>).
PUBLIC = ("fabs", "copysign", "floor", "ceil", "rint", "fmod", "scalbn", "sqrt", "exp", "log", "pow",
          "expm1", "log1p", "sinh", "cosh", "tanh", "sin", "cos", "tan", "atan", "atan2", "asin", "acos")
#: unifdef's definitions: no FMA, no integer-conversion intrinsics, no excess precision.
UNIFDEF = ("-U__FP_FAST_FMA", "-DTOINT_INTRINSICS=0", "-DEXP_USE_TOINT_NARROW=0", "-DFLT_EVAL_METHOD=0",
           "-DWANT_ROUNDING=1", "-DWANT_SNAN=0")

PRELUDE = r"""
#include <float.h>
#include <stdint.h>

#include "ftc_libm.h"

#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "ftc_libm.c needs double arithmetic without excess precision (FLT_EVAL_METHOD 0: SSE2 on x86, e.g. -msse2 -mfpmath=sse)"
#endif

/* No fused multiply-add: every operation rounds as written (gcc: -ffp-contract=off). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

/* ---- what musl's src/internal/libm.h gives its math files ---- */
#define WANT_ROUNDING 1
#define FTC_INFINITY (1e300 * 1e300)
#define issignaling_inline(x) 0

#ifdef __GNUC__
#define predict_true(x) __builtin_expect(!!(x), 1)
#define predict_false(x) __builtin_expect(x, 0)
#else
#define predict_true(x) (x)
#define predict_false(x) (x)
#endif

static inline double eval_as_double(double x) { double y = x; return y; }
/* fp_barrier returns its input but keeps the compiler from moving or folding the operation
 * (it stands for musl's way of raising the floating-point exceptions C requires). */
static inline double fp_barrier(double x) { volatile double y = x; return y; }
static inline void fp_force_eval(double x) { volatile double y; y = x; (void)y; }
#define FORCE_EVAL(x) fp_force_eval((double)(x))

typedef union { double f; uint64_t i; } ftc_bits;
static inline uint64_t asuint64(double f) { ftc_bits u; u.f = f; return u.i; }
static inline double asdouble(uint64_t i) { ftc_bits u; u.i = i; return u.f; }
static inline int ftc_isnan(double x) { return (asuint64(x) & 0x7fffffffffffffffULL) > 0x7ff0000000000000ULL; }

#define EXTRACT_WORDS(hi,lo,d) do { uint64_t __u = asuint64(d); (hi) = __u >> 32; (lo) = (uint32_t)__u; } while (0)
#define GET_HIGH_WORD(hi,d) do { (hi) = asuint64(d) >> 32; } while (0)
#define GET_LOW_WORD(lo,d) do { (lo) = (uint32_t)asuint64(d); } while (0)
#define INSERT_WORDS(d,hi,lo) do { (d) = asdouble(((uint64_t)(hi)<<32) | (uint32_t)(lo)); } while (0)
#define SET_HIGH_WORD(d,hi) INSERT_WORDS(d, hi, (uint32_t)asuint64(d))
#define SET_LOW_WORD(d,lo) INSERT_WORDS(d, asuint64(d)>>32, lo)

static double ftc__math_invalid(double);
static double ftc__math_divzero(uint32_t);
static double ftc__math_xflow(uint32_t, double);
static double ftc__math_oflow(uint32_t);
static double ftc__math_uflow(uint32_t);
static int ftc__rem_pio2_large(double *, double *, int, int, int);
static int ftc__rem_pio2(double, double *);
static double ftc__sin(double, double, int);
static double ftc__cos(double, double);
static double ftc__tan(double, double, int);
static double ftc__expo2(double, double);
"""

EPILOGUE = r"""
/* ---- ftc_libm_sqrt: a correctly rounded square root ----
 * IEEE 754 defines sqrt as correctly rounded, so every right implementation gives the same bits:
 * SSE2's sqrtsd where the target has it (x86-64: always), musl's integer code above elsewhere.
 * (Not the platform's sqrt: MinGW-w64's is the x87 fsqrt, which rounds twice at the x87's
 * default 64-bit precision.) */
#if defined(__SSE2__) || defined(_M_X64) || defined(_M_AMD64)
#include <emmintrin.h>
double ftc_libm_sqrt(double x) { return _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x))); }
#else
double ftc_libm_sqrt(double x) { return ftc_libm_sqrt_portable(x); }
#endif
"""

_TOKEN = re.compile(r"/\*.*?\*/|//[^\n]*|\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])*'|[A-Za-z_][A-Za-z_0-9]*|\s+|.", re.S)


def tokens(text: str) -> List[str]:
    return _TOKEN.findall(text)


def is_code_identifier(token: str) -> bool:
    return bool(re.fullmatch(r"[A-Za-z_][A-Za-z_0-9]*", token))


def file_scope_statics(text: str) -> Set[str]:
    """Names a musl file declares ``static`` at file scope (data, helper functions) and its macros."""
    names: Set[str] = set(re.findall(r"^#define\s+([A-Za-z_][A-Za-z_0-9]*)", text, re.M))
    depth = 0
    toks = [t for t in tokens(text) if not t.isspace() and not t.startswith(("/*", "//"))]
    i = 0
    while i < len(toks):
        t = toks[i]
        if t == "{":
            depth += 1
        elif t == "}":
            depth -= 1
        elif t == "static" and depth == 0:
            # static [const] [inline] type name [= ... | [ ... ] | ( ...)] {, name ...} ;
            j = i + 1
            while toks[j] in ("const", "inline", "double", "int", "int32_t", "uint32_t", "uint64_t",
                              "uint16_t", "float", "unsigned", "*"):
                j += 1
            level = 0
            expect_name = True
            while j < len(toks):
                tok = toks[j]
                if expect_name and is_code_identifier(tok):
                    names.add(tok)
                    expect_name = False
                elif tok in "([{":
                    level += 1
                    if tok == "(" and level == 1:  # a function: its name is known, skip to its end
                        break
                elif tok in ")]}":
                    level -= 1
                elif tok == "," and level == 0:
                    expect_name = True
                elif tok == ";" and level == 0:
                    break
                j += 1
            i = j
            continue
        i += 1
    return names


def unifdef(text: str) -> str:
    completed = subprocess.run(["unifdef", *UNIFDEF], input=text, capture_output=True, text=True)
    if completed.returncode not in (0, 1):  # 1: the text changed
        raise SystemExit(f"unifdef failed: {completed.stderr}")
    return completed.stdout


def rewrite(text: str, renames: Dict[str, str]) -> str:
    out = []
    for token in tokens(text):
        out.append(renames.get(token, token) if is_code_identifier(token) else token)
    return "".join(out)


def header_struct(text: str) -> str:
    """A data header's #defines and struct declaration, without its extern object."""
    body = re.sub(r"^#(ifndef|define) _[A-Z_]+_H\s*$|^#endif\s*$|^#include.*$", "", text, flags=re.M)
    body = re.sub(r"extern hidden const (struct \w+ \{.*?\}) (\w+);", r"\1;", body, flags=re.S)
    body = re.sub(r"extern hidden const uint16_t (\w+)\[128\];", "", body)
    return body.strip() + "\n"


def main(musl: Path) -> None:
    commit = subprocess.run(["git", "-C", str(musl), "rev-parse", "HEAD"], capture_output=True, text=True,
                            check=True).stdout.strip()

    def source(relative: str) -> str:
        return subprocess.run(["git", "-C", str(musl), "show", f"HEAD:{relative}"], capture_output=True,
                              text=True, check=True).stdout

    texts = {name: re.sub(r"\bdouble_t\b", "double", unifdef(source(f"src/math/{name}.c"))) for name in FILES}
    statics = {name: file_scope_statics(text) for name, text in texts.items()}
    shared = {n for n, c in Counter(n for names in statics.values() for n in names).items() if c > 1}
    public = {name: f"ftc_libm_{name}" for name in PUBLIC}
    public["sqrt"] = "ftc_libm_sqrt_portable"  # ftc_libm_sqrt is SSE2's sqrtsd where there is one (EPILOGUE)
    parts = [f"""/*
 * ftc_libm.c: the math functions of ftc-fmu's native FMUs and of its Python path
 * (ftc_fmu/core/libm.py), so that their results do not depend on the platform's C library.
 *
 * GENERATED by tools/amalgamate_musl_libm.py from musl {commit}
 * (its src/math/ files), changed only mechanically (see that script). musl is MIT licensed
 * (LICENSE-musl.txt); each section keeps its file's own copyright notice.
 */"""]
    parts.append(PRELUDE)
    for header in HEADERS:
        parts.append(f"/* ---- musl src/math/{header}.h ---- */\n" + header_struct(unifdef(source(f"src/math/{header}.h"))))
    for name, text in texts.items():
        text = re.sub(r"^#include.*\n", "", text, flags=re.M)
        text = re.sub(r"\bhidden\b\s*", "static ", text)
        text = re.sub(r"^(const (struct \w+|uint16_t) )", r"static \1", text, flags=re.M)
        text = re.sub(r"^(double|int) (__\w+\()", r"static \1 \2", text, flags=re.M)
        renames: Dict[str, str] = {"isnan": "ftc_isnan", "INFINITY": "FTC_INFINITY", **public}
        for internal in set(re.findall(r"\b__\w+", text)):
            if internal not in ("__GNUC__", "__FP_FAST_FMA"):
                renames[internal] = "ftc" + internal  # musl's internal names: ftc__sin, ftc__exp_data ...
        prefix = name.strip("_").replace("_data", "")
        for static in statics[name] & shared:
            if not re.search(rf"^#define\s+{static}\b", text, re.M):
                renames[static] = f"{prefix}_{static}"
        text = rewrite(text, renames)
        macros = re.findall(r"^#define\s+([A-Za-z_][A-Za-z_0-9]*)", text, re.M)
        undefs = "".join(f"#undef {m}\n" for m in dict.fromkeys(macros))
        parts.append(f"/* ---- musl src/math/{name}.c ---- */\n{text.strip()}\n{undefs}")
    parts.append(EPILOGUE)
    OUTPUT.write_text("\n\n".join(p.strip("\n") for p in parts) + "\n")
    print(f"wrote {OUTPUT} from musl {commit}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: python tools/amalgamate_musl_libm.py /path/to/musl-checkout")
    main(Path(sys.argv[1]))
