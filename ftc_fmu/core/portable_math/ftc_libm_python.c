/*
 * ftc_libm_python.c: ftc_libm.c's functions for Python (the extension module ftc_fmu_libm).
 *
 * Each function takes and returns what the math module's function of the same name does, and
 * computes a finite result with ftc_libm.c, the code the native FMUs compile: so a Python block
 * and its native FMU agree bit for bit, on any platform. Where the result is not finite (or an
 * argument is not a number C can take) the call is handed to the math module's function, so
 * that the errors stay Python's: math.exp(1000.0) raises OverflowError, math.log(0.0)
 * ValueError, math.log(10**400) works on the int. (Special values are IEEE's in both.)
 *
 * Compiled and loaded by ftc_fmu/core/libm.py with the native FMUs' flags (-ffp-contract=off,
 * -fno-builtin). METH_O / METH_FASTCALL: a call costs what the math module's does.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "ftc_libm.h"
#include "ftc_normal.h"

/* The math module's functions, by name: the fallback of every function here. */
static PyObject *math_module = NULL;

static int is_finite(double x) { return x - x == 0.0; }

static PyObject *fallback1(const char *name, PyObject *arg)
{
    PyObject *function = PyObject_GetAttrString(math_module, name);
    PyObject *result;
    if (function == NULL) return NULL;
    result = PyObject_CallOneArg(function, arg);
    Py_DECREF(function);
    return result;
}

static PyObject *fallback2(const char *name, PyObject *const *args, Py_ssize_t nargs)
{
    PyObject *function = PyObject_GetAttrString(math_module, name);
    PyObject *result;
    if (function == NULL) return NULL;
    result = PyObject_Vectorcall(function, args, (size_t)nargs, NULL);
    Py_DECREF(function);
    return result;
}

static PyObject *unary(PyObject *arg, double (*function)(double), const char *name)
{
    double x, r;
    if (PyFloat_CheckExact(arg)) {
        x = PyFloat_AS_DOUBLE(arg);
    } else {
        x = PyFloat_AsDouble(arg);
        if (x == -1.0 && PyErr_Occurred()) {  /* an int too large for a double, not a number ... */
            PyErr_Clear();
            return fallback1(name, arg);
        }
    }
    r = function(x);
    if (is_finite(r)) return PyFloat_FromDouble(r);
    return fallback1(name, arg);
}

static PyObject *binary(PyObject *const *args, Py_ssize_t nargs, double (*function)(double, double),
                        const char *name)
{
    double x, y, r;
    if (nargs != 2) return fallback2(name, args, nargs);  /* the math module's message */
    x = PyFloat_AsDouble(args[0]);
    if (x == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return fallback2(name, args, nargs); }
    y = PyFloat_AsDouble(args[1]);
    if (y == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return fallback2(name, args, nargs); }
    r = function(x, y);
    if (is_finite(r)) return PyFloat_FromDouble(r);
    return fallback2(name, args, nargs);
}

/* The exact functions (for the tests): the C result as it is, special values included. */
static PyObject *exact_unary(PyObject *arg, double (*function)(double))
{
    double x = PyFloat_AsDouble(arg);
    if (x == -1.0 && PyErr_Occurred()) return NULL;
    return PyFloat_FromDouble(function(x));
}

static PyObject *exact_binary(PyObject *const *args, Py_ssize_t nargs, double (*function)(double, double))
{
    double x, y;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "expected two arguments");
        return NULL;
    }
    x = PyFloat_AsDouble(args[0]);
    if (x == -1.0 && PyErr_Occurred()) return NULL;
    y = PyFloat_AsDouble(args[1]);
    if (y == -1.0 && PyErr_Occurred()) return NULL;
    return PyFloat_FromDouble(function(x, y));
}

#define UNARY(name) \
    static PyObject *py_##name(PyObject *module, PyObject *arg) { (void)module; return unary(arg, ftc_libm_##name, #name); }
