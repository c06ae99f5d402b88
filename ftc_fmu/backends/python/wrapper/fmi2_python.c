/* fmi2_python.c: the FMI 2.0 co-simulation binary of every ftc-fmu Python FMU.
 *
 * Written for ftc-fmu (MIT). It replaces pythonfmu's binary: it drives the Python slave object
 * that the FMU's own loader (resources/<loader>, see ftc_fmu/backends/python/wrapper/loader.py) creates, with
 *
 *   - no link to libpython: every Python C-API function is looked up at run time (dlsym). In a
 *     Python host the interpreter's own symbols are used; in a C host the libpython named in
 *     resources/fmi2_python.cfg (or $FTC_FMU_LIBPYTHON) is loaded with dlopen(RTLD_GLOBAL) and
 *     initialised once, so no LD_PRELOAD is needed;
 *   - the GIL taken with PyGILState_Ensure around every call into Python, from any thread;
 *   - exact reference counting: every new reference is released once, borrowed ones never;
 *   - no static C++ objects, no library constructor or destructor, and Python is never
 *     finalized by this library: nothing of ours runs at process exit or at dlclose;
 *   - a Python exception becomes fmi2Error with "Type: message" logged, never fmi2Fatal;
 *   - FMI 2.0's state machine (2.1.3, co-simulation), as the native FMUs' runtime keeps it
 *     (ftc_fmu/backends/native/runtime/ftc_instance.c) with the same messages: a call in a state its
 *     function is not allowed in, a NULL argument, and every call that returns fmi2Error leave the
 *     instance in the error state, where only the getters, the FMU state functions, fmi2Reset and
 *     fmi2FreeInstance are allowed; a NULL instance is fmi2Error;
 *   - FMU states in a box that names this FMU (its GUID), serialized with a header (format
 *     version, size, CRC-32, GUID): a state of another FMU, or with a flipped bit, is refused;
 *   - value references cached per instance as Python tuples: the hot path of fmi2GetReal builds
 *     no Python object for the value references (the orchestrator passes the same arrays each
 *     step).
 *
 * The slave protocol (methods of the object returned by the loader's instantiate()):
 *   setup_experiment(start, stop|None, tolerance|None), enter_initialization_mode(),
 *   exit_initialization_mode(), do_step(t, h), terminate(),
 *   get_real/get_integer/get_boolean/get_string(vrs) -> list,
 *   set_real/set_integer/set_boolean/set_string(vrs, values),
 *   _get_fmu_state() -> object, _set_fmu_state(object),
 *   _fmu_state_to_bytes(object) -> bytes, _fmu_state_from_bytes(bytes) -> object,
 *   and the attribute _fmi_log: a list of (status, category, message) tuples that this wrapper
 *   hands to the FMI logger after every call and then empties.
 * A method returns None (fmi2OK), an int status (0..3; anything else reads as fmi2Error), or for
 * do_step also True (fmi2OK) / False (fmi2Discard).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- FMI 2.0 types (FMI 2.0 standard) */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
#define fmi2True 1
#define fmi2False 0
#define EXPORT __attribute__((visibility("default")))

/* ---------------------------------------------------------------- the Python C API, resolved at run time */
typedef struct _object PyObject;
typedef long Py_ssize_t;
typedef int PyGILState_STATE;
#define PY_FILE_INPUT 257 /* Py_file_input */

static struct {
    int (*Py_IsInitialized)(void);
    void (*Py_InitializeEx)(int);
    void *(*PyEval_SaveThread)(void);
    PyGILState_STATE (*PyGILState_Ensure)(void);
    void (*PyGILState_Release)(PyGILState_STATE);
    int (*IsFinalizing)(void); /* optional: _Py_IsFinalizing (3.x) or Py_IsFinalizing (3.13+) */
    void (*Py_IncRef)(PyObject *);
    void (*Py_DecRef)(PyObject *);
    PyObject *(*PyUnicode_FromString)(const char *);
    const char *(*PyUnicode_AsUTF8AndSize)(PyObject *, Py_ssize_t *);
    PyObject *(*PyLong_FromLong)(long);
    PyObject *(*PyLong_FromUnsignedLong)(unsigned long);
    long (*PyLong_AsLong)(PyObject *);
    PyObject *(*PyFloat_FromDouble)(double);
    double (*PyFloat_AsDouble)(PyObject *);
    PyObject *(*PyBool_FromLong)(long);
    PyObject *(*PyTuple_New)(Py_ssize_t);
    int (*PyTuple_SetItem)(PyObject *, Py_ssize_t, PyObject *);
    PyObject *(*PyTuple_GetItem)(PyObject *, Py_ssize_t);
    Py_ssize_t (*PyList_Size)(PyObject *);
    PyObject *(*PyList_GetItem)(PyObject *, Py_ssize_t);
    int (*PyList_SetSlice)(PyObject *, Py_ssize_t, Py_ssize_t, PyObject *);
    PyObject *(*PyObject_CallObject)(PyObject *, PyObject *);
    PyObject *(*PyObject_Vectorcall)(PyObject *, PyObject *const *, size_t, PyObject *); /* optional */
    PyObject *(*PyObject_GetAttrString)(PyObject *, const char *);
    PyObject *(*PyObject_Str)(PyObject *);
    int (*PyObject_IsTrue)(PyObject *);
    PyObject *(*PyBytes_FromStringAndSize)(const char *, Py_ssize_t);
    int (*PyBytes_AsStringAndSize)(PyObject *, char **, Py_ssize_t *);
    PyObject *(*Py_CompileString)(const char *, const char *, int);
    PyObject *(*PyEval_EvalCode)(PyObject *, PyObject *, PyObject *);
    PyObject *(*PyDict_New)(void);
    int (*PyDict_SetItemString)(PyObject *, const char *, PyObject *);
    PyObject *(*PyDict_GetItemString)(PyObject *, const char *);
    PyObject *(*PyEval_GetBuiltins)(void);
    PyObject *(*PyErr_Occurred)(void);
    void (*PyErr_Fetch)(PyObject **, PyObject **, PyObject **);
    void (*PyErr_NormalizeException)(PyObject **, PyObject **, PyObject **);
    void (*PyErr_Clear)(void);
    PyObject *None;
    PyObject *True;
    PyObject *False;
} py;

static pthread_mutex_t py_lock = PTHREAD_MUTEX_INITIALIZER;
static int py_ready = 0;
static int py_embedded = 0; /* 1 when this library started the interpreter (a C host) */

/* The loader's instantiate() function, made once per library from the FMU's own loader file. */
static PyObject *loader_entry = NULL;

/* ---------------------------------------------------------------- small helpers */
static char *copy_string(const char *text) {
    size_t n = strlen(text) + 1;
    char *copy = malloc(n);
    if (copy) memcpy(copy, text, n);
    return copy;
}

/* The value of `key=` in resources/fmi2_python.cfg, or NULL. The caller frees it. */
static char *config_value(const char *resources, const char *key) {
    char path[4096], line[8192];
    size_t key_length = strlen(key);
    snprintf(path, sizeof path, "%s/fmi2_python.cfg", resources);
    FILE *file = fopen(path, "r");
    if (!file) return NULL;
    char *value = NULL;
    while (fgets(line, sizeof line, file)) {
        if (strncmp(line, key, key_length) == 0 && line[key_length] == '=') {
            char *start = line + key_length + 1;
            start[strcspn(start, "\r\n")] = '\0';
            value = copy_string(start);
            break;
        }
    }
    fclose(file);
    return value;
}

