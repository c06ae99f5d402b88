/*
 * ftc_libm.h: the math functions of ftc-fmu's native FMUs and of its Python path.
 *
 * The same C code (ftc_libm.c: musl's libm, MIT, see LICENSE-musl.txt) is compiled into every
 * native FMU and into the CPython extension the Python blocks call (ftc_fmu/core/libm.py), with
 * double arithmetic (SSE2 on x86-64, no x87) and no fused multiply-add, so that a value is the
 * same on Linux, Windows and any other platform, whatever its C library and CPU:
 * glibc's sin/exp/pow pick FMA variants by CPU, MinGW-w64's use the x87 and depend on the
 * host's control word.
 *
 * Accuracy (measured against mpmath, tests/test_portable_math.py; docs/native.md): faithfully
 * rounded (< 1 ulp) for every function but tanh (< 2.5 ulp); sqrt, floor, ceil, rint, fabs,
 * copysign, fmod and scalbn are exact.
 */
#ifndef FTC_LIBM_H
#define FTC_LIBM_H

double ftc_libm_sin(double x);
double ftc_libm_cos(double x);
double ftc_libm_tan(double x);
double ftc_libm_asin(double x);
double ftc_libm_acos(double x);
double ftc_libm_atan(double x);
double ftc_libm_atan2(double y, double x);
double ftc_libm_sinh(double x);
double ftc_libm_cosh(double x);
double ftc_libm_tanh(double x);
double ftc_libm_exp(double x);
double ftc_libm_expm1(double x);
double ftc_libm_log(double x);
double ftc_libm_log1p(double x);
double ftc_libm_pow(double x, double y);

/* Exact operations (the same result in every correct implementation). */
double ftc_libm_sqrt(double x);
double ftc_libm_sqrt_portable(double x);    /* musl's integer sqrt: what ftc_libm_sqrt is without SSE2 */
double ftc_libm_floor(double x);
double ftc_libm_ceil(double x);
double ftc_libm_rint(double x);             /* to nearest, ties to even (the default rounding mode) */
double ftc_libm_fabs(double x);
double ftc_libm_copysign(double x, double y);
double ftc_libm_fmod(double x, double y);
double ftc_libm_scalbn(double x, int n);

#endif
