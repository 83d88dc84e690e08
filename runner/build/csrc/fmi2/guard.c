/* ---- kaxan-build patch "api-guard" (runner/build/csrc/fmi2/guard.c) ----------------------
   Every exported fmi2 function of rumoca is renamed kx_rumoca_<name> and wrapped (the
   wrappers are generated at the end of this file by runner/build/patches.py). When rumoca's
   function answers fmi2Error without having logged why, the wrapper logs the reason: the
   function's kx_explain_<name> below when there is one, else kx_explain. fmi2Instantiate keeps
   the instance name and loggingOn; fmi2SetDebugLogging sets the categories. */

static void kx_explain(ModelInstance* m, const char* function) {
    kx_log(m, fmi2Error, "error", "%s failed in state %s", function, kx_mode_name(m));
}

static void kx_unsupported(ModelInstance* m, const char* function) {
    kx_log(m, fmi2Error, "error", "%s is not supported by this FMU (see the capability flags of "
           "its modelDescription.xml)", function);
}

/* Explains a call made in the wrong state; false if the state is one the call allows. */
static bool kx_explain_mode(ModelInstance* m, const char* function, bool allowed, const char* needed) {
    if (allowed) return false;
    kx_log(m, fmi2Error, "error", "%s is not allowed in state %s (%s)", function, kx_mode_name(m), needed);
    return true;
}

static void kx_explain_fmi2SetupExperiment(ModelInstance* m, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                                           fmi2Boolean sd, fmi2Real stop) {
    if (kx_explain_mode(m, "fmi2SetupExperiment", m->state == MODEL_INSTANTIATED, "call it right after fmi2Instantiate or fmi2Reset")) return;
    if (!isfinite(start)) kx_log(m, fmi2Error, "error", "fmi2SetupExperiment: startTime %g is not finite", start);
    else if (td && (!isfinite(tol) || tol < 0.0)) kx_log(m, fmi2Error, "error", "fmi2SetupExperiment: tolerance %g is not a finite number >= 0", tol);
    else if (sd && (!isfinite(stop) || stop < start)) kx_log(m, fmi2Error, "error", "fmi2SetupExperiment: stopTime %g is before startTime %g", stop, start);
    else kx_explain(m, "fmi2SetupExperiment");
}

static void kx_explain_fmi2EnterInitializationMode(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi2EnterInitializationMode", m->state == MODEL_INSTANTIATED, "call it once after fmi2SetupExperiment")) return;
    kx_explain(m, "fmi2EnterInitializationMode");
}

static void kx_explain_fmi2ExitInitializationMode(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi2ExitInitializationMode", m->state == MODEL_INITIALIZATION, "call fmi2EnterInitializationMode first")) return;
    kx_log(m, fmi2Error, "error", "fmi2ExitInitializationMode: the initial values could not be computed "
           "(the model equations failed at the start values)");
}

static void kx_explain_fmi2Terminate(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi2Terminate", m->state == MODEL_EVENT || m->state == MODEL_CONTINUOUS || m->state == MODEL_STEP,
                        "only an initialised instance can be terminated")) return;
    kx_explain(m, "fmi2Terminate");
}

static void kx_explain_fmi2DoStep(ModelInstance* m, fmi2Real current, fmi2Real step, fmi2Boolean noSetState) {
    (void)noSetState;
    if (m->type != fmi2CoSimulation) { kx_log(m, fmi2Error, "error", "fmi2DoStep: this instance was instantiated for Model Exchange"); return; }
    if (kx_explain_mode(m, "fmi2DoStep", m->state == MODEL_STEP, "call fmi2ExitInitializationMode first; no steps after fmi2Terminate")) return;
    if (!isfinite(current) || !isfinite(step) || step <= 0.0)
        kx_log(m, fmi2Error, "error", "fmi2DoStep: currentCommunicationPoint %g and communicationStepSize %g must be finite, the step > 0", current, step);
    else if (current != m->time)
        kx_log(m, fmi2Error, "error", "fmi2DoStep: currentCommunicationPoint = %.17g s, but the FMU is at t = %.17g s "
               "(each step must start where the previous one ended)", current, m->time);
    else kx_explain(m, "fmi2DoStep");
}

/* fmi2Get<Type>/fmi2Set<Type>: the first value reference or value the call could not take. */
static const char* kx_kind_name(unsigned char kind) {
    switch (kind) {
    case RMC_KIND_FLOAT64: return "Real";
    case RMC_KIND_INT32: return "Integer";
    case RMC_KIND_BOOLEAN: return "Boolean";
    case RMC_KIND_STRING: return "String";
    default: return "?";
    }
}