/* A file path from the fmuResourceLocation URI (file:///a/b, file:/a/b, file://localhost/a/b, or a
 * plain path), percent-decoded, without a trailing slash. NULL if it is not a file URI. */
static char *resource_path(const char *uri) {
    if (!uri || !*uri) return NULL;
    const char *p = uri;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//localhost/", 12) == 0) p += 11;
        else if (strncmp(p, "///", 3) == 0) p += 2;
        else if (strncmp(p, "//", 2) == 0) return NULL; /* a remote host */
    } else if (strstr(p, "://")) {
        return NULL;
    }
    size_t n = strlen(p);
    char *path = malloc(n + 1), *out = path;
    if (!path) return NULL;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == '%' && i + 2 < n) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            char *end;
            long value = strtol(hex, &end, 16);
            if (*end == '\0') { *out++ = (char)value; i += 2; continue; }
        }
        *out++ = p[i];
    }
    *out = '\0';
    while (out > path + 1 && out[-1] == '/') *--out = '\0';
    return path;
}

#define RESOLVE(field, name)                                                        \
    do {                                                                            \
        *(void **)(&py.field) = dlsym(handle, name);                                \
        if (!py.field) { snprintf(error, error_size, "libpython has no %s", name); return -1; } \
    } while (0)

static int resolve_api(void *handle, char *error, size_t error_size) {
    RESOLVE(Py_IsInitialized, "Py_IsInitialized");
    RESOLVE(Py_InitializeEx, "Py_InitializeEx");
    RESOLVE(PyEval_SaveThread, "PyEval_SaveThread");
    RESOLVE(PyGILState_Ensure, "PyGILState_Ensure");
    RESOLVE(PyGILState_Release, "PyGILState_Release");
    RESOLVE(Py_IncRef, "Py_IncRef");
    RESOLVE(Py_DecRef, "Py_DecRef");
    RESOLVE(PyUnicode_FromString, "PyUnicode_FromString");
    RESOLVE(PyUnicode_AsUTF8AndSize, "PyUnicode_AsUTF8AndSize");
    RESOLVE(PyLong_FromLong, "PyLong_FromLong");
    RESOLVE(PyLong_FromUnsignedLong, "PyLong_FromUnsignedLong");
    RESOLVE(PyLong_AsLong, "PyLong_AsLong");
    RESOLVE(PyFloat_FromDouble, "PyFloat_FromDouble");
    RESOLVE(PyFloat_AsDouble, "PyFloat_AsDouble");
    RESOLVE(PyBool_FromLong, "PyBool_FromLong");
    RESOLVE(PyTuple_New, "PyTuple_New");
    RESOLVE(PyTuple_SetItem, "PyTuple_SetItem");
    RESOLVE(PyTuple_GetItem, "PyTuple_GetItem");
    RESOLVE(PyList_Size, "PyList_Size");
    RESOLVE(PyList_GetItem, "PyList_GetItem");
    RESOLVE(PyList_SetSlice, "PyList_SetSlice");
    RESOLVE(PyObject_CallObject, "PyObject_CallObject");
    RESOLVE(PyObject_GetAttrString, "PyObject_GetAttrString");
    RESOLVE(PyObject_Str, "PyObject_Str");
    RESOLVE(PyObject_IsTrue, "PyObject_IsTrue");
    RESOLVE(PyBytes_FromStringAndSize, "PyBytes_FromStringAndSize");
    RESOLVE(PyBytes_AsStringAndSize, "PyBytes_AsStringAndSize");
    RESOLVE(Py_CompileString, "Py_CompileString");
    RESOLVE(PyEval_EvalCode, "PyEval_EvalCode");
    RESOLVE(PyDict_New, "PyDict_New");
    RESOLVE(PyDict_SetItemString, "PyDict_SetItemString");
    RESOLVE(PyDict_GetItemString, "PyDict_GetItemString");
    RESOLVE(PyEval_GetBuiltins, "PyEval_GetBuiltins");
    RESOLVE(PyErr_Occurred, "PyErr_Occurred");
    RESOLVE(PyErr_Fetch, "PyErr_Fetch");
    RESOLVE(PyErr_NormalizeException, "PyErr_NormalizeException");
    RESOLVE(PyErr_Clear, "PyErr_Clear");
    RESOLVE(None, "_Py_NoneStruct");
    RESOLVE(True, "_Py_TrueStruct");
    RESOLVE(False, "_Py_FalseStruct");
    *(void **)(&py.PyObject_Vectorcall) = dlsym(handle, "PyObject_Vectorcall");
    *(void **)(&py.IsFinalizing) = dlsym(handle, "Py_IsFinalizing");
    if (!py.IsFinalizing) *(void **)(&py.IsFinalizing) = dlsym(handle, "_Py_IsFinalizing");
    return 0;
}

/* Make the Python C API usable: the process's own interpreter if it has one (a Python host, or
 * a C host that preloaded libpython), else the libpython named by $FTC_FMU_LIBPYTHON or by the
 * FMU's configuration, loaded with RTLD_GLOBAL (extension modules such as numpy's resolve the
 * C API from the global scope) and initialised here. Python is never finalized by this library. */
static int ensure_python(const char *resources, char *error, size_t error_size) {
    int result = 0;
    pthread_mutex_lock(&py_lock);
    if (py_ready) goto done;
    void *handle = NULL;
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") && dlsym(RTLD_DEFAULT, "PyGILState_Ensure")) {
        handle = RTLD_DEFAULT;
    } else {
        char tried[3000] = "";
        char *candidates[3] = {NULL, NULL, NULL};
        const char *environment = getenv("FTC_FMU_LIBPYTHON");
        if (environment && *environment) candidates[0] = copy_string(environment);
        candidates[1] = config_value(resources, "libpython");
        candidates[2] = config_value(resources, "libpython_soname");
        for (int i = 0; i < 3 && !handle; i++) {
            if (!candidates[i] || !*candidates[i]) continue;
            handle = dlopen(candidates[i], RTLD_NOW | RTLD_GLOBAL);
            if (!handle) {
                const char *why = dlerror();
                size_t used = strlen(tried);
                snprintf(tried + used, sizeof tried - used, "%s%s (%s)", used ? "; " : "", candidates[i],
                         why ? why : "not found");
            }
        }
        for (int i = 0; i < 3; i++) free(candidates[i]);
        if (!handle) {
            snprintf(error, error_size,
                     "cannot load a Python interpreter: tried %s. Set FTC_FMU_LIBPYTHON to the shared "
                     "libpython of a Python that has numpy and scipy", *tried ? tried : "no candidate");
            result = -1;
            goto done;
        }
    }
    if (resolve_api(handle, error, error_size) != 0) { result = -1; goto done; }
    if (!py.Py_IsInitialized()) {
        py.Py_InitializeEx(0); /* no signal handlers: the host owns them */
        py_embedded = 1;
        py.PyEval_SaveThread(); /* release the GIL: every call below takes it with PyGILState_Ensure */
    }
    py_ready = 1;
done:
    pthread_mutex_unlock(&py_lock);
    return result;
}

