/* fmu_host: the smallest FMI importer, in plain C, for checking that an FMU's binary works in
   any C host (runner/crosscheck/chost.py compiles and runs it; `kaxan validate` and the tests use it).

   It loads the binary with dlopen(RTLD_NOW) (LoadLibrary on Windows) in a process that has not
   loaded libm (it links no libm and calls no math function; on Linux it checks /proc/self/maps
   before loading), resolves every function it calls, instantiates a co-simulation instance,
   sets start values, initialises, takes N steps through the plain FMI C API and prints the
   outputs with 17 significant digits. With --state it also checks the FMU state functions:
   save at the middle step, step to the end, restore, step to the end again (the outputs must be
   bit-identical), then serialize the saved state, restore it into a second instance and step
   that one to the end (bit-identical again).

   usage: fmu_host BINARY 2|3 GUID STEP_SIZE STEPS [--real VR=X] [--int VR=N] [--bool VR=0|1] [--out VR]
                   [--tolerance TOL] [--name NAME] [--resources URI_OR_PATH] [--log] [--state]
   Output lines: "libm-before-load no", "out VR VALUE", "log INSTANCE STATUS CATEGORY: TEXT",
   "state identical N" ...; exit status 0 when every call succeeded. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char* path) { return LoadLibraryA(path); }
static void* symbol(Library lib, const char* name) { return (void*)GetProcAddress(lib, name); }
static const char* load_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
typedef void* Library;
static Library open_library(const char* path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void* symbol(Library lib, const char* name) { return dlsym(lib, name); }
static const char* load_error(void) { return dlerror(); }
#endif

#define MAX_VALUES 256

typedef struct { unsigned vr; double value; } RealStart;
typedef struct { unsigned vr; int value; } BoolStart;

static struct {
    const char* binary; int fmi; const char* guid; double step; long steps;
    double tolerance; int tolerance_defined; const char* name; int logging; int state;
    const char* resources;   /* fmi2: the resources folder's URI; fmi3: its path ("": none) */
    RealStart reals[MAX_VALUES]; int nreals;
    BoolStart bools[MAX_VALUES]; int nbools;
    BoolStart ints[MAX_VALUES]; int nints;
    unsigned outs[MAX_VALUES]; int nouts;
} opt;

static Library library;
static int failures;

static void* need(const char* name) {
    void* f = symbol(library, name);
    if (!f) { printf("missing-symbol %s\n", name); fflush(stdout); exit(3); }
    return f;
}

static const char* status_name(int status) {
    static const char* names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return status >= 0 && status <= 5 ? names[status] : "?";
}

static int check(const char* call, int status) {
    if (status != 0) { printf("fail %s %s\n", call, status_name(status)); failures++; }
    return status == 0;
}

/* ---- FMI 2.0 ------------------------------------------------------------------------- */
static void log2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                 fmi2String message, ...) {
    (void)env;
    char text[2048];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    printf("log %s %s %s: %s\n", instance ? instance : "(null)", status_name(status), category ? category : "(null)", text);
    fflush(stdout);
}

static struct {
    fmi2InstantiateTYPE* instantiate; fmi2FreeInstanceTYPE* free_instance; fmi2SetupExperimentTYPE* setup;
    fmi2EnterInitializationModeTYPE* enter; fmi2ExitInitializationModeTYPE* exit_init; fmi2SetRealTYPE* set_real;
    fmi2SetIntegerTYPE* set_integer; fmi2SetBooleanTYPE* set_boolean; fmi2GetRealTYPE* get_real; fmi2DoStepTYPE* do_step; fmi2TerminateTYPE* terminate;
    fmi2GetFMUstateTYPE* get_state; fmi2SetFMUstateTYPE* set_state; fmi2FreeFMUstateTYPE* free_state;
    fmi2SerializedFMUstateSizeTYPE* state_size; fmi2SerializeFMUstateTYPE* serialize; fmi2DeSerializeFMUstateTYPE* deserialize;
} f2;

