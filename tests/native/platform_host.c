/*
 * platform_host.c: drives one FMI 2.0 co-simulation FMU's binary over a run and writes every
 * output of every step to a file, bit for bit, so that the same run on two platforms (linux64
 * natively, win64 under Wine) can be compared byte for byte (tests/test_platforms.py).
 *
 * Compiled by gcc for Linux (dlopen) and by MinGW-w64 for Windows (LoadLibrary). It calls no
 * math function and parses no decimal number: every double of the plan is given as the hex of
 * its bits, the inputs of step k are computed with + - * / only, so the host itself computes the
 * same on both platforms.
 *
 *   platform_host PLAN OUTPUT
 *
 * PLAN is a text file of lines (doubles as 16 hex digits of their IEEE bits):
 *   library <path of the shared library>
 *   guid <GUID>
 *   resources <resource location URI>
 *   control <x87 control word, hex, e.g. 027F as an MSVC-built host sets it; 0 leaves it>
 *   step <h bits>
 *   steps <n>
 *   input <value reference> <start bits> <amplitude bits> <period in steps>
 *   output <value reference>
 * The input of step k is start + amplitude * w(k), w a triangle wave of the period in [-1, 1].
 *
 * OUTPUT is binary: a header of 4 uint32 (magic 0x46544348, the x87 control word read back
 * after the run, the number of outputs, the number of steps completed), then per completed step
 * the doStep status (as a double) and the outputs' doubles.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_handle;
static library_handle open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_handle library, const char *name) { return (void *)GetProcAddress(library, name); }
#else
#include <dlfcn.h>
typedef void *library_handle;
static library_handle open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_handle library, const char *name) { return dlsym(library, name); }
#endif

#include "fmi2Functions.h"

#define MAX_SIGNALS 64

typedef struct {
    char library[4096], guid[4096], resources[4096];
    unsigned control;
    double h;
    long steps;
    int n_inputs, n_outputs;
    fmi2ValueReference input_vr[MAX_SIGNALS], output_vr[MAX_SIGNALS];
    double input_start[MAX_SIGNALS], input_amplitude[MAX_SIGNALS];
    long input_period[MAX_SIGNALS];
} plan;

static double from_bits(const char *hex)
{
    uint64_t bits = strtoull(hex, NULL, 16);
    double value;
    memcpy(&value, &bits, sizeof value);
    return value;
}

static int read_plan(const char *path, plan *p)
{
    char line[8192], key[32], a[4096], b[64], c[64], d[64];
    FILE *file = fopen(path, "r");
    if (file == NULL) return 0;
    memset(p, 0, sizeof *p);
    while (fgets(line, sizeof line, file) != NULL) {
        int n = sscanf(line, "%31s %4095s %63s %63s %63s", key, a, b, c, d);
        if (n < 2) continue;
        if (strcmp(key, "library") == 0) snprintf(p->library, sizeof p->library, "%s", a);
        else if (strcmp(key, "guid") == 0) snprintf(p->guid, sizeof p->guid, "%s", a);
        else if (strcmp(key, "resources") == 0) snprintf(p->resources, sizeof p->resources, "%s", a);
        else if (strcmp(key, "control") == 0) p->control = (unsigned)strtoul(a, NULL, 16);
        else if (strcmp(key, "step") == 0) p->h = from_bits(a);
        else if (strcmp(key, "steps") == 0) p->steps = strtol(a, NULL, 10);
        else if (strcmp(key, "input") == 0 && n == 5 && p->n_inputs < MAX_SIGNALS) {
            p->input_vr[p->n_inputs] = (fmi2ValueReference)strtoul(a, NULL, 10);
            p->input_start[p->n_inputs] = from_bits(b);
            p->input_amplitude[p->n_inputs] = from_bits(c);
            p->input_period[p->n_inputs] = strtol(d, NULL, 10);
            p->n_inputs++;
        } else if (strcmp(key, "output") == 0 && p->n_outputs < MAX_SIGNALS) {
            p->output_vr[p->n_outputs++] = (fmi2ValueReference)strtoul(a, NULL, 10);
        }
    }
    fclose(file);
    return p->library[0] != 0 && p->steps > 0;
}

/* A triangle wave in [-1, 1] of the period (steps), with + - * / only. */
static double triangle(long k, long period)
{
    long phase = k % period;
    double x = (double)phase / (double)period;   /* [0, 1) */
    return x < 0.5 ? 4.0 * x - 1.0 : 3.0 - 4.0 * x;
}

static unsigned x87_control_word(void)
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    unsigned short word;
    __asm__ volatile("fnstcw %0" : "=m"(word));
    return word;
#else
    return 0;
#endif
}

static void set_x87_control_word(unsigned control)
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    unsigned short word = (unsigned short)control;
    if (control != 0) __asm__ volatile("fldcw %0" : : "m"(word));
#else
    (void)control;
#endif
}

static void logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)environment;
    fprintf(stderr, "[%s] %d %s: %s\n", instance, (int)status, category, message);
}

#define LOAD(name) \
    name##TYPE *name = (name##TYPE *)symbol(library, #name); \
    if (name == NULL) { fprintf(stderr, "no %s in %s\n", #name, p.library); return 3; }

int main(int argc, char **argv)
{
    static plan p;
    library_handle library;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component instance;
    FILE *out;
    uint32_t header[4];
    double values[MAX_SIGNALS + 1];
    long k, completed = 0;
    int i;
    fmi2Status status;

    if (argc != 3 || !read_plan(argv[1], &p)) {
        fprintf(stderr, "usage: platform_host PLAN OUTPUT (a readable plan with a library and steps)\n");
        return 2;
    }
    set_x87_control_word(p.control);
    library = open_library(p.library);
    if (library == NULL) {
        fprintf(stderr, "cannot load %s\n", p.library);
        return 3;
    }
    {
        LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
        LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
        LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
        out = fopen(argv[2], "wb");
        if (out == NULL) return 4;
        header[0] = 0x46544348u;
        header[1] = 0;
        header[2] = (uint32_t)p.n_outputs;
        header[3] = 0;
        fwrite(header, sizeof header, 1, out);
        instance = fmi2Instantiate("platform_host", fmi2CoSimulation, p.guid, p.resources, &callbacks,
                                   fmi2False, fmi2False);
        if (instance == NULL) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 5;
        }
        if (fmi2SetupExperiment(instance, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
            fmi2EnterInitializationMode(instance) > fmi2Warning ||
            fmi2ExitInitializationMode(instance) > fmi2Warning) {
            fprintf(stderr, "initialization failed\n");
            return 6;
        }
        for (k = 0; k < p.steps; ++k) {
            for (i = 0; i < p.n_inputs; ++i) {
                double u = p.input_start[i] + p.input_amplitude[i] * triangle(k, p.input_period[i]);
                fmi2SetReal(instance, &p.input_vr[i], 1, &u);
            }
            status = fmi2DoStep(instance, (double)k * p.h, p.h, fmi2True);
            values[0] = (double)status;
            if (p.n_outputs > 0) fmi2GetReal(instance, p.output_vr, (size_t)p.n_outputs, values + 1);
            fwrite(values, sizeof(double), (size_t)p.n_outputs + 1, out);
            ++completed;
            if (status > fmi2Warning) break;
        }
        fmi2Terminate(instance);
        fmi2FreeInstance(instance);
        header[1] = x87_control_word();
        header[3] = (uint32_t)completed;
        fseek(out, 0, SEEK_SET);
        fwrite(header, sizeof header, 1, out);
        fclose(out);
    }
    return 0;
}