#define BINARY(name) \
    static PyObject *py_##name(PyObject *module, PyObject *const *args, Py_ssize_t nargs) \
    { (void)module; return binary(args, nargs, ftc_libm_##name, #name); }

UNARY(sin) UNARY(cos) UNARY(tan) UNARY(asin) UNARY(acos) UNARY(atan)
UNARY(sinh) UNARY(cosh) UNARY(tanh) UNARY(exp) UNARY(expm1) UNARY(log) UNARY(log1p)
BINARY(atan2) BINARY(pow)

#define EXACT_UNARY(name) \
    static PyObject *py_##name(PyObject *module, PyObject *arg) { (void)module; return exact_unary(arg, ftc_libm_##name); }
#define EXACT_BINARY(name) \
    static PyObject *py_##name(PyObject *module, PyObject *const *args, Py_ssize_t nargs) \
    { (void)module; return exact_binary(args, nargs, ftc_libm_##name); }

EXACT_UNARY(sqrt) EXACT_UNARY(sqrt_portable) EXACT_UNARY(fabs) EXACT_UNARY(floor) EXACT_UNARY(ceil)
EXACT_UNARY(rint) EXACT_BINARY(fmod) EXACT_BINARY(copysign)

/* numpy's bitgen_t (numpy/random/bitgen.h), what a BitGenerator's capsule "BitGenerator" holds. */
typedef struct {
    void *state;
    uint64_t (*next_uint64)(void *state);
    uint32_t (*next_uint32)(void *state);
    double (*next_double)(void *state);
    uint64_t (*next_raw)(void *state);
} numpy_bitgen;

static PyObject *bit_generator_name = NULL, *capsule_name = NULL;

/* standard_normal(generator): generator.standard_normal() of a numpy Generator, computed with
 * ftc_normal.h from its bit generator's words (numpy's own calls its platform's exp, log1p). */
static PyObject *py_standard_normal(PyObject *module, PyObject *generator)
{
    PyObject *bit_generator, *capsule;
    numpy_bitgen *bitgen;
    double x;
    (void)module;
    bit_generator = PyObject_GetAttr(generator, bit_generator_name);
    if (bit_generator == NULL) return NULL;
    capsule = PyObject_GetAttr(bit_generator, capsule_name);
    Py_DECREF(bit_generator);
    if (capsule == NULL) return NULL;
    bitgen = (numpy_bitgen *)PyCapsule_GetPointer(capsule, "BitGenerator");
    if (bitgen == NULL) {
        Py_DECREF(capsule);
        return NULL;
    }
    x = ftc_normal_from_uint64(bitgen->next_uint64, bitgen->state);
    Py_DECREF(capsule);
    return PyFloat_FromDouble(x);
}

#define O(name, doc) {#name, (PyCFunction)py_##name, METH_O, doc}
#define F(name, doc) {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}

static PyMethodDef methods[] = {
    O(sin, "sin(x): the sine of x (radians)."),
    O(cos, "cos(x): the cosine of x (radians)."),
    O(tan, "tan(x): the tangent of x (radians)."),
    O(asin, "asin(x): the arc sine of x (radians)."),
    O(acos, "acos(x): the arc cosine of x (radians)."),
    O(atan, "atan(x): the arc tangent of x (radians)."),
    F(atan2, "atan2(y, x): the arc tangent of y/x in the quadrant of (x, y) (radians)."),
    O(sinh, "sinh(x): the hyperbolic sine of x."),
    O(cosh, "cosh(x): the hyperbolic cosine of x."),
    O(tanh, "tanh(x): the hyperbolic tangent of x."),
    O(exp, "exp(x): e to the power x."),
    O(expm1, "expm1(x): exp(x) - 1, accurate near 0."),
    O(log, "log(x): the natural logarithm of x (one argument)."),
    O(log1p, "log1p(x): log(1 + x), accurate near 0."),
    F(pow, "pow(x, y): x to the power y."),
    O(sqrt, "sqrt(x): the square root (correctly rounded; SSE2's where there is one)."),
    O(sqrt_portable, "sqrt_portable(x): musl's integer square root (what sqrt is without SSE2)."),
    O(fabs, "fabs(x): |x| as a float."),
    O(floor, "floor(x): the C function (a float, not an int as math.floor gives)."),
    O(ceil, "ceil(x): the C function (a float)."),
    O(rint, "rint(x): x rounded to the nearest integer, ties to even (a float)."),
    F(fmod, "fmod(x, y): the C remainder of x / y (exact)."),
    F(copysign, "copysign(x, y): |x| with the sign of y."),
    O(standard_normal, "standard_normal(generator): a numpy Generator's standard_normal() (numpy's ziggurat) "
                       "computed with these functions."),
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_definition = {
    PyModuleDef_HEAD_INIT, "ftc_fmu_libm",
    "musl's math functions as compiled into ftc-fmu's native FMUs (ftc_libm.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_ftc_fmu_libm(void)
{
    PyObject *module;
    if (math_module == NULL) {
        math_module = PyImport_ImportModule("math");
        if (math_module == NULL) return NULL;
        bit_generator_name = PyUnicode_InternFromString("bit_generator");
        capsule_name = PyUnicode_InternFromString("capsule");
        if (bit_generator_name == NULL || capsule_name == NULL) return NULL;
    }
    module = PyModule_Create(&module_definition);
    return module;
}