static fmi2Component start2(const char* name, fmi2CallbackFunctions* callbacks) {
    fmi2Component c = f2.instantiate(name, fmi2CoSimulation, opt.guid, opt.resources, callbacks, fmi2False, opt.logging);
    if (!c) { printf("fail fmi2Instantiate NULL\n"); failures++; return NULL; }
    if (!check("fmi2SetupExperiment", f2.setup(c, opt.tolerance_defined, opt.tolerance, 0.0, fmi2False, 0.0))) return c;
    for (int k = 0; k < opt.nreals; ++k) {
        fmi2ValueReference vr = opt.reals[k].vr; fmi2Real value = opt.reals[k].value;
        check("fmi2SetReal", f2.set_real(c, &vr, 1, &value));
    }
    for (int k = 0; k < opt.nbools; ++k) {
        fmi2ValueReference vr = opt.bools[k].vr; fmi2Boolean value = opt.bools[k].value;
        check("fmi2SetBoolean", f2.set_boolean(c, &vr, 1, &value));
    }
    for (int k = 0; k < opt.nints; ++k) {
        fmi2ValueReference vr = opt.ints[k].vr; fmi2Integer value = opt.ints[k].value;
        check("fmi2SetInteger", f2.set_integer(c, &vr, 1, &value));
    }
    check("fmi2EnterInitializationMode", f2.enter(c));
    check("fmi2ExitInitializationMode", f2.exit_init(c));
    return c;
}

/* Steps from step `first` to opt.steps; the outputs after the last step go to out[]. */
static int run2(fmi2Component c, long first, double out[]) {
    for (long k = first; k < opt.steps; ++k)
        if (!check("fmi2DoStep", f2.do_step(c, k * opt.step, opt.step, fmi2True))) {
            printf("failed-step %ld\n", k + 1);
            return 0;
        }
    fmi2ValueReference vrs[MAX_VALUES];
    for (int k = 0; k < opt.nouts; ++k) vrs[k] = opt.outs[k];
    return check("fmi2GetReal", f2.get_real(c, vrs, (size_t)opt.nouts, out));
}

static int identical(const double a[], const double b[], int n) { return memcmp(a, b, sizeof(double) * (size_t)n) == 0; }