static int python_usable(void) {
    if (!py_ready || !py.Py_IsInitialized()) return 0;
    if (py.IsFinalizing && py.IsFinalizing()) return 0;
    return 1;
}

static void decref(PyObject *object) {
    if (object) py.Py_DecRef(object);
}

/* callable(args...) through vectorcall when the interpreter has it, else through a tuple. */
static PyObject *call(PyObject *callable, PyObject *const *args, size_t n) {
    if (py.PyObject_Vectorcall) return py.PyObject_Vectorcall(callable, args, n, NULL);
    PyObject *tuple = py.PyTuple_New((Py_ssize_t)n);
    if (!tuple) return NULL;
    for (size_t i = 0; i < n; i++) {
        py.Py_IncRef(args[i]);
        py.PyTuple_SetItem(tuple, (Py_ssize_t)i, args[i]);
    }
    PyObject *result = py.PyObject_CallObject(callable, tuple);
    decref(tuple);
    return result;
}

/* "Type: message" of the pending Python exception (cleared), into buffer. */
static void exception_text(char *buffer, size_t size) {
    PyObject *type = NULL, *value = NULL, *traceback = NULL;
    py.PyErr_Fetch(&type, &value, &traceback);
    py.PyErr_NormalizeException(&type, &value, &traceback);
    const char *type_name = "Exception", *message = "";
    PyObject *name = type ? py.PyObject_GetAttrString(type, "__name__") : NULL;
    if (!name) py.PyErr_Clear();
    else type_name = py.PyUnicode_AsUTF8AndSize(name, NULL);
    if (!type_name) { py.PyErr_Clear(); type_name = "Exception"; }
    PyObject *text = value ? py.PyObject_Str(value) : NULL;
    if (!text) py.PyErr_Clear();
    else message = py.PyUnicode_AsUTF8AndSize(text, NULL);
    if (!message) { py.PyErr_Clear(); message = ""; }
    snprintf(buffer, size, "%s%s%s", type_name, *message ? ": " : "", message);
    decref(text);
    decref(name);
    decref(type);
    decref(value);
    decref(traceback);
}

/* ---------------------------------------------------------------- the instance */
#define VR_CACHE_SIZE 32
#define N_KINDS 4 /* Real, Integer, Boolean, String */
enum { REAL, INTEGER, BOOLEAN, STRING };

typedef struct {
    size_t n;
    fmi2ValueReference *vrs;
    PyObject *tuple; /* tuple of int: the value references */
} VrEntry;

/* FMI 2.0's states (the native runtime's ftc_mode: the same numbers and names). */
enum { INSTANTIATED = 0, INITIALIZATION_MODE = 1, STEP_COMPLETE = 2, TERMINATED = 5, ERROR_STATE = 6, N_MODES = 7 };
#define IN(mode) (1u << (mode))
#define ANY_MODE ((1u << N_MODES) - 1u)
static const char *const mode_names[N_MODES] = {"instantiated", "initialization mode", "step complete", "event mode",
                                                "continuous-time mode", "terminated", "error"};

typedef struct {
    char *name;
    char *resources;
    char *guid;
    fmi2CallbackFunctions callbacks;
    int logging_on;
    int visible;
    int mode;                   /* the FMI state (one of the enum above) */
    PyObject *slave;
    PyObject *log;
    PyObject *get[N_KINDS], *set[N_KINDS];
    PyObject *setup_experiment, *enter_initialization_mode, *exit_initialization_mode, *do_step, *terminate;
    PyObject *get_state, *set_state, *state_to_bytes, *state_from_bytes;
    VrEntry cache[VR_CACHE_SIZE];
    size_t cache_used, cache_next;
    PyObject *strings;          /* the list returned by the last get_string (keeps its UTF-8 alive) */
    PyObject *serialized_state; /* the state whose bytes are cached below (a strong reference) */
    PyObject *serialized_bytes;
} Instance;

static const char *category_of(fmi2Status status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* The message goes as the logger's format string with every '%' doubled: a host that formats it
 * (as FMI specifies) prints the text exactly, and a host that takes it as plain text (many do)
 * still gets the whole message. */
static void log_to_host(const fmi2CallbackFunctions *callbacks, const char *instance, fmi2Status status,
                        const char *category, const char *message) {
    if (!callbacks || !callbacks->logger) return;
    size_t n = strlen(message), percents = 0;
    for (size_t i = 0; i < n; i++) percents += message[i] == '%';
    char *format = malloc(n + percents + 1);
    if (!format) return;
    char *out = format;
    for (size_t i = 0; i < n; i++) {
        *out++ = message[i];
        if (message[i] == '%') *out++ = '%';
    }
    *out = '\0';
    callbacks->logger(callbacks->componentEnvironment, instance ? instance : "", status,
                      category ? category : category_of(status), format);
    free(format);
}

static void log_message(Instance *c, fmi2Status status, const char *message) {
    if (status == fmi2OK && !c->logging_on) return;
    log_to_host(&c->callbacks, c->name, status, category_of(status), message);
}

/* Hand the slave's queued messages to the FMI logger and empty the queue (GIL held). */
static void drain_log(Instance *c) {
    if (!c->log) return;
    Py_ssize_t n = py.PyList_Size(c->log);
    if (n <= 0) {
        if (n < 0) py.PyErr_Clear();
        return;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = py.PyList_GetItem(c->log, i); /* borrowed */
        PyObject *status_object = item ? py.PyTuple_GetItem(item, 0) : NULL;
        PyObject *category_object = item ? py.PyTuple_GetItem(item, 1) : NULL;
        PyObject *message_object = item ? py.PyTuple_GetItem(item, 2) : NULL;
        if (!status_object || !category_object || !message_object) { py.PyErr_Clear(); continue; }
        long status = py.PyLong_AsLong(status_object);
        if (status == -1 && py.PyErr_Occurred()) { py.PyErr_Clear(); status = fmi2Error; }
        if (status < fmi2OK || status > fmi2Fatal) status = fmi2Error;
        const char *category = category_object == py.None ? NULL : py.PyUnicode_AsUTF8AndSize(category_object, NULL);
        if (!category) py.PyErr_Clear();
        const char *message = py.PyUnicode_AsUTF8AndSize(message_object, NULL);
        if (!message) { py.PyErr_Clear(); message = "(a log message that is not text)"; }
        if (status == fmi2OK && !c->logging_on) continue;
        log_to_host(&c->callbacks, c->name, (fmi2Status)status, category, message);
    }
    if (py.PyList_SetSlice(c->log, 0, n, NULL) != 0) py.PyErr_Clear();
}

/* Log the pending Python exception of `what` as an fmi2Error message; returns fmi2Error. */
static fmi2Status report_exception(Instance *c, const char *what) {
    char text[3000], message[3300];
    exception_text(text, sizeof text);
    snprintf(message, sizeof message, "%s failed: %s", what, text);
    drain_log(c);
    log_message(c, fmi2Error, message);
    return fmi2Error;
}

/* The status a slave method's result stands for (the result is released). */
static fmi2Status status_of(Instance *c, PyObject *result, const char *what) {
    if (!result) return report_exception(c, what);
    fmi2Status status = fmi2OK;
    if (result == py.None || result == py.True) {
        status = fmi2OK;
    } else if (result == py.False) {
        status = fmi2Discard;
    } else {
        long value = py.PyLong_AsLong(result);
        if (value == -1 && py.PyErr_Occurred()) {
            py.PyErr_Clear();
            char message[300];
            snprintf(message, sizeof message, "%s returned neither None nor a status", what);
            log_message(c, fmi2Error, message);
            status = fmi2Error;
        } else {
            status = (value >= fmi2OK && value <= fmi2Error) ? (fmi2Status)value : fmi2Error;
        }
    }
    decref(result);
    drain_log(c);
    return status;
}

/* The cached tuple of value references for vr[0..n) (a borrowed reference), or NULL. */
static PyObject *vr_tuple(Instance *c, const fmi2ValueReference vr[], size_t n) {
    for (size_t i = 0; i < c->cache_used; i++) {
        VrEntry *entry = &c->cache[i];
        if (entry->n == n && memcmp(entry->vrs, vr, n * sizeof *vr) == 0) return entry->tuple;
    }
    PyObject *tuple = py.PyTuple_New((Py_ssize_t)n);
    if (!tuple) return NULL;
    for (size_t i = 0; i < n; i++) {
        PyObject *item = py.PyLong_FromUnsignedLong(vr[i]);
        if (!item) { decref(tuple); return NULL; }
        py.PyTuple_SetItem(tuple, (Py_ssize_t)i, item);
    }
    fmi2ValueReference *copy = malloc(n * sizeof *vr);
    if (!copy) { decref(tuple); return NULL; }
    memcpy(copy, vr, n * sizeof *vr);
    size_t slot = c->cache_used < VR_CACHE_SIZE ? c->cache_used++ : (c->cache_next++ % VR_CACHE_SIZE);
    VrEntry *entry = &c->cache[slot];
    if (entry->tuple) { decref(entry->tuple); free(entry->vrs); }
    entry->n = n;
    entry->vrs = copy;
    entry->tuple = tuple;
    return tuple;
}

static void release_slave(Instance *c) {
    PyObject **objects[] = {&c->slave, &c->log, &c->get[0], &c->get[1], &c->get[2], &c->get[3],
                            &c->set[0], &c->set[1], &c->set[2], &c->set[3], &c->setup_experiment,
                            &c->enter_initialization_mode, &c->exit_initialization_mode, &c->do_step,
                            &c->terminate, &c->get_state, &c->set_state, &c->state_to_bytes,
                            &c->state_from_bytes, &c->strings, &c->serialized_state, &c->serialized_bytes};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; i++) {
        decref(*objects[i]);
        *objects[i] = NULL;
    }
    for (size_t i = 0; i < c->cache_used; i++) {
        decref(c->cache[i].tuple);
        free(c->cache[i].vrs);
        c->cache[i].tuple = NULL;
        c->cache[i].vrs = NULL;
    }
    c->cache_used = c->cache_next = 0;
}

