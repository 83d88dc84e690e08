/* ---- kaxan-build patch "input-ramps" (runner/build/csrc/fmi2/ramps.c) ---------------------
   fmi2SetRealInputDerivatives of a model built with interpolate_inputs = true
   (fmus/manifest.toml); its modelDescription says canInterpolateInputs="true".

   Why: a master holds an input constant over a communication step. The umbilical's vehicle end
   follows the attachment point's velocity, so a held velocity jolts the cable's overdamped
   stretch modes at every communication point, and the error-controlled substeps that resolve
   each jolt were half of the tether's model evaluations in the coupled system (kaxan bench
   system_step_cost). A Gauss-Seidel master that has already stepped the vehicle knows the
   velocity at both ends of the step and can hand the tether the ramp between them.

   What (FMI 2.0, section 4.2.1): the first time derivative of a continuous Real input, with
   respect to the communication point of the next fmi2DoStep. During that step every evaluation
   of the model at time t sees u(t) = u(t_c) + du * (t - t_c); at its end the input holds
   u(t_c + h), the value the next step starts from (and the derivative it ended on stays valid:
   derivative-reuse). The derivatives hold for that one step only: one that is not set again
   is zero, so a master that never calls this function gets the held inputs it always did. Only
   the first derivative (order 1) of an input (causality input, Real) is taken; anything else is
   an Error naming the value reference. The ramps are fields of ModelInstance: an FMU state
   holds them, fmi2Reset forgets them. */
#define KX_RAMPS_MAX @RAMPS_MAX@

/* The ramped inputs at m->time (inside fmi2DoStep only). */
static void kx_ramp_inputs(ModelInstance* m) {
    if (!m->kx_ramping) return;
    const double elapsed = m->time - m->kx_ramp_start;
    for (size_t i = 0; i < m->kx_ramps; ++i)
        m->p[m->kx_ramp_index[i]] = m->kx_ramp_base[i] + m->kx_ramp_rate[i] * elapsed;
}

static void kx_ramp_begin(ModelInstance* m, double current) {
    for (size_t i = 0; i < m->kx_ramps; ++i) m->kx_ramp_base[i] = m->p[m->kx_ramp_index[i]];
    m->kx_ramp_start = current;
    m->kx_ramping = m->kx_ramps > 0;
}

/* After the step: the inputs at its end (done) or where they were (failed); no ramps left. */
static void kx_ramp_end(ModelInstance* m, bool done) {
    if (m->kx_ramping && !done) {
        for (size_t i = 0; i < m->kx_ramps; ++i) m->p[m->kx_ramp_index[i]] = m->kx_ramp_base[i];
    } else {
        kx_ramp_inputs(m);
    }
    m->kx_ramping = false;
    m->kx_ramps = 0;
}

/* Error unless vr[i] is a Real input (the name of the function refused in the message). */
static fmi2Status kx_ramp_check(ModelInstance* m, const char* function, fmi2ValueReference vr) {
    const RmcValueReference* ref = rmc_reference(vr, RMC_KIND_FLOAT64);
    if (!ref || ref->access != RMC_ACCESS_INPUT || ref->column != RMC_COLUMN_P) {
        kx_log(m, fmi2Error, "error", "%s: value reference %u is not a Real input", function, (unsigned)vr);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status kx_ramp_mode(ModelInstance* m, const char* function) {
    if (m->state != MODEL_INITIALIZATION && m->state != MODEL_STEP) {
        kx_log(m, fmi2Error, "error", "%s: only in Initialization or Step Mode", function);
        return fmi2Error;
    }
    return fmi2OK;
}

/* The derivative of the input at value index `index` for the next step (checked beforehand). */
static fmi2Status kx_ramp_store(ModelInstance* m, size_t index, double rate) {
    size_t k = 0;
    while (k < m->kx_ramps && m->kx_ramp_index[k] != index) ++k;
    if (k == m->kx_ramps) {
        if (k == KX_RAMPS_MAX) return fmi2Error;      /* more than the FMU's inputs: not reached */
        m->kx_ramp_index[k] = index;
        ++m->kx_ramps;
    }
    m->kx_ramp_rate[k] = rate;
    return fmi2OK;
}

static fmi2Status kx_set_ramps(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                               const fmi2Integer order[], const fmi2Real value[]) {
    ModelInstance* m = c;
    static const char function[] = "fmi2SetRealInputDerivatives";
    if (!m) return fmi2Error;
    if (nvr && (!vr || !order || !value)) return fmi2Error;
    if (kx_ramp_mode(m, function) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (kx_ramp_check(m, function, vr[i]) != fmi2OK) return fmi2Error;
        if (order[i] != 1) {
            kx_log(m, fmi2Error, "error", "%s: value reference %u: order %d (this FMU interpolates its "
                   "inputs to first order: order 1 only)", function, (unsigned)vr[i], (int)order[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            kx_log(m, fmi2Error, "error", "%s: value reference %u: derivative %g is not finite", function,
                   (unsigned)vr[i], value[i]);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; ++i)
        if (kx_ramp_store(m, rmc_value_references[vr[i]].index, value[i]) != fmi2OK) return fmi2Error;
    return fmi2OK;
}

/* kaxan extension (not part of FMI): the Real inputs vr go from the values they hold now to
   end[] over the next fmi2DoStep of h, i.e. fmi2SetRealInputDerivatives (order 1) with the
   derivatives (end - held) * (1/h). A Gauss-Seidel master's ramp in one call instead of three
   (fmi2GetReal of the held inputs, the rates computed by the master, the derivatives set), the
   same bits. The api-guard does not wrap it: it invalidates the settle cache as
   fmi2SetRealInputDerivatives's wrapper does, keeping the derivative the step starts from. */
FMI_EXPORT fmi2Status kaxan_fmi2RampInputs(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                           const fmi2Real end[], fmi2Real h) {
    ModelInstance* m = c;
    static const char function[] = "kaxan_fmi2RampInputs";
    if (!m) return fmi2Error;
    if (nvr && (!vr || !end)) {
        kx_log(m, fmi2Error, "error", "%s: NULL value references or end values", function);
        return fmi2Error;
    }
    if (kx_ramp_mode(m, function) != fmi2OK) return fmi2Error;
    if (!(h > 0.0) || !isfinite(h)) {
        kx_log(m, fmi2Error, "error", "%s: step %g is not a positive finite number", function, h);
        return fmi2Error;
    }
    const double inverse = 1.0 / h;
    for (size_t i = 0; i < nvr; ++i) {
        if (kx_ramp_check(m, function, vr[i]) != fmi2OK) return fmi2Error;
        const double rate = (end[i] - m->p[rmc_value_references[vr[i]].index]) * inverse;
        if (!isfinite(rate)) {
            kx_log(m, fmi2Error, "error", "%s: value reference %u: end value %g gives the derivative %g, "
                   "not finite", function, (unsigned)vr[i], end[i], rate);
            return fmi2Error;
        }
    }
    kx_invalidate(m, true);
    for (size_t i = 0; i < nvr; ++i) {
        const size_t index = rmc_value_references[vr[i]].index;
        if (kx_ramp_store(m, index, (end[i] - m->p[index]) * inverse) != fmi2OK) return fmi2Error;
    }
    return fmi2OK;
}