static int main2(void) {
    f2.instantiate = need("fmi2Instantiate"); f2.free_instance = need("fmi2FreeInstance");
    f2.setup = need("fmi2SetupExperiment"); f2.enter = need("fmi2EnterInitializationMode");
    f2.exit_init = need("fmi2ExitInitializationMode"); f2.set_real = need("fmi2SetReal");
    f2.set_boolean = need("fmi2SetBoolean"); f2.get_real = need("fmi2GetReal"); f2.do_step = need("fmi2DoStep");
    f2.set_integer = need("fmi2SetInteger");
    f2.terminate = need("fmi2Terminate");
    fmi2CallbackFunctions callbacks = {log2, calloc, free, NULL, NULL};
    fmi2Component c = start2(opt.name, &callbacks);
    if (!c) return 1;
    double out[MAX_VALUES];
    if (!opt.state) {
        if (run2(c, 0, out))
            for (int k = 0; k < opt.nouts; ++k) printf("out %u %.17g\n", opt.outs[k], out[k]);
    } else {
        f2.get_state = need("fmi2GetFMUstate"); f2.set_state = need("fmi2SetFMUstate");
        f2.free_state = need("fmi2FreeFMUstate"); f2.state_size = need("fmi2SerializedFMUstateSize");
        f2.serialize = need("fmi2SerializeFMUstate"); f2.deserialize = need("fmi2DeSerializeFMUstate");
        long middle = opt.steps / 2;
        double first[MAX_VALUES], again[MAX_VALUES], restored[MAX_VALUES];
        fmi2FMUstate saved = NULL, copy = NULL;
        opt.steps = middle; run2(c, 0, out); opt.steps = 2 * middle;
        check("fmi2GetFMUstate", f2.get_state(c, &saved));
        run2(c, middle, first);
        check("fmi2SetFMUstate", f2.set_state(c, saved));
        run2(c, middle, again);
        printf("state %s %d\n", identical(first, again, opt.nouts) ? "identical" : "different", opt.nouts);
        size_t size = 0;
        check("fmi2SerializedFMUstateSize", f2.state_size(c, saved, &size));
        fmi2Byte* bytes = malloc(size ? size : 1);
        check("fmi2SerializeFMUstate", f2.serialize(c, saved, bytes, size));
        fmi2Component other = start2("second", &callbacks);
        if (other) {
            check("fmi2DeSerializeFMUstate", f2.deserialize(other, bytes, size, &copy));
            check("fmi2SetFMUstate", f2.set_state(other, copy));
            run2(other, middle, restored);
            printf("serialized %s %lu\n", identical(first, restored, opt.nouts) ? "identical" : "different", (unsigned long)size);
            check("fmi2FreeFMUstate", f2.free_state(other, &copy));
            f2.terminate(other); f2.free_instance(other);
        }
        free(bytes);
        check("fmi2FreeFMUstate", f2.free_state(c, &saved));
        for (int k = 0; k < opt.nouts; ++k) printf("out %u %.17g\n", opt.outs[k], first[k]);
    }
    check("fmi2Terminate", f2.terminate(c));
    f2.free_instance(c);
    return failures ? 1 : 0;
}

/* ---- FMI 3.0 ------------------------------------------------------------------------- */
static void log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    printf("log %s %s %s: %s\n", env ? (const char*)env : "(null)", status_name(status), category ? category : "(null)",
           message ? message : "");
    fflush(stdout);
}

static struct {
    fmi3InstantiateCoSimulationTYPE* instantiate; fmi3FreeInstanceTYPE* free_instance;
    fmi3EnterInitializationModeTYPE* enter; fmi3ExitInitializationModeTYPE* exit_init; fmi3SetFloat64TYPE* set_real;
    fmi3SetInt32TYPE* set_integer; fmi3SetBooleanTYPE* set_boolean; fmi3GetFloat64TYPE* get_real; fmi3DoStepTYPE* do_step; fmi3TerminateTYPE* terminate;
    fmi3GetFMUStateTYPE* get_state; fmi3SetFMUStateTYPE* set_state; fmi3FreeFMUStateTYPE* free_state;
    fmi3SerializedFMUStateSizeTYPE* state_size; fmi3SerializeFMUStateTYPE* serialize; fmi3DeserializeFMUStateTYPE* deserialize;
} f3;

static fmi3Instance start3(const char* name) {
    fmi3Instance c = f3.instantiate(name, opt.guid, opt.resources, fmi3False, opt.logging ? fmi3True : fmi3False, fmi3False, fmi3False,
                                    NULL, 0, (fmi3InstanceEnvironment)name, log3, NULL);
    if (!c) { printf("fail fmi3InstantiateCoSimulation NULL\n"); failures++; return NULL; }
    for (int k = 0; k < opt.nreals; ++k) {
        fmi3ValueReference vr = opt.reals[k].vr; fmi3Float64 value = opt.reals[k].value;
        check("fmi3SetFloat64", f3.set_real(c, &vr, 1, &value, 1));
    }
    for (int k = 0; k < opt.nbools; ++k) {
        fmi3ValueReference vr = opt.bools[k].vr; fmi3Boolean value = opt.bools[k].value ? fmi3True : fmi3False;
        check("fmi3SetBoolean", f3.set_boolean(c, &vr, 1, &value, 1));
    }
    for (int k = 0; k < opt.nints; ++k) {
        fmi3ValueReference vr = opt.ints[k].vr; fmi3Int32 value = opt.ints[k].value;
        check("fmi3SetInt32", f3.set_integer(c, &vr, 1, &value, 1));
    }
    check("fmi3EnterInitializationMode", f3.enter(c, opt.tolerance_defined ? fmi3True : fmi3False, opt.tolerance, 0.0, fmi3False, 0.0));
    check("fmi3ExitInitializationMode", f3.exit_init(c));
    return c;
}

