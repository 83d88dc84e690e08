/* fmu_bench: the time of an FMU's calls in a plain C host (`kaxan bench` compiles and runs it
   through runner/crosscheck/chost.py), without any interpreter around them.

   It loads the binary with dlopen (LoadLibrary on Windows), instantiates a co-simulation
   instance, sets the start values, initialises and then times ROUNDS rounds of STEPS steps
   each, in two loops: fmi*DoStep alone, and the runner's step (set the --in Reals and --inb
   Booleans, fmi*DoStep, get the --out Reals). Both loops continue the same trajectory. With
   --paced N (POSIX) it then takes N more runner steps in real time, each after a sleep of
   STEP_SIZE as a real-time loop does, and times their CPU (the thread's clock): what the FMU
   costs when every step starts with the caches another process left.

   usage: fmu_bench BINARY 2|3 GUID STEP_SIZE STEPS ROUNDS [--real VR=X] [--bool VR=0|1]
                    [--in VR=X] [--inb VR=0|1] [--out VR] [--tolerance TOL] [--paced N]
   Output: "dostep_ns MIN MEDIAN", "io_ns MIN MEDIAN" (nanoseconds per step over the rounds),
   with --paced "paced_ns MEAN MEDIAN" (CPU nanoseconds per paced step), "out VR VALUE" after
   the last step; exit status 0 when every call succeeded. */
#define _POSIX_C_SOURCE 200809L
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
static double now_ns(void) {
    LARGE_INTEGER f, c; QueryPerformanceFrequency(&f); QueryPerformanceCounter(&c);
    return 1e9 * (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
#include <time.h>
typedef void* Library;
static Library open_library(const char* path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void* symbol(Library lib, const char* name) { return dlsym(lib, name); }
static double now_ns(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return 1e9 * (double)t.tv_sec + (double)t.tv_nsec; }
static double cpu_ns(void) { struct timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); return 1e9 * (double)t.tv_sec + (double)t.tv_nsec; }
static void pause_for(double seconds) {
    struct timespec t = {(time_t)seconds, (long)((seconds - (double)(time_t)seconds) * 1e9)};
    nanosleep(&t, NULL);
}
#define HAVE_PACED 1
#endif

#define MAX_VALUES 256
#define MAX_ROUNDS 1000

typedef struct { unsigned vr[MAX_VALUES]; double value[MAX_VALUES]; int n; } Values;

static struct {
    int fmi; const char* guid; double step; long steps; int rounds;
    double tolerance; int tolerance_defined;
    Values reals, bools, in_reals, in_bools; unsigned outs[MAX_VALUES]; int nouts;
    long paced;
} opt;

static Library library;

static void* need(const char* name) {
    void* f = symbol(library, name);
    if (!f) { printf("missing-symbol %s\n", name); exit(3); }
    return f;
}

static void fail(const char* call, int status, long k) { printf("fail %s %d at step %ld\n", call, status, k); exit(1); }

static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                 fmi2String message, ...) {
    (void)env; (void)instance; (void)status;
    printf("log %s: %s\n", category ? category : "", message ? message : "");
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)status;
    printf("log %s: %s\n", category ? category : "", message ? message : "");
}