static bool kx_explain_reference(ModelInstance* m, const char* function, const fmi2ValueReference vr[], size_t n,
                                 unsigned char kind, bool setting) {
    if (n && !vr) { kx_log(m, fmi2Error, "error", "%s: %lu value references but a NULL array", function, (unsigned long)n); return true; }
    for (size_t k = 0; k < n; ++k) {
        const RmcValueReference* ref = rmc_reference(vr[k], kind);
        if (!ref) {
            if (vr[k] < RMC_VALUE_REFERENCES)
                kx_log(m, fmi2Error, "error", "%s: value reference %lu (%s) is a %s variable, not %s", function,
                       (unsigned long)vr[k], kx_variable_name(vr[k]), kx_kind_name(rmc_value_references[vr[k]].kind), kx_kind_name(kind));
            else
                kx_log(m, fmi2Error, "error", "%s: no variable has value reference %lu", function, (unsigned long)vr[k]);
            return true;
        }
        if (setting && !rmc_can_set(m, ref)) {
            const char* what = ref->access == RMC_ACCESS_PARAMETER ? "a fixed parameter: set it before fmi2ExitInitializationMode"
                : ref->access == RMC_ACCESS_TUNABLE_PARAMETER ? "a tunable parameter: not settable in this state"
                : ref->access == RMC_ACCESS_STATE ? "a state: set its start value before fmi2ExitInitializationMode"
                : ref->access == RMC_ACCESS_INPUT ? "an input: not settable in this state"
                : "calculated by the model: it cannot be set";
            kx_log(m, fmi2Error, "error", "%s: %s (value reference %lu) cannot be set in state %s; it is %s", function,
                   kx_variable_name(vr[k]), (unsigned long)vr[k], kx_mode_name(m), what);
            return true;
        }
    }
    return false;
}