static int run3(fmi3Instance c, long first, double out[]) {
    for (long k = first; k < opt.steps; ++k) {
        fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False; fmi3Float64 last = 0.0;
        if (!check("fmi3DoStep", f3.do_step(c, k * opt.step, opt.step, fmi3True, &event, &terminate, &early, &last))) {
            printf("failed-step %ld\n", k + 1);
            return 0;
        }
    }
    fmi3ValueReference vrs[MAX_VALUES];
    for (int k = 0; k < opt.nouts; ++k) vrs[k] = opt.outs[k];
    return check("fmi3GetFloat64", f3.get_real(c, vrs, (size_t)opt.nouts, out, (size_t)opt.nouts));
}

static int main3(void) {
    f3.instantiate = need("fmi3InstantiateCoSimulation"); f3.free_instance = need("fmi3FreeInstance");
    f3.enter = need("fmi3EnterInitializationMode"); f3.exit_init = need("fmi3ExitInitializationMode");
    f3.set_real = need("fmi3SetFloat64"); f3.set_boolean = need("fmi3SetBoolean"); f3.get_real = need("fmi3GetFloat64");
    f3.set_integer = need("fmi3SetInt32");
    f3.do_step = need("fmi3DoStep"); f3.terminate = need("fmi3Terminate");
    fmi3Instance c = start3(opt.name);
    if (!c) return 1;
    double out[MAX_VALUES];
    if (!opt.state) {
        if (run3(c, 0, out))
            for (int k = 0; k < opt.nouts; ++k) printf("out %u %.17g\n", opt.outs[k], out[k]);
    } else {
        f3.get_state = need("fmi3GetFMUState"); f3.set_state = need("fmi3SetFMUState");
        f3.free_state = need("fmi3FreeFMUState"); f3.state_size = need("fmi3SerializedFMUStateSize");
        f3.serialize = need("fmi3SerializeFMUState"); f3.deserialize = need("fmi3DeserializeFMUState");
        long middle = opt.steps / 2;
        double first[MAX_VALUES], again[MAX_VALUES], restored[MAX_VALUES];
        fmi3FMUState saved = NULL, copy = NULL;
        opt.steps = middle; run3(c, 0, out); opt.steps = 2 * middle;
        check("fmi3GetFMUState", f3.get_state(c, &saved));
        run3(c, middle, first);
        check("fmi3SetFMUState", f3.set_state(c, saved));
        run3(c, middle, again);
        printf("state %s %d\n", identical(first, again, opt.nouts) ? "identical" : "different", opt.nouts);
        size_t size = 0;
        check("fmi3SerializedFMUStateSize", f3.state_size(c, saved, &size));
        fmi3Byte* bytes = malloc(size ? size : 1);
        check("fmi3SerializeFMUState", f3.serialize(c, saved, bytes, size));
        fmi3Instance other = start3("second");
        if (other) {
            check("fmi3DeserializeFMUState", f3.deserialize(other, bytes, size, &copy));
            check("fmi3SetFMUState", f3.set_state(other, copy));
            run3(other, middle, restored);
            printf("serialized %s %lu\n", identical(first, restored, opt.nouts) ? "identical" : "different", (unsigned long)size);
            check("fmi3FreeFMUState", f3.free_state(other, &copy));
            f3.terminate(other); f3.free_instance(other);
        }
        free(bytes);
        check("fmi3FreeFMUState", f3.free_state(c, &saved));
        for (int k = 0; k < opt.nouts; ++k) printf("out %u %.17g\n", opt.outs[k], first[k]);
    }
    check("fmi3Terminate", f3.terminate(c));
    f3.free_instance(c);
    return failures ? 1 : 0;
}

