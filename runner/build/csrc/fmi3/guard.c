/* ---- kaxan-build patch "api-guard" (runner/build/csrc/fmi3/guard.c) ----------------------
   Every exported fmi3 function of rumoca is renamed kx_rumoca_<name> and wrapped (the
   wrappers are generated at the end of this file by runner/build/patches.py). When rumoca's
   function answers fmi3Error without having logged why, the wrapper logs the reason: the
   function's kx_explain_<name> below when there is one, else kx_explain. The instantiate
   functions keep loggingOn; fmi3SetDebugLogging sets the categories. */

static void kx_explain(ModelInstance* m, const char* function) {
    kx_log(m, fmi3Error, "error", "%s failed in state %s", function, kx_mode_name(m));
}

static void kx_unsupported(ModelInstance* m, const char* function) {
    kx_log(m, fmi3Error, "error", "%s is not supported by this FMU (it has no variables of that type "
           "or lacks that capability; see its modelDescription.xml)", function);
}

static bool kx_explain_mode(ModelInstance* m, const char* function, bool allowed, const char* needed) {
    if (allowed) return false;
    kx_log(m, fmi3Error, "error", "%s is not allowed in state %s (%s)", function, kx_mode_name(m), needed);
    return true;
}

static void kx_explain_fmi3EnterInitializationMode(ModelInstance* m, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 start,
                                                   fmi3Boolean sd, fmi3Float64 stop) {
    if (kx_explain_mode(m, "fmi3EnterInitializationMode", m->state == MODEL_INSTANTIATED, "call it once after instantiation or fmi3Reset")) return;
    if (!isfinite(start)) kx_log(m, fmi3Error, "error", "fmi3EnterInitializationMode: startTime %g is not finite", start);
    else if (td && (!isfinite(tol) || tol < 0.0)) kx_log(m, fmi3Error, "error", "fmi3EnterInitializationMode: tolerance %g is not a finite number >= 0", tol);
    else if (sd && (!isfinite(stop) || stop < start)) kx_log(m, fmi3Error, "error", "fmi3EnterInitializationMode: stopTime %g is before startTime %g", stop, start);
    else kx_explain(m, "fmi3EnterInitializationMode");
}

static void kx_explain_fmi3ExitInitializationMode(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi3ExitInitializationMode", m->state == MODEL_INITIALIZATION, "call fmi3EnterInitializationMode first")) return;
    kx_log(m, fmi3Error, "error", "fmi3ExitInitializationMode: the initial values could not be computed "
           "(the model equations failed at the start values)");
}

static void kx_explain_fmi3Terminate(ModelInstance* m) {
    if (kx_explain_mode(m, "fmi3Terminate", m->state == MODEL_EVENT || m->state == MODEL_CONTINUOUS || m->state == MODEL_STEP,
                        "only an initialised instance can be terminated")) return;
    kx_explain(m, "fmi3Terminate");
}

static void kx_explain_fmi3DoStep(ModelInstance* m, fmi3Float64 current, fmi3Float64 step, fmi3Boolean noSetState,
                                  fmi3Boolean* eventNeeded, fmi3Boolean* terminate, fmi3Boolean* earlyReturn, fmi3Float64* lastTime) {
    (void)noSetState;
    if (m->type != INTERFACE_CS) { kx_log(m, fmi3Error, "error", "fmi3DoStep: this instance was instantiated for Model Exchange"); return; }
    if (kx_explain_mode(m, "fmi3DoStep", m->state == MODEL_STEP, "call fmi3ExitInitializationMode first; no steps after fmi3Terminate")) return;
    if (!eventNeeded || !terminate || !earlyReturn || !lastTime)
        kx_log(m, fmi3Error, "error", "fmi3DoStep: NULL pointer for an output argument");
    else if (!isfinite(current) || !isfinite(step) || step <= 0.0)
        kx_log(m, fmi3Error, "error", "fmi3DoStep: currentCommunicationPoint %g and communicationStepSize %g must be finite, the step > 0", current, step);
    else if (current != m->time)
        kx_log(m, fmi3Error, "error", "fmi3DoStep: currentCommunicationPoint = %.17g s, but the FMU is at t = %.17g s "
               "(each step must start where the previous one ended)", current, m->time);
    else kx_explain(m, "fmi3DoStep");
}

