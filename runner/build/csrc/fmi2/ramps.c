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

static fmi2Status kx_set_ramps(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                               const fmi2Integer order[], const fmi2Real value[]) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (nvr && (!vr || !order || !value)) return fmi2Error;
    if (m->state != MODEL_INITIALIZATION && m->state != MODEL_STEP) {
        kx_log(m, fmi2Error, "error", "fmi2SetRealInputDerivatives: only in Initialization or Step Mode");
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; ++i) {
        const RmcValueReference* ref = rmc_reference(vr[i], RMC_KIND_FLOAT64);
        if (!ref || ref->access != RMC_ACCESS_INPUT || ref->column != RMC_COLUMN_P) {
            kx_log(m, fmi2Error, "error", "fmi2SetRealInputDerivatives: value reference %u is not a Real input",
                   (unsigned)vr[i]);
            return fmi2Error;
        }
        if (order[i] != 1) {
            kx_log(m, fmi2Error, "error", "fmi2SetRealInputDerivatives: value reference %u: order %d "
                   "(this FMU interpolates its inputs to first order: order 1 only)", (unsigned)vr[i], (int)order[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            kx_log(m, fmi2Error, "error", "fmi2SetRealInputDerivatives: value reference %u: derivative %g is "
                   "not finite", (unsigned)vr[i], value[i]);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; ++i) {
        const size_t index = rmc_value_references[vr[i]].index;
        size_t k = 0;
        while (k < m->kx_ramps && m->kx_ramp_index[k] != index) ++k;
        if (k == m->kx_ramps) {
            if (k == KX_RAMPS_MAX) return fmi2Error;      /* more than the FMU's inputs: not reached */
            m->kx_ramp_index[k] = index;
            ++m->kx_ramps;
        }
        m->kx_ramp_rate[k] = value[i];
    }
    return fmi2OK;
}
