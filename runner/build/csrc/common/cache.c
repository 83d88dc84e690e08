/* ---- kaxan-build patches "settle-cache" and "derivative-reuse" (runner/build/csrc/common/cache.c)
   rumoca's @GET_FLOAT@ settles the whole model (refresh_algebraics) once per value reference:
   reading 32 outputs evaluated the model 32 times. A settled instance now stays settled until
   something that could change its values happens: every API call except the getters clears the
   flag before it runs (the generated wrappers call kx_invalidate), and so does restoring an
   FMU state; @FMI@DoStep ends with a settle of its own, so the outputs after a step cost nothing.
   The model's refresh plans are straight assignments (the patch checks this), so settling an
   already settled instance again would give the same bits: the cache changes no value.
   @FMI@DoStep keeps the derivative at the end of its last substep (Dormand-Prince's seventh
   stage, "first same as last"); the next @FMI@DoStep starts from it instead of evaluating the
   model at the same state again, unless anything but getters was called in between. */

/* Forget the settled values (and, unless keep_start, the derivative the next step starts from). */
static void kx_invalidate(ModelInstance* m, bool keep_start) {
    m->kx_settled = false;
    m->kx_derivatives_settled = false;
    if (!keep_start) m->kx_has_start_derivative = false;
}

/* The derivatives at the current state, evaluated once per change (derivative value references). */
static @FMI@Status kx_settled_derivatives(ModelInstance* m) {
    if (m->kx_derivatives_settled) return @FMI@OK;
    if (evaluate_derivatives(m) != @FMI@OK) return @FMI@Error;
    m->kx_derivatives_settled = true;
    return @FMI@OK;
}

/* kaxan extension (not part of FMI): how often this instance settled its values and evaluated
   its derivatives since instantiation; lets a test count evaluations per call. */
FMI_EXPORT void kaxan_evaluation_counts(@INSTANCE@ c, unsigned long long counts[2]) {
    const ModelInstance* m = c;
    if (!m || !counts) return;
    counts[0] = m->kx.settles;
    counts[1] = m->kx.evaluations;
}