static const char* kx_kind_name(unsigned char kind) {
    switch (kind) {
    case RMC_KIND_FLOAT64: return "Float64";
    case RMC_KIND_INT32: return "Int32";
    case RMC_KIND_BOOLEAN: return "Boolean";
    case RMC_KIND_STRING: return "String";
    default: return "?";
    }
}

static bool kx_explain_request(ModelInstance* m, const char* function, const fmi3ValueReference vr[], size_t nvr,
                               size_t nvalues, unsigned char kind, bool setting) {
    if (nvr && !vr) { kx_log(m, fmi3Error, "error", "%s: %lu value references but a NULL array", function, (unsigned long)nvr); return true; }
    size_t total = 0;
    for (size_t k = 0; k < nvr; ++k) {
        const RmcValueReference* ref = rmc_reference(vr[k], kind);
        if (!ref) {
            if (vr[k] < RMC_VALUE_REFERENCES)
                kx_log(m, fmi3Error, "error", "%s: value reference %lu (%s) is a %s variable, not %s", function,
                       (unsigned long)vr[k], kx_variable_name(vr[k]), kx_kind_name(rmc_value_references[vr[k]].kind), kx_kind_name(kind));
            else
                kx_log(m, fmi3Error, "error", "%s: no variable has value reference %lu", function, (unsigned long)vr[k]);
            return true;
        }
        if (setting && !rmc_can_set(m, ref)) {
            const char* what = ref->access == RMC_ACCESS_PARAMETER ? "a fixed parameter: set it before fmi3ExitInitializationMode"
                : ref->access == RMC_ACCESS_TUNABLE_PARAMETER ? "a tunable parameter: not settable in this state"
                : ref->access == RMC_ACCESS_STATE ? "a state: set its start value before fmi3ExitInitializationMode"
                : ref->access == RMC_ACCESS_INPUT ? "an input: not settable in this state"
                : "calculated by the model: it cannot be set";
            kx_log(m, fmi3Error, "error", "%s: %s (value reference %lu) cannot be set in state %s; it is %s", function,
                   kx_variable_name(vr[k]), (unsigned long)vr[k], kx_mode_name(m), what);
            return true;
        }
        total += ref->count;
    }
    if (total != nvalues) {
        kx_log(m, fmi3Error, "error", "%s: the value references cover %lu values, nValues is %lu", function,
               (unsigned long)total, (unsigned long)nvalues);
        return true;
    }
    return false;
}