/* The loader's instantiate() (created once per library from the FMU's own loader file). */
static PyObject *get_loader(const char *resources, char *error, size_t error_size) {
    if (loader_entry) return loader_entry;
    char *relative = config_value(resources, "loader");
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", resources, relative ? relative : "ftc_fmu/backends/python/wrapper/loader.py");
    free(relative);
    FILE *file = fopen(path, "rb");
    if (!file) { snprintf(error, error_size, "cannot open the FMU's loader %s", path); return NULL; }
    fseek(file, 0, SEEK_END);
    long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    char *source = malloc((size_t)size + 1);
    if (!source || fread(source, 1, (size_t)size, file) != (size_t)size) {
        fclose(file);
        free(source);
        snprintf(error, error_size, "cannot read the FMU's loader %s", path);
        return NULL;
    }
    fclose(file);
    source[size] = '\0';
    PyObject *code = py.Py_CompileString(source, path, PY_FILE_INPUT);
    free(source);
    PyObject *globals = code ? py.PyDict_New() : NULL;
    PyObject *file_name = globals ? py.PyUnicode_FromString(path) : NULL;
    PyObject *module_name = file_name ? py.PyUnicode_FromString("_ftc_fmu_fmi2_loader") : NULL;
    PyObject *result = NULL;
    if (module_name && py.PyDict_SetItemString(globals, "__builtins__", py.PyEval_GetBuiltins()) == 0 &&
        py.PyDict_SetItemString(globals, "__file__", file_name) == 0 &&
        py.PyDict_SetItemString(globals, "__name__", module_name) == 0)
        result = py.PyEval_EvalCode(code, globals, globals);
    if (!result) {
        char text[2000];
        exception_text(text, sizeof text);
        snprintf(error, error_size, "the FMU's loader %s failed: %s", path, text);
    } else {
        PyObject *entry = py.PyDict_GetItemString(globals, "instantiate"); /* borrowed */
        if (entry) {
            py.Py_IncRef(entry);
            loader_entry = entry; /* kept for the life of the library: one reference, never released */
        } else {
            snprintf(error, error_size, "the FMU's loader %s defines no instantiate()", path);
        }
    }
    decref(result);
    decref(module_name);
    decref(file_name);
    decref(globals);
    decref(code);
    return loader_entry;
}

/* Create the slave object through the loader and look up its methods (GIL held). */
static int create_slave(Instance *c, char *error, size_t error_size) {
    PyObject *entry = get_loader(c->resources, error, error_size);
    if (!entry) return -1;
    PyObject *args[6] = {py.PyUnicode_FromString(c->resources), py.PyUnicode_FromString(c->name),
                         c->guid ? py.PyUnicode_FromString(c->guid) : (py.Py_IncRef(py.None), py.None),
                         py.PyBool_FromLong(c->visible), py.PyBool_FromLong(c->logging_on),
                         py.PyBool_FromLong(py_embedded)};
    PyObject *slave = NULL;
    int complete = 1;
    for (int i = 0; i < 6; i++) complete = complete && args[i];
    if (complete) slave = call(entry, args, 6);
    for (int i = 0; i < 6; i++) decref(args[i]);
    if (!slave) {
        char text[3000];
        exception_text(text, sizeof text);
        snprintf(error, error_size, "instantiating the Python slave failed: %s", text);
        return -1;
    }
    c->slave = slave;
    static const char *getters[N_KINDS] = {"get_real", "get_integer", "get_boolean", "get_string"};
    static const char *setters[N_KINDS] = {"set_real", "set_integer", "set_boolean", "set_string"};
    struct { PyObject **slot; const char *name; } methods[] = {
        {&c->setup_experiment, "setup_experiment"}, {&c->enter_initialization_mode, "enter_initialization_mode"},
        {&c->exit_initialization_mode, "exit_initialization_mode"}, {&c->do_step, "do_step"},
        {&c->terminate, "terminate"}, {&c->get_state, "_get_fmu_state"}, {&c->set_state, "_set_fmu_state"},
        {&c->state_to_bytes, "_fmu_state_to_bytes"}, {&c->state_from_bytes, "_fmu_state_from_bytes"},
        {&c->log, "_fmi_log"}};
    for (size_t i = 0; i < sizeof methods / sizeof *methods; i++) {
        *methods[i].slot = py.PyObject_GetAttrString(slave, methods[i].name);
        if (!*methods[i].slot) {
            py.PyErr_Clear();
            snprintf(error, error_size, "the Python slave has no %s", methods[i].name);
            return -1;
        }
    }
    for (int k = 0; k < N_KINDS; k++) {
        c->get[k] = py.PyObject_GetAttrString(slave, getters[k]);
        c->set[k] = c->get[k] ? py.PyObject_GetAttrString(slave, setters[k]) : NULL;
        if (!c->get[k] || !c->set[k]) {
            py.PyErr_Clear();
            snprintf(error, error_size, "the Python slave has no %s/%s", getters[k], setters[k]);
            return -1;
        }
    }
    return 0;
}