#define KX_EXPLAIN_GET(Name, Type, KIND) \
static void kx_explain_fmi2Get##Name(ModelInstance* m, const fmi2ValueReference vr[], size_t n, Type values[]) { \
    if (m->state == MODEL_INSTANTIATED) { kx_log(m, fmi2Error, "error", "fmi2Get" #Name ": no values before fmi2EnterInitializationMode"); return; } \
    if (kx_explain_reference(m, "fmi2Get" #Name, vr, n, KIND, false)) return; \
    if (n && !values) { kx_log(m, fmi2Error, "error", "fmi2Get" #Name ": NULL value array"); return; } \
    kx_log(m, fmi2Error, "error", "fmi2Get" #Name ": the model equations could not be evaluated at t = %.17g s", m->time); \
}
#define KX_EXPLAIN_SET(Name, Type, KIND, VALID) \
static void kx_explain_fmi2Set##Name(ModelInstance* m, const fmi2ValueReference vr[], size_t n, const Type values[]) { \
    if (kx_explain_reference(m, "fmi2Set" #Name, vr, n, KIND, true)) return; \
    if (n && !values) { kx_log(m, fmi2Error, "error", "fmi2Set" #Name ": NULL value array"); return; } \
    for (size_t k = 0; k < n; ++k) { Type value = values[k]; (void)value; \
        if (!(VALID)) { kx_log(m, fmi2Error, "error", "fmi2Set" #Name ": the value for %s is not a valid " #Name, kx_variable_name(vr[k])); return; } } \
    kx_explain(m, "fmi2Set" #Name); \
}
KX_EXPLAIN_GET(Real, fmi2Real, RMC_KIND_FLOAT64)
KX_EXPLAIN_GET(Integer, fmi2Integer, RMC_KIND_INT32)
KX_EXPLAIN_GET(Boolean, fmi2Boolean, RMC_KIND_BOOLEAN)
KX_EXPLAIN_SET(Real, fmi2Real, RMC_KIND_FLOAT64, isfinite(value))
KX_EXPLAIN_SET(Integer, fmi2Integer, RMC_KIND_INT32, true)
KX_EXPLAIN_SET(Boolean, fmi2Boolean, RMC_KIND_BOOLEAN, true)

/* Model Exchange functions: the interface and the state they need. */
static bool kx_explain_me(ModelInstance* m, const char* function, bool allowed, const char* needed) {
    if (m->type != fmi2ModelExchange) { kx_log(m, fmi2Error, "error", "%s: this instance was instantiated for Co-Simulation", function); return true; }
    return kx_explain_mode(m, function, allowed, needed);
}

static void kx_explain_fmi2SetTime(ModelInstance* m, fmi2Real time) {
    if (kx_explain_me(m, "fmi2SetTime", m->state == MODEL_CONTINUOUS, "call fmi2EnterContinuousTimeMode first")) return;
    kx_log(m, fmi2Error, "error", "fmi2SetTime: time %g is not finite", time);
}

static void kx_explain_states(ModelInstance* m, const char* function, size_t nx, bool allowed, const char* needed) {
    if (kx_explain_me(m, function, allowed, needed)) return;
    if (nx != STATE_LEN) { kx_log(m, fmi2Error, "error", "%s: nx = %lu, but this FMU has %d continuous states", function, (unsigned long)nx, STATE_LEN); return; }
    kx_log(m, fmi2Error, "error", "%s: NULL array, a non-finite value, or the model equations failed at t = %.17g s", function, m->time);
}

static void kx_explain_fmi2SetContinuousStates(ModelInstance* m, const fmi2Real x[], size_t nx) {
    (void)x; kx_explain_states(m, "fmi2SetContinuousStates", nx, m->state == MODEL_CONTINUOUS, "call fmi2EnterContinuousTimeMode first");
}
static void kx_explain_fmi2GetContinuousStates(ModelInstance* m, fmi2Real x[], size_t nx) {
    (void)x; kx_explain_states(m, "fmi2GetContinuousStates", nx, m->state != MODEL_INSTANTIATED && m->state != MODEL_STEP, "after fmi2EnterInitializationMode");
}
static void kx_explain_fmi2GetDerivatives(ModelInstance* m, fmi2Real dx[], size_t nx) {
    (void)dx; kx_explain_states(m, "fmi2GetDerivatives", nx, m->state != MODEL_INSTANTIATED && m->state != MODEL_STEP, "after fmi2EnterInitializationMode");
}
static void kx_explain_fmi2GetNominalsOfContinuousStates(ModelInstance* m, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; kx_explain_states(m, "fmi2GetNominalsOfContinuousStates", nx, true, "");
}
static void kx_explain_fmi2EnterEventMode(ModelInstance* m) {
    if (kx_explain_me(m, "fmi2EnterEventMode", m->state == MODEL_EVENT || m->state == MODEL_CONTINUOUS, "after fmi2ExitInitializationMode")) return;
    kx_explain(m, "fmi2EnterEventMode");
}
static void kx_explain_fmi2EnterContinuousTimeMode(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi2EnterContinuousTimeMode", m->state == MODEL_EVENT, "call it from Event Mode")) return;
    kx_explain(m, "fmi2EnterContinuousTimeMode");
}

/* fmi2Instantiate: keeps the instance name and loggingOn (rumoca ignores both); a NULL
   answer is explained through the caller's logger. */
FMI_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                         const fmi2CallbackFunctions* callbacks, fmi2Boolean visible, fmi2Boolean loggingOn) {
    ModelInstance* m = kx_rumoca_fmi2Instantiate(name, type, guid, resources, callbacks, visible, loggingOn);
    if (!m) {
        if (callbacks && callbacks->logger) {
            const char* reason = type != fmi2ModelExchange && type != fmi2CoSimulation ? "the fmuType is neither ModelExchange nor CoSimulation"
                : !guid || strcmp(guid, KX_GUID) != 0 ? "the GUID does not match this FMU's (" KX_GUID "): the modelDescription.xml and the binary come from different builds"
                : !callbacks->allocateMemory || !callbacks->freeMemory ? "the callbacks lack allocateMemory or freeMemory"
                : "out of memory";
            char text[512];
            snprintf(text, sizeof text, "fmi2Instantiate: %s", reason);   /* no '%' in the reasons */
            callbacks->logger(callbacks->componentEnvironment, name ? name : "", fmi2Error, "error", text);
        }
        return NULL;
    }
    snprintf(m->kx.instance_name, sizeof m->kx.instance_name, "%s", name ? name : "");
    for (int k = 0; k < KX_CATEGORY_COUNT; ++k) m->kx.category_on[k] = loggingOn ? true : false;
    m->kx.messages = 0;
    return m;
}

/* fmi2SetDebugLogging: loggingOn for the categories listed, for all of them if none is. */
FMI_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (n && !categories) { kx_log(m, fmi2Error, "error", "fmi2SetDebugLogging: %lu categories but a NULL array", (unsigned long)n); return fmi2Error; }
    for (size_t k = 0; k < n; ++k) {
        if (kx_category_index(categories[k]) < 0) {
            kx_log(m, fmi2Error, "error", "fmi2SetDebugLogging: unknown log category '%s' (this FMU has: %s)",
                   categories[k] ? categories[k] : "(null)", KX_CATEGORY_LIST);
            return fmi2Error;
        }
    }
    for (int k = 0; k < KX_CATEGORY_COUNT; ++k) {
        bool listed = n == 0;
        for (size_t j = 0; j < n && !listed; ++j) listed = kx_category_index(categories[j]) == k;
        if (listed) m->kx.category_on[k] = loggingOn ? true : false;
    }
    return fmi2OK;
}