/* ---- command line ---------------------------------------------------------------------- */
static int libm_loaded(void) {
#ifdef _WIN32
    return -1;   /* no libm on Windows: the C runtime carries the math functions */
#else
    FILE* maps = fopen("/proc/self/maps", "r");
    if (!maps) return -1;
    char line[4096]; int found = 0;
    while (fgets(line, sizeof line, maps))
        if (strstr(line, "/libm.so") || strstr(line, "/libm-")) found = 1;
    fclose(maps);
    return found;
#endif
}

static void usage(void) {
    fprintf(stderr, "usage: fmu_host BINARY 2|3 GUID STEP_SIZE STEPS [--real VR=X] [--int VR=N] [--bool VR=0|1] [--out VR] "
                    "[--tolerance TOL] [--name NAME] [--resources URI_OR_PATH] [--log] [--state]\n");
    exit(2);
}

int main(int argc, char** argv) {
    if (argc < 6) usage();
    opt.binary = argv[1]; opt.fmi = atoi(argv[2]); opt.guid = argv[3];
    opt.step = strtod(argv[4], NULL); opt.steps = strtol(argv[5], NULL, 10); opt.name = "host"; opt.resources = "";
    if ((opt.fmi != 2 && opt.fmi != 3) || !(opt.step > 0.0) || opt.steps < 0) usage();
    for (int k = 6; k < argc; ++k) {
        const char* a = argv[k];
        if (!strcmp(a, "--log")) opt.logging = 1;
        else if (!strcmp(a, "--state")) opt.state = 1;
        else if (k + 1 >= argc) usage();
        else if (!strcmp(a, "--name")) opt.name = argv[++k];
        else if (!strcmp(a, "--resources")) opt.resources = argv[++k];
        else if (!strcmp(a, "--tolerance")) { opt.tolerance = strtod(argv[++k], NULL); opt.tolerance_defined = 1; }
        else if (!strcmp(a, "--out") && opt.nouts < MAX_VALUES) opt.outs[opt.nouts++] = (unsigned)strtoul(argv[++k], NULL, 10);
        else if (!strcmp(a, "--real") && opt.nreals < MAX_VALUES) {
            char* end; const char* spec = argv[++k];
            opt.reals[opt.nreals].vr = (unsigned)strtoul(spec, &end, 10);
            if (*end != '=') usage();
            opt.reals[opt.nreals++].value = strtod(end + 1, NULL);
        } else if (!strcmp(a, "--int") && opt.nints < MAX_VALUES) {
            char* end; const char* spec = argv[++k];
            opt.ints[opt.nints].vr = (unsigned)strtoul(spec, &end, 10);
            if (*end != '=') usage();
            opt.ints[opt.nints++].value = atoi(end + 1);
        } else if (!strcmp(a, "--bool") && opt.nbools < MAX_VALUES) {
            char* end; const char* spec = argv[++k];
            opt.bools[opt.nbools].vr = (unsigned)strtoul(spec, &end, 10);
            if (*end != '=') usage();
            opt.bools[opt.nbools++].value = atoi(end + 1);
        } else usage();
    }
    int before = libm_loaded();
    printf("libm-before-load %s\n", before < 0 ? "n/a" : before ? "yes" : "no");
    library = open_library(opt.binary);
    if (!library) { printf("load-failed %s\n", load_error()); return 4; }
    int after = libm_loaded();
    printf("loaded %s (libm after load: %s)\n", opt.binary, after < 0 ? "n/a" : after ? "yes" : "no");
    fflush(stdout);
    int status = opt.fmi == 2 ? main2() : main3();
    printf("failures %d\n", failures);
    return status;
}