/* ---------------------------------------------------------------- the state machine */
/* "<function>: <what>" as an error (the native runtime's ftc_refuse_call). */
static void refuse_call(Instance *c, const char *function, const char *what) {
    char text[3000];
    snprintf(text, sizeof text, "%s: %s", function, what);
    log_message(c, fmi2Error, text);
}

/* The calls that lead from one state to another, in the native runtime's order (ftc_transitions). */
typedef struct { int from; const char *call; int to; } Transition;
static const Transition transitions[] = {
    {INSTANTIATED, "fmi2EnterInitializationMode", INITIALIZATION_MODE},
    {INITIALIZATION_MODE, "fmi2ExitInitializationMode", STEP_COMPLETE},
    {STEP_COMPLETE, "fmi2Terminate", TERMINATED},
    {INITIALIZATION_MODE, "fmi2Reset", INSTANTIATED},
    {STEP_COMPLETE, "fmi2Reset", INSTANTIATED},
    {TERMINATED, "fmi2Reset", INSTANTIATED},
};

/* "call A first", "call A and B first", ...: the shortest way to one of `modes` (breadth first). */
static void hint(const Instance *c, unsigned int modes, char *out, size_t size) {
    int previous[N_MODES], via[N_MODES], queue[N_MODES], head = 0, tail = 0, found = -1, n_calls = 0;
    const char *calls[N_MODES];
    const int n_edges = (int)(sizeof transitions / sizeof *transitions);
    for (int m = 0; m < N_MODES; m++) previous[m] = -2;
    previous[c->mode] = -1;
    queue[tail++] = c->mode;
    while (head < tail && found < 0) {
        int m = queue[head++];
        for (int e = 0; e < n_edges; e++) {
            int next = transitions[e].to;
            if (transitions[e].from != m || previous[next] != -2) continue;
            previous[next] = m;
            via[next] = e;
            if (modes & IN(next)) { found = next; break; }
            queue[tail++] = next;
        }
    }
    out[0] = '\0';
    if (found < 0) return;
    for (int m = found; m != c->mode; m = previous[m]) calls[n_calls++] = transitions[via[m]].call;
    size_t length = (size_t)snprintf(out, size, "call ");
    for (int k = n_calls - 1; k >= 0 && length < size; k--)
        length += (size_t)snprintf(out + length, size - length, "%s%s", calls[k], k == 0 ? "" : (k == 1 ? " and " : ", "));
    if (length < size) snprintf(out + length, size - length, " first");
}

/* 1 if `function` is allowed in the instance's state; else logs why, enters the error state, 0. */
static int allowed(Instance *c, const char *function, unsigned int modes) {
    char text[600], why[400];
    if (modes & IN(c->mode)) return 1;
    if (c->mode == ERROR_STATE)
        snprintf(why, sizeof why, "an earlier call returned an error: call fmi2Reset or fmi2SetFMUstate first");
    else
        hint(c, modes, why, sizeof why);
    snprintf(text, sizeof text, "not allowed in state '%s'%s%s%s", mode_names[c->mode], *why ? " (" : "", why,
             *why ? ")" : "");
    refuse_call(c, function, text);
    c->mode = ERROR_STATE;
    return 0;
}

/* 1 (logged, error state) if `pointer` is NULL. */
static int null_argument(Instance *c, const char *function, const char *name, const void *pointer) {
    char text[200];
    if (pointer) return 0;
    snprintf(text, sizeof text, "argument %s is NULL", name);
    refuse_call(c, function, text);
    c->mode = ERROR_STATE;
    return 1;
}

/* 1 (logged, error state) if array `name` is NULL while its count n > 0. */
static int null_array(Instance *c, const char *function, const char *name, const void *array,
                      const char *count_name, size_t n) {
    char text[300];
    if (array || n == 0) return 0;
    snprintf(text, sizeof text, "argument %s is NULL with %s = %lu", name, count_name, (unsigned long)n);
    refuse_call(c, function, text);
    c->mode = ERROR_STATE;
    return 1;
}

#define M_INST IN(INSTANTIATED)
#define M_INIT IN(INITIALIZATION_MODE)
#define M_STEP IN(STEP_COMPLETE)
#define M_TERM IN(TERMINATED)
#define M_ERR IN(ERROR_STATE)
#define MODES_GET (M_INIT | M_STEP | M_TERM | M_ERR)
#define MODES_SET (M_INST | M_INIT | M_STEP)
#define MODES_STATUS (M_STEP | M_TERM | M_ERR)

/* The first lines of every function of an instance: a NULL instance is fmi2Error (nothing to
 * log it with), a call in a state its function is not allowed in too. */
#define CHECK(NAME, MODES)                                          \
    Instance *c = (Instance *)component;                            \
    const char *const function_ = NAME;                             \
    if (!c) return fmi2Error;                                       \
    if (!allowed(c, function_, (MODES))) return fmi2Error
#define REFUSE()                                                    \
    do { c->mode = ERROR_STATE; return fmi2Error; } while (0)
/* Then the calls into Python, with the GIL held; LEAVE() ends them (an error: the error state). */
#define ENTER()                                                     \
    if (!python_usable()) REFUSE();                                 \
    PyGILState_STATE gil_ = py.PyGILState_Ensure();                 \
    fmi2Status status_ = fmi2OK;                                    \
    if (!c->slave) { log_message(c, fmi2Error, "the instance has no Python slave (a failed fmi2Reset)"); \
                     status_ = fmi2Error; goto leave_; }
#define LEAVE()                                                     \
    leave_:                                                         \
    if (status_ >= fmi2Error) c->mode = ERROR_STATE;                \
    py.PyGILState_Release(gil_);                                    \
    return status_;

/* ---------------------------------------------------------------- FMU state boxes and serialization */
/* The first fields are the native runtime's (ftc_instance.c): a native state given to this FMU,
 * or ours to a native FMU, is refused by its runtime field and GUID. */
#define STATE_MAGIC 0x53435446u     /* "FTCS" */
#define RUNTIME_PYTHON 2u
#define SERIAL_MAGIC "FTCSTATE"
#define SERIAL_VERSION 2u
#define GUID_SIZE 64
typedef struct {
    uint32_t magic;
    uint32_t runtime;
    uint64_t size;                  /* 0: the payload is a Python object */
    char guid[GUID_SIZE];
    int mode;                       /* the FMI state when the state was taken */
    PyObject *object;               /* the slave's state (a strong reference) */
} StateBox;
typedef struct {
    char magic[8];
    uint32_t version;
    uint32_t runtime;
    uint64_t size;                  /* bytes after the header: the mode (4 bytes), then the slave's bytes */
    uint32_t crc;                   /* CRC-32 of header (this field 0) and payload */
    uint32_t reserved;
    char guid[GUID_SIZE];
} SerialHeader;

