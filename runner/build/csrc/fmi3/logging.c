/* ---- kaxan-build patch "logging" (runner/build/csrc/fmi3/logging.c) ----------------------
   Messages carry one of the categories of <LogCategories>. Errors always reach the logger
   (as in the Modelica Association's FMU SDK); warnings and debug messages only while
   loggingOn is set for their category (fmi3Instantiate*'s loggingOn sets all of them,
   fmi3SetDebugLogging sets all or some). */
#include <stdarg.h>

static const char* const kx_category_names[KX_CATEGORY_COUNT] = KX_CATEGORY_NAMES;

static int kx_category_index(const char* category) {
    for (int k = 0; k < KX_CATEGORY_COUNT; ++k)
        if (category && strcmp(category, kx_category_names[k]) == 0) return k;
    return -1;
}

static void kx_log(ModelInstance* m, fmi3Status status, const char* category, const char* format, ...) {
    if (!m) return;
    int index = kx_category_index(category);
    if (status < fmi3Error && (index < 0 || !m->kx.category_on[index])) return;
    m->kx.messages++;
    if (!m->logger) return;
    char text[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    m->logger(m->environment, status, index < 0 ? "error" : kx_category_names[index], text);
}

/* Names for messages: value reference -> variable name (from modelDescription.xml), state
   index -> name of the state variable, lifecycle state -> its FMI 3.0 name. */
static const char* const kx_variable_names[] = KX_VARIABLE_NAMES;
#define KX_VARIABLE_COUNT (sizeof(kx_variable_names) / sizeof(kx_variable_names[0]))

static const char* kx_variable_name(size_t vr) {
    return vr < KX_VARIABLE_COUNT && kx_variable_names[vr] ? kx_variable_names[vr] : "(no such variable)";
}

static const char* kx_state_name(size_t index) {
    for (size_t vr = 0; vr < RMC_VALUE_REFERENCES; ++vr)
        if (rmc_value_references[vr].access == RMC_ACCESS_STATE && rmc_value_references[vr].column == RMC_COLUMN_Y
            && rmc_value_references[vr].base == index) return kx_variable_name(vr);
    return "(unknown state)";
}

static const char* kx_mode_name(const ModelInstance* m) {
    switch (m->state) {
    case MODEL_INSTANTIATED: return "Instantiated";
    case MODEL_INITIALIZATION: return "Initialization Mode";
    case MODEL_EVENT: return "Event Mode";
    case MODEL_CONTINUOUS: return "Continuous-Time Mode";
    case MODEL_STEP: return "Step Mode";
    case MODEL_TERMINATED: return "Terminated";
    default: return "(unknown)";
    }
}
