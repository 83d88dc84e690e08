/* ---- kaxan-build patch "substep-budget" (runner/build/csrc/common/substeps.c) --------------
   @FMI@DoStep's error-controlled Dormand-Prince substeps get a budget that scales with the
   communication step: KX_SUBSTEP_BASE attempts plus KX_SUBSTEPS_PER_SECOND per second of the
   step (11,000 for a 10 ms step; the model needs a few per step). A step that exhausts it, or
   whose substep underflows, or whose equations cannot be evaluated, fails with @FMI@Error and
   a message naming the time, the step and the reason; the state is rolled back to the start of
   the step. It never answers @FMI@Discard without progress (masters retry those forever). */
#define KX_SUBSTEP_BASE 1000.0
#define KX_SUBSTEPS_PER_SECOND 1.0e6
#define KX_MANY_SUBSTEPS 100UL

static unsigned long kx_substep_budget(double step) {
    double budget = KX_SUBSTEP_BASE + KX_SUBSTEPS_PER_SECOND * step;
    return budget < 1.0e9 ? (unsigned long)budget : 1000000000UL;
}

static void kx_step_failed(ModelInstance* m, double start, double step, double t, double h,
                           size_t worst, unsigned long attempts, const char* reason) {
    char where[256];
    if (worst < STATE_LEN)
        snprintf(where, sizeof where, "; largest local error in %s", kx_state_name(worst));
    else
        where[0] = '\0';
    kx_log(m, @FMI@Error, "error",
           "@FMI@DoStep(currentCommunicationPoint = %.9g s, communicationStepSize = %.9g s) failed at "
           "t = %.12g s: %s after %lu substep attempts (budget %lu; last substep %.3g s%s); the "
           "state is rolled back to t = %.9g s",
           start, step, t, reason, attempts, kx_substep_budget(step), h, where, start);
}

static void kx_step_done(ModelInstance* m, double start, double step, unsigned long attempts,
                         unsigned long rejected) {
    if (attempts > KX_MANY_SUBSTEPS)
        kx_log(m, @FMI@OK, "step",
               "@FMI@DoStep(%.9g s, %.9g s) took %lu substep attempts (%lu rejected, budget %lu)",
               start, step, attempts, rejected, kx_substep_budget(step));
}