#define KX_EXPLAIN_GET(Name, Type, KIND) \
static void kx_explain_fmi3Get##Name(ModelInstance* m, const fmi3ValueReference vr[], size_t nvr, Type values[], size_t nvalues) { \
    if (kx_explain_request(m, "fmi3Get" #Name, vr, nvr, nvalues, KIND, false)) return; \
    if (nvalues && !values) { kx_log(m, fmi3Error, "error", "fmi3Get" #Name ": NULL value array"); return; } \
    kx_log(m, fmi3Error, "error", "fmi3Get" #Name ": the model equations could not be evaluated at t = %.17g s", m->time); \
}
#define KX_EXPLAIN_SET(Name, Type, KIND, VALID) \
static void kx_explain_fmi3Set##Name(ModelInstance* m, const fmi3ValueReference vr[], size_t nvr, const Type values[], size_t nvalues) { \
    if (kx_explain_request(m, "fmi3Set" #Name, vr, nvr, nvalues, KIND, true)) return; \
    if (nvalues && !values) { kx_log(m, fmi3Error, "error", "fmi3Set" #Name ": NULL value array"); return; } \
    for (size_t k = 0; k < nvalues; ++k) { Type value = values[k]; (void)value; \
        if (!(VALID)) { kx_log(m, fmi3Error, "error", "fmi3Set" #Name ": value %lu is not a valid " #Name, (unsigned long)k); return; } } \
    kx_explain(m, "fmi3Set" #Name); \
}
KX_EXPLAIN_GET(Float64, fmi3Float64, RMC_KIND_FLOAT64)
KX_EXPLAIN_GET(Int32, fmi3Int32, RMC_KIND_INT32)
KX_EXPLAIN_GET(Boolean, fmi3Boolean, RMC_KIND_BOOLEAN)
KX_EXPLAIN_SET(Float64, fmi3Float64, RMC_KIND_FLOAT64, isfinite(value))
KX_EXPLAIN_SET(Int32, fmi3Int32, RMC_KIND_INT32, true)
KX_EXPLAIN_SET(Boolean, fmi3Boolean, RMC_KIND_BOOLEAN, true)

static ModelInstance* kx_instantiated(ModelInstance* m, fmi3String name, fmi3Boolean loggingOn) {
    if (!m) return NULL;
    snprintf(m->kx.instance_name, sizeof m->kx.instance_name, "%s", name ? name : "");
    for (int k = 0; k < KX_CATEGORY_COUNT; ++k) m->kx.category_on[k] = loggingOn ? true : false;
    m->kx.messages = 0;
    return m;
}

static void kx_instantiate_failed(const char* function, fmi3String token, fmi3InstanceEnvironment environment,
                                  fmi3LogMessageCallback logger, const char* other) {
    if (!logger) return;
    char text[512];
    snprintf(text, sizeof text, "%s: %s", function,
             !token || strcmp(token, KX_GUID) != 0 ? "the instantiationToken does not match this FMU's (" KX_GUID "): "
             "the modelDescription.xml and the binary come from different builds" : other);
    logger(environment, fmi3Error, "error", text);
}

FMI_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                                     fmi3Boolean loggingOn, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger) {
    ModelInstance* m = kx_rumoca_fmi3InstantiateModelExchange(name, token, resources, visible, loggingOn, environment, logger);
    if (!m) kx_instantiate_failed("fmi3InstantiateModelExchange", token, environment, logger, "out of memory");
    return kx_instantiated(m, name, loggingOn);
}

FMI_EXPORT fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                                    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                                    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequiredIntermediateVariables,
                                                    fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger,
                                                    fmi3IntermediateUpdateCallback intermediateUpdate) {
    ModelInstance* m = kx_rumoca_fmi3InstantiateCoSimulation(name, token, resources, visible, loggingOn, eventModeUsed, earlyReturnAllowed,
                                                             requiredIntermediateVariables, nRequiredIntermediateVariables,
                                                             environment, logger, intermediateUpdate);
    if (!m) kx_instantiate_failed("fmi3InstantiateCoSimulation", token, environment, logger,
                                  eventModeUsed ? "event mode is not supported (eventModeUsed must be false)"
                                  : nRequiredIntermediateVariables ? "intermediate variables are not supported"
                                  : "out of memory");
    return kx_instantiated(m, name, loggingOn);
}

FMI_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    ModelInstance* m = instance;
    if (!m) return fmi3Error;
    if (n && !categories) { kx_log(m, fmi3Error, "error", "fmi3SetDebugLogging: %lu categories but a NULL array", (unsigned long)n); return fmi3Error; }
    for (size_t k = 0; k < n; ++k) {
        if (kx_category_index(categories[k]) < 0) {
            kx_log(m, fmi3Error, "error", "fmi3SetDebugLogging: unknown log category '%s' (this FMU has: %s)",
                   categories[k] ? categories[k] : "(null)", KX_CATEGORY_LIST);
            return fmi3Error;
        }
    }
    for (int k = 0; k < KX_CATEGORY_COUNT; ++k) {
        bool listed = n == 0;
        for (size_t j = 0; j < n && !listed; ++j) listed = kx_category_index(categories[j]) == k;
        if (listed) m->kx.category_on[k] = loggingOn ? true : false;
    }
    return fmi3OK;
}