/* The box of `state` if it is an FMU state of this FMU, else NULL (logged). */
static StateBox *own_box(Instance *c, const char *function, const void *state) {
    const StateBox *box = (const StateBox *)state;
    if (box->magic != STATE_MAGIC) {
        refuse_call(c, function, "the FMU state is not one of this FMU's (not a state its get or deserialize "
                                 "function returned, or one freed)");
        return NULL;
    }
    if (box->runtime != RUNTIME_PYTHON || box->size != 0 || strncmp(box->guid, c->guid, GUID_SIZE) != 0) {
        refuse_call(c, function, "the FMU state is not one of this FMU's (it was taken from another FMU)");
        return NULL;
    }
    return (StateBox *)box;
}

static StateBox *new_box(const Instance *c) {
    StateBox *box = calloc(1, sizeof *box);
    if (!box) return NULL;
    box->magic = STATE_MAGIC;
    box->runtime = RUNTIME_PYTHON;
    snprintf(box->guid, sizeof box->guid, "%s", c->guid);
    return box;
}

/* CRC-32 (ISO-HDLC, zlib's crc32) of bytes[0..n), continuing from crc (0 to start). */
static uint32_t crc32_of(uint32_t crc, const unsigned char *bytes, size_t n) {
    uint32_t table[256];
    for (uint32_t k = 0; k < 256; k++) {
        uint32_t value = k;
        for (int bit = 0; bit < 8; bit++) value = (value & 1u) ? 0xEDB88320u ^ (value >> 1) : value >> 1;
        table[k] = value;
    }
    crc = ~crc;
    for (size_t i = 0; i < n; i++) crc = table[(crc ^ bytes[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

/* ---------------------------------------------------------------- FMI 2.0: common functions */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    char error[4000] = "";
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2CoSimulation) {
        log_to_host(functions, name, fmi2Error, NULL, "fmi2Instantiate: this FMU supports co-simulation only");
        return NULL;
    }
    char *resources = resource_path(fmuResourceLocation);
    if (!resources) {
        snprintf(error, sizeof error, "fmi2Instantiate: fmuResourceLocation %s is not a local file URI",
                 fmuResourceLocation ? fmuResourceLocation : "(null)");
        log_to_host(functions, name, fmi2Error, NULL, error);
        return NULL;
    }
    char *guid = config_value(resources, "guid");
    if (!guid || !fmuGUID || strcmp(guid, fmuGUID) != 0) { /* the native FMUs' check and message */
        log_to_host(functions, name, fmi2Error, "logStatusError",
                    "fmi2Instantiate: the GUID does not match this FMU's modelDescription.xml");
        free(guid);
        free(resources);
        return NULL;
    }
    if (ensure_python(resources, error, sizeof error) != 0) {
        log_to_host(functions, name, fmi2Error, NULL, error);
        free(guid);
        free(resources);
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    if (!c) { free(guid); free(resources); return NULL; }
    c->name = copy_string(name);
    c->resources = resources;
    c->guid = guid;
    if (functions) c->callbacks = *functions;
    c->logging_on = loggingOn ? 1 : 0;
    c->visible = visible ? 1 : 0;
    c->mode = INSTANTIATED;
    if (!python_usable()) {
        log_to_host(functions, name, fmi2Error, NULL, "fmi2Instantiate: the Python interpreter is finalizing");
        free(c->name); free(c->resources); free(c->guid); free(c);
        return NULL;
    }
    PyGILState_STATE gil = py.PyGILState_Ensure();
    int failed = create_slave(c, error, sizeof error) != 0;
    if (failed) {
        drain_log(c);
        log_to_host(functions, name, fmi2Error, NULL, error);
        release_slave(c);
    } else {
        drain_log(c);
    }
    py.PyGILState_Release(gil);
    if (failed) {
        free(c->name); free(c->resources); free(c->guid); free(c);
        return NULL;
    }
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (!c) return;
    if (python_usable()) {
        PyGILState_STATE gil = py.PyGILState_Ensure();
        release_slave(c);
        py.PyGILState_Release(gil);
    } /* else: the interpreter is gone or going; its objects are not ours to touch any more */
    free(c->name);
    free(c->resources);
    free(c->guid);
    free(c);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                                      const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", ANY_MODE);
    if (null_array(c, function_, "categories", categories, "nCategories", nCategories)) return fmi2Error;
    c->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                      fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", M_INST);
    ENTER()
    PyObject *args[3] = {py.PyFloat_FromDouble(startTime),
                         stopTimeDefined ? py.PyFloat_FromDouble(stopTime) : (py.Py_IncRef(py.None), py.None),
                         toleranceDefined ? py.PyFloat_FromDouble(tolerance) : (py.Py_IncRef(py.None), py.None)};
    PyObject *result = (args[0] && args[1] && args[2]) ? call(c->setup_experiment, args, 3) : NULL;
    for (int i = 0; i < 3; i++) decref(args[i]);
    status_ = status_of(c, result, function_);
    LEAVE()
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    CHECK("fmi2EnterInitializationMode", M_INST);
    ENTER()
    status_ = status_of(c, call(c->enter_initialization_mode, NULL, 0), function_);
    if (status_ < fmi2Error) c->mode = INITIALIZATION_MODE;
    LEAVE()
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    CHECK("fmi2ExitInitializationMode", M_INIT);
    ENTER()
    status_ = status_of(c, call(c->exit_initialization_mode, NULL, 0), function_);
    if (status_ < fmi2Error) c->mode = STEP_COMPLETE;
    LEAVE()
}

EXPORT fmi2Status fmi2Terminate(fmi2Component component) {
    CHECK("fmi2Terminate", M_STEP);
    ENTER()
    status_ = status_of(c, call(c->terminate, NULL, 0), function_);
    if (status_ < fmi2Error) c->mode = TERMINATED;
    LEAVE()
}

EXPORT fmi2Status fmi2Reset(fmi2Component component) {
    CHECK("fmi2Reset", ANY_MODE);
    ENTER()
    char error[4000] = "";
    release_slave(c);
    if (create_slave(c, error, sizeof error) != 0) {
        drain_log(c);
        log_message(c, fmi2Error, error);
        release_slave(c);
        status_ = fmi2Error;
    } else {
        drain_log(c);
        c->mode = INSTANTIATED;
    }
    LEAVE()
}

/* ---------------------------------------------------------------- getters and setters */
static fmi2Status get_values(fmi2Component component, int kind, const fmi2ValueReference vr[], size_t nvr,
                             void *values, const char *what) {
    CHECK(what, MODES_GET);
    if (null_array(c, what, "vr", vr, "nvr", nvr) || null_array(c, what, "value", values, "nvr", nvr))
        return fmi2Error;
    if (nvr == 0) return fmi2OK;
    ENTER()
    PyObject *vrs = vr_tuple(c, vr, nvr);
    PyObject *result = vrs ? call(c->get[kind], &vrs, 1) : NULL;
    if (!result) { status_ = report_exception(c, what); goto leave_; }
    Py_ssize_t n = py.PyList_Size(result);
    if (n < 0) { /* not a list: the slave refused the read and returned a status (its message is logged) */
        py.PyErr_Clear();
        status_ = status_of(c, result, what);
        if (status_ == fmi2OK) {
            log_message(c, fmi2Error, "the slave returned a status instead of the values");
            status_ = fmi2Error;
        }
        goto leave_;
    }
    if (n != (Py_ssize_t)nvr) {
        char message[300];
        snprintf(message, sizeof message, "%s: the slave returned %ld values for %zu value references (a list "
                 "is expected)", what, (long)n, nvr);
        decref(result);
        drain_log(c);
        log_message(c, fmi2Error, message);
        status_ = fmi2Error;
        goto leave_;
    }
    for (size_t i = 0; i < nvr && status_ == fmi2OK; i++) {
        PyObject *item = py.PyList_GetItem(result, (Py_ssize_t)i); /* borrowed */
        if (kind == REAL) {
            double value = py.PyFloat_AsDouble(item);
            if (value == -1.0 && py.PyErr_Occurred()) status_ = fmi2Error;
            ((fmi2Real *)values)[i] = value;
        } else if (kind == INTEGER) {
            long value = py.PyLong_AsLong(item);
            if (value == -1 && py.PyErr_Occurred()) status_ = fmi2Error;
            ((fmi2Integer *)values)[i] = (fmi2Integer)value;
        } else if (kind == BOOLEAN) {
            int value = py.PyObject_IsTrue(item);
            if (value < 0) status_ = fmi2Error;
            ((fmi2Boolean *)values)[i] = value > 0 ? fmi2True : fmi2False;
        } else {
            const char *text = py.PyUnicode_AsUTF8AndSize(item, NULL);
            if (!text) status_ = fmi2Error;
            ((fmi2String *)values)[i] = text ? text : "";
        }
    }
    if (status_ != fmi2OK) {
        decref(result);
        status_ = report_exception(c, what);
        goto leave_;
    }
    if (kind == STRING) { decref(c->strings); c->strings = result; } /* keeps the returned UTF-8 alive */
    else decref(result);
    drain_log(c);
    LEAVE()
}

static fmi2Status set_values(fmi2Component component, int kind, const fmi2ValueReference vr[], size_t nvr,
                             const void *values, const char *what) {
    CHECK(what, MODES_SET);
    if (null_array(c, what, "vr", vr, "nvr", nvr) || null_array(c, what, "value", values, "nvr", nvr))
        return fmi2Error;
    if (nvr == 0) return fmi2OK;
    ENTER()
    PyObject *vrs = vr_tuple(c, vr, nvr);
    PyObject *tuple = vrs ? py.PyTuple_New((Py_ssize_t)nvr) : NULL;
    if (!tuple) { status_ = report_exception(c, what); goto leave_; }
    for (size_t i = 0; i < nvr; i++) {
        PyObject *item;
        if (kind == REAL) item = py.PyFloat_FromDouble(((const fmi2Real *)values)[i]);
        else if (kind == INTEGER) item = py.PyLong_FromLong(((const fmi2Integer *)values)[i]);
        else if (kind == BOOLEAN) item = py.PyBool_FromLong(((const fmi2Boolean *)values)[i]);
        else {
            fmi2String text = ((const fmi2String *)values)[i];
            item = py.PyUnicode_FromString(text ? text : "");
        }
        if (!item) { decref(tuple); status_ = report_exception(c, what); goto leave_; }
        py.PyTuple_SetItem(tuple, (Py_ssize_t)i, item);
    }
    PyObject *args[2] = {vrs, tuple};
    PyObject *result = call(c->set[kind], args, 2);
    decref(tuple);
    status_ = status_of(c, result, what);
    LEAVE()
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, REAL, vr, nvr, value, "fmi2GetReal");
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, INTEGER, vr, nvr, value, "fmi2GetInteger");
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, BOOLEAN, vr, nvr, value, "fmi2GetBoolean");
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values(c, STRING, vr, nvr, value, "fmi2GetString");
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, REAL, vr, nvr, value, "fmi2SetReal");
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Integer value[]) {
    return set_values(c, INTEGER, vr, nvr, value, "fmi2SetInteger");
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Boolean value[]) {
    return set_values(c, BOOLEAN, vr, nvr, value, "fmi2SetBoolean");
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[]) {
    return set_values(c, STRING, vr, nvr, value, "fmi2SetString");
}