static int by_value(const void* a, const void* b) {
    const double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

static void report(const char* what, double ns[], int rounds) {
    qsort(ns, (size_t)rounds, sizeof ns[0], by_value);
    printf("%s %.1f %.1f\n", what, ns[0], ns[rounds / 2]);
}

/* The two timed loops for either FMI version, through these callbacks. */
typedef struct {
    int (*do_step)(void* c, double t, double h);
    int (*set_inputs)(void* c);
    int (*get_outputs)(void* c, double out[]);
    void* c;
} Calls;

static void run(Calls* calls) {
    static double dostep[MAX_ROUNDS], io[MAX_ROUNDS];
    double out[MAX_VALUES];
    long k = 0;
    int status;
    for (int r = 0; r < opt.rounds; ++r) {
        double t0 = now_ns();
        for (long j = 0; j < opt.steps; ++j, ++k)
            if ((status = calls->do_step(calls->c, (double)k * opt.step, opt.step)) > 1) fail("DoStep", status, k);
        dostep[r] = (now_ns() - t0) / (double)opt.steps;
        t0 = now_ns();
        for (long j = 0; j < opt.steps; ++j, ++k) {
            if ((status = calls->set_inputs(calls->c)) > 1) fail("Set", status, k);
            if ((status = calls->do_step(calls->c, (double)k * opt.step, opt.step)) > 1) fail("DoStep", status, k);
            if ((status = calls->get_outputs(calls->c, out)) > 1) fail("Get", status, k);
        }
        io[r] = (now_ns() - t0) / (double)opt.steps;
    }
    report("dostep_ns", dostep, opt.rounds);
    report("io_ns", io, opt.rounds);
#ifdef HAVE_PACED
    if (opt.paced > 0) {
        double* cpu = malloc((size_t)opt.paced * sizeof *cpu), total = 0.0;
        if (!cpu) fail("malloc", 3, k);
        for (long j = 0; j < opt.paced; ++j, ++k) {
            pause_for(opt.step);
            const double c0 = cpu_ns();
            if ((status = calls->set_inputs(calls->c)) > 1) fail("Set", status, k);
            if ((status = calls->do_step(calls->c, (double)k * opt.step, opt.step)) > 1) fail("DoStep", status, k);
            if ((status = calls->get_outputs(calls->c, out)) > 1) fail("Get", status, k);
            total += cpu[j] = cpu_ns() - c0;
        }
        qsort(cpu, (size_t)opt.paced, sizeof cpu[0], by_value);
        printf("paced_ns %.1f %.1f\n", total / (double)opt.paced, cpu[opt.paced / 2]);
        free(cpu);
    }
#endif
    if (calls->get_outputs(calls->c, out) > 1) fail("Get", 3, k);
    for (int j = 0; j < opt.nouts; ++j) printf("out %u %.17g\n", opt.outs[j], out[j]);
}

/* ---- FMI 2.0 ---- */
static fmi2DoStepTYPE* do_step2; static fmi2SetRealTYPE* set_real2; static fmi2SetBooleanTYPE* set_bool2;
static fmi2GetRealTYPE* get_real2;
static fmi2Boolean in_bools2[MAX_VALUES];
static int step2(void* c, double t, double h) { return do_step2(c, t, h, fmi2True); }
static int inputs2(void* c) {
    int s = opt.in_reals.n ? set_real2(c, opt.in_reals.vr, (size_t)opt.in_reals.n, opt.in_reals.value) : 0;
    if (s > 1) return s;
    return opt.in_bools.n ? set_bool2(c, opt.in_bools.vr, (size_t)opt.in_bools.n, in_bools2) : 0;
}
static int outputs2(void* c, double out[]) { return get_real2(c, opt.outs, (size_t)opt.nouts, out); }

static void main2(void) {
    fmi2InstantiateTYPE* instantiate = need("fmi2Instantiate");
    fmi2SetupExperimentTYPE* setup = need("fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE* enter = need("fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE* exit_init = need("fmi2ExitInitializationMode");
    do_step2 = need("fmi2DoStep"); set_real2 = need("fmi2SetReal"); set_bool2 = need("fmi2SetBoolean");
    get_real2 = need("fmi2GetReal");
    static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("bench", fmi2CoSimulation, opt.guid, "", &callbacks, fmi2False, fmi2False);
    if (!c) fail("fmi2Instantiate", 3, 0);
    int s = setup(c, opt.tolerance_defined, opt.tolerance, 0.0, fmi2False, 0.0);
    if (s > 1) fail("fmi2SetupExperiment", s, 0);
    fmi2Boolean bools[MAX_VALUES];
    for (int j = 0; j < opt.bools.n; ++j) bools[j] = opt.bools.value[j] != 0.0;
    for (int j = 0; j < opt.in_bools.n; ++j) in_bools2[j] = opt.in_bools.value[j] != 0.0;
    if (opt.reals.n && (s = set_real2(c, opt.reals.vr, (size_t)opt.reals.n, opt.reals.value)) > 1) fail("fmi2SetReal", s, 0);
    if (opt.bools.n && (s = set_bool2(c, opt.bools.vr, (size_t)opt.bools.n, bools)) > 1) fail("fmi2SetBoolean", s, 0);
    if ((s = enter(c)) > 1) fail("fmi2EnterInitializationMode", s, 0);
    if ((s = exit_init(c)) > 1) fail("fmi2ExitInitializationMode", s, 0);
    Calls calls = {step2, inputs2, outputs2, c};
    run(&calls);
}

/* ---- FMI 3.0 ---- */
static fmi3DoStepTYPE* do_step3; static fmi3SetFloat64TYPE* set_real3; static fmi3SetBooleanTYPE* set_bool3;
static fmi3GetFloat64TYPE* get_real3;
static fmi3Boolean in_bools3[MAX_VALUES];
static int step3(void* c, double t, double h) {
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False; fmi3Float64 last = 0.0;
    return do_step3(c, t, h, fmi3True, &event, &terminate, &early, &last);
}
static int inputs3(void* c) {
    int s = opt.in_reals.n ? set_real3(c, opt.in_reals.vr, (size_t)opt.in_reals.n, opt.in_reals.value, (size_t)opt.in_reals.n) : 0;
    if (s > 1) return s;
    return opt.in_bools.n ? set_bool3(c, opt.in_bools.vr, (size_t)opt.in_bools.n, in_bools3, (size_t)opt.in_bools.n) : 0;
}
static int outputs3(void* c, double out[]) { return get_real3(c, opt.outs, (size_t)opt.nouts, out, (size_t)opt.nouts); }

static void main3(void) {
    fmi3InstantiateCoSimulationTYPE* instantiate = need("fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE* enter = need("fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE* exit_init = need("fmi3ExitInitializationMode");
    do_step3 = need("fmi3DoStep"); set_real3 = need("fmi3SetFloat64"); set_bool3 = need("fmi3SetBoolean");
    get_real3 = need("fmi3GetFloat64");
    fmi3Instance c = instantiate("bench", opt.guid, "", fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logger3, NULL);
    if (!c) fail("fmi3InstantiateCoSimulation", 3, 0);
    fmi3Boolean bools[MAX_VALUES];
    for (int j = 0; j < opt.bools.n; ++j) bools[j] = opt.bools.value[j] != 0.0;
    for (int j = 0; j < opt.in_bools.n; ++j) in_bools3[j] = opt.in_bools.value[j] != 0.0;
    int s;
    if (opt.reals.n && (s = set_real3(c, opt.reals.vr, (size_t)opt.reals.n, opt.reals.value, (size_t)opt.reals.n)) > 1) fail("fmi3SetFloat64", s, 0);
    if (opt.bools.n && (s = set_bool3(c, opt.bools.vr, (size_t)opt.bools.n, bools, (size_t)opt.bools.n)) > 1) fail("fmi3SetBoolean", s, 0);
    if ((s = enter(c, opt.tolerance_defined ? fmi3True : fmi3False, opt.tolerance, 0.0, fmi3False, 0.0)) > 1) fail("fmi3EnterInitializationMode", s, 0);
    if ((s = exit_init(c)) > 1) fail("fmi3ExitInitializationMode", s, 0);
    Calls calls = {step3, inputs3, outputs3, c};
    run(&calls);
}

static void usage(void) {
    fprintf(stderr, "usage: fmu_bench BINARY 2|3 GUID STEP_SIZE STEPS ROUNDS [--real VR=X] [--bool VR=0|1] "
                    "[--in VR=X] [--inb VR=0|1] [--out VR] [--tolerance TOL] [--paced N]\n");
    exit(2);
}

static void add(Values* v, const char* spec) {
    char* end;
    if (v->n >= MAX_VALUES) usage();
    v->vr[v->n] = (unsigned)strtoul(spec, &end, 10);
    if (*end != '=') usage();
    v->value[v->n++] = strtod(end + 1, NULL);
}

int main(int argc, char** argv) {
    if (argc < 7) usage();
    opt.fmi = atoi(argv[2]); opt.guid = argv[3]; opt.step = strtod(argv[4], NULL);
    opt.steps = strtol(argv[5], NULL, 10); opt.rounds = atoi(argv[6]);
    if ((opt.fmi != 2 && opt.fmi != 3) || !(opt.step > 0.0) || opt.steps < 1 || opt.rounds < 1 || opt.rounds > MAX_ROUNDS) usage();
    for (int k = 7; k < argc; ++k) {
        const char* a = argv[k];
        if (k + 1 >= argc) usage();
        else if (!strcmp(a, "--tolerance")) { opt.tolerance = strtod(argv[++k], NULL); opt.tolerance_defined = 1; }
        else if (!strcmp(a, "--out") && opt.nouts < MAX_VALUES) opt.outs[opt.nouts++] = (unsigned)strtoul(argv[++k], NULL, 10);
        else if (!strcmp(a, "--real")) add(&opt.reals, argv[++k]);
        else if (!strcmp(a, "--bool")) add(&opt.bools, argv[++k]);
        else if (!strcmp(a, "--in")) add(&opt.in_reals, argv[++k]);
        else if (!strcmp(a, "--inb")) add(&opt.in_bools, argv[++k]);
        else if (!strcmp(a, "--paced")) opt.paced = strtol(argv[++k], NULL, 10);
        else usage();
    }
    library = open_library(argv[1]);
    if (!library) { printf("load-failed %s\n", argv[1]); return 4; }
    if (opt.fmi == 2) main2(); else main3();
    return 0;
}