/* ---------------------------------------------------------------- FMU state */
static void forget_serialized(Instance *c) {
    decref(c->serialized_state);
    decref(c->serialized_bytes);
    c->serialized_state = c->serialized_bytes = NULL;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    CHECK("fmi2GetFMUstate", ANY_MODE);
    if (null_argument(c, function_, "FMUstate", state)) return fmi2Error;
    StateBox *box = NULL;
    if (*state) {
        box = own_box(c, function_, *state);
        if (!box) REFUSE();
    }
    ENTER()
    PyObject *result = call(c->get_state, NULL, 0);
    if (!result) { status_ = report_exception(c, function_); goto leave_; }
    if (!box) {
        box = new_box(c);
        if (!box) { decref(result); log_message(c, fmi2Error, "fmi2GetFMUstate: out of memory"); status_ = fmi2Error;
                    goto leave_; }
    } else { /* a state returned earlier, to be overwritten */
        if (box->object == c->serialized_state) forget_serialized(c);
        decref(box->object);
    }
    box->object = result;
    box->mode = c->mode;
    *state = box;
    drain_log(c);
    LEAVE()
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    CHECK("fmi2SetFMUstate", ANY_MODE);
    if (null_argument(c, function_, "FMUstate", state)) return fmi2Error;
    StateBox *box = own_box(c, function_, state);
    if (!box) REFUSE();
    ENTER()
    PyObject *argument = box->object;
    status_ = status_of(c, call(c->set_state, &argument, 1), function_);
    if (status_ < fmi2Error) c->mode = box->mode;
    LEAVE()
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    CHECK("fmi2FreeFMUstate", ANY_MODE);
    if (!state || !*state) return fmi2OK; /* FMI: a NULL state is ignored */
    StateBox *box = own_box(c, function_, *state);
    if (!box) REFUSE();
    ENTER()
    if (box->object == c->serialized_state) forget_serialized(c);
    decref(box->object);
    box->magic = 0;
    free(box);
    *state = NULL;
    LEAVE()
}

/* The serialized payload of `box`'s state (the slave's bytes), cached for the
 * SerializedFMUstateSize/SerializeFMUstate pair. */
static PyObject *serialized(Instance *c, StateBox *box) {
    PyObject *state = box->object;
    if (c->serialized_state == state && c->serialized_bytes) return c->serialized_bytes;
    PyObject *bytes = call(c->state_to_bytes, &state, 1);
    if (!bytes) return NULL;
    forget_serialized(c);
    py.Py_IncRef(state);
    c->serialized_state = state;
    c->serialized_bytes = bytes;
    return bytes;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", ANY_MODE);
    if (null_argument(c, function_, "FMUstate", state) || null_argument(c, function_, "size", size)) return fmi2Error;
    StateBox *box = own_box(c, function_, state);
    if (!box) REFUSE();
    ENTER()
    char *data;
    Py_ssize_t length;
    PyObject *bytes = serialized(c, box);
    if (!bytes || py.PyBytes_AsStringAndSize(bytes, &data, &length) != 0) {
        status_ = report_exception(c, function_);
        goto leave_;
    }
    *size = sizeof(SerialHeader) + sizeof(uint32_t) + (size_t)length;
    drain_log(c);
    LEAVE()
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serializedState[],
                                        size_t size) {
    CHECK("fmi2SerializeFMUstate", ANY_MODE);
    if (null_argument(c, function_, "FMUstate", state) ||
        null_argument(c, function_, "serializedState", serializedState))
        return fmi2Error;
    StateBox *box = own_box(c, function_, state);
    if (!box) REFUSE();
    ENTER()
    char *data;
    Py_ssize_t length;
    PyObject *bytes = serialized(c, box);
    if (!bytes || py.PyBytes_AsStringAndSize(bytes, &data, &length) != 0) {
        status_ = report_exception(c, function_);
        goto leave_;
    }
    size_t total = sizeof(SerialHeader) + sizeof(uint32_t) + (size_t)length;
    if (size != total) {
        char message[300];
        snprintf(message, sizeof message, "size = %lu: the serialized state has %lu bytes", (unsigned long)size,
                 (unsigned long)total);
        refuse_call(c, function_, message);
        status_ = fmi2Error;
        goto leave_;
    }
    SerialHeader header;
    uint32_t mode = (uint32_t)box->mode;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, SERIAL_MAGIC, sizeof header.magic);
    header.version = SERIAL_VERSION;
    header.runtime = RUNTIME_PYTHON;
    header.size = sizeof mode + (uint64_t)length;
    snprintf(header.guid, sizeof header.guid, "%s", c->guid);
    memcpy(serializedState, &header, sizeof header);
    memcpy(serializedState + sizeof header, &mode, sizeof mode);
    memcpy(serializedState + sizeof header + sizeof mode, data, (size_t)length);
    header.crc = crc32_of(0, (const unsigned char *)serializedState, size);
    memcpy(serializedState, &header, sizeof header);
    drain_log(c);
    LEAVE()
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                          fmi2FMUstate *state) {
    CHECK("fmi2DeSerializeFMUstate", ANY_MODE);
    if (null_argument(c, function_, "FMUstate", state) ||
        null_array(c, function_, "serializedState", serializedState, "size", size))
        return fmi2Error;
    /* the header's checks, in the native runtime's order and words */
    SerialHeader header;
    char detail[300], message[500];
    const char *problem = NULL;
    uint32_t mode = 0;
    const unsigned char *payload = (const unsigned char *)serializedState + sizeof header;
    if (size < sizeof header) {
        snprintf(detail, sizeof detail, "%lu bytes are fewer than its %lu-byte header", (unsigned long)size,
                 (unsigned long)sizeof header);
        problem = detail;
    } else {
        memcpy(&header, serializedState, sizeof header);
        if (memcmp(header.magic, SERIAL_MAGIC, sizeof header.magic) != 0) {
            problem = "it has no ftc-fmu state header";
        } else if (header.version != SERIAL_VERSION) {
            snprintf(detail, sizeof detail, "format version %lu, this FMU reads version %u",
                     (unsigned long)header.version, SERIAL_VERSION);
            problem = detail;
        } else if (header.size != size - sizeof header) {
            snprintf(detail, sizeof detail, "%lu bytes, its header says %llu", (unsigned long)size,
                     (unsigned long long)header.size + sizeof header);
            problem = detail;
        } else {
            uint32_t crc = header.crc;
            header.crc = 0;
            if (crc32_of(crc32_of(0, (const unsigned char *)&header, sizeof header), payload, size - sizeof header)
                != crc)
                problem = "its checksum does not match (the bytes were changed or damaged)";
            else if (header.runtime != RUNTIME_PYTHON || strncmp(header.guid, c->guid, sizeof header.guid) != 0)
                problem = "it was written by another FMU";
            else if (header.size < sizeof mode)
                problem = "its fields are not those of this FMU's state";
            else {
                memcpy(&mode, payload, sizeof mode);
                if (mode >= N_MODES) problem = "its fields are not those of this FMU's state";
            }
        }
    }
    if (problem) {
        snprintf(message, sizeof message, "not a serialized state of this FMU: %s", problem);
        refuse_call(c, function_, message);
        REFUSE();
    }
    StateBox *box = NULL;
    if (*state) {
        box = own_box(c, function_, *state);
        if (!box) REFUSE();
    }
    ENTER()
    PyObject *bytes = py.PyBytes_FromStringAndSize((const char *)payload + sizeof mode,
                                                   (Py_ssize_t)(size - sizeof header - sizeof mode));
    PyObject *result = bytes ? call(c->state_from_bytes, &bytes, 1) : NULL;
    decref(bytes);
    if (!result) { status_ = report_exception(c, function_); goto leave_; }
    if (!box) {
        box = new_box(c);
        if (!box) { decref(result); log_message(c, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
                    status_ = fmi2Error; goto leave_; }
    } else {
        if (box->object == c->serialized_state) forget_serialized(c);
        decref(box->object);
    }
    box->object = result;
    box->mode = (int)mode;
    *state = box;
    drain_log(c);
    LEAVE()
}

/* ---------------------------------------------------------------- not provided */
static fmi2Status not_provided(fmi2Component component, const char *function, const char *why) {
    CHECK(function, ANY_MODE);
    char message[300];
    snprintf(message, sizeof message, "not provided (%s)", why);
    refuse_call(c, function, message);
    REFUSE();
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                               size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                               size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return not_provided(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                              const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component component) {
    CHECK("fmi2CancelStep", ANY_MODE);
    refuse_call(c, function_, "no step is in progress (fmi2DoStep never returns fmi2Pending)");
    REFUSE();
}

/* The status inquiries, as the native FMUs answer them: fmi2Discard for what this FMU never has
 * (an asynchronous step, a discarded step); the last successful time and "not terminated". */
EXPORT fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    CHECK("fmi2GetStatus", MODES_STATUS);
    if (null_argument(c, function_, "value", value)) return fmi2Error;
    return fmi2Discard;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    CHECK("fmi2GetRealStatus", MODES_STATUS);
    if (null_argument(c, function_, "value", value)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    ENTER()
    PyObject *block = py.PyObject_GetAttrString(c->slave, "block");
    PyObject *time = block ? py.PyObject_GetAttrString(block, "time") : NULL;
    double t = time ? py.PyFloat_AsDouble(time) : -1.0;
    if (!time || (t == -1.0 && py.PyErr_Occurred())) status_ = report_exception(c, function_);
    else *value = t;
    decref(time);
    decref(block);
    LEAVE()
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    CHECK("fmi2GetIntegerStatus", MODES_STATUS);
    if (null_argument(c, function_, "value", value)) return fmi2Error;
    return fmi2Discard;
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK("fmi2GetBooleanStatus", MODES_STATUS);
    if (null_argument(c, function_, "value", value)) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    CHECK("fmi2GetStringStatus", MODES_STATUS);
    if (null_argument(c, function_, "value", value)) return fmi2Error;
    return fmi2Discard;
}

/* ---------------------------------------------------------------- stepping */
EXPORT fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                             fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK("fmi2DoStep", M_STEP);
    ENTER()
    PyObject *args[2] = {py.PyFloat_FromDouble(currentCommunicationPoint), py.PyFloat_FromDouble(communicationStepSize)};
    PyObject *result = (args[0] && args[1]) ? call(c->do_step, args, 2) : NULL;
    decref(args[0]);
    decref(args[1]);
    status_ = status_of(c, result, function_);
    LEAVE()
}
