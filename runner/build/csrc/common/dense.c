/* ---- kaxan-build patch "dense-record" (runner/build/csrc/common/dense.c) ------------------
   kaxan extension (not part of FMI): kaxan_@FMI@RecordDense writes the same grid of samples as
   kaxan_@FMI@Record (sample j after step j, at t0 + (k0 + j + 1)*h, inputs held), but without
   stopping the integrator at every sample. Up to KX_DENSE_CHUNK samples are one
   error-controlled communication step, whose substeps are as long as the tolerance allows
   (about 60 ms in test mode, against a 10 ms grid), and the samples inside a substep come from
   Dormand-Prince's continuous extension of order 4 (Shampine 1986; Hairer, Norsett and Wanner,
   Solving ODEs I, section II.6), which costs no model evaluation. A sample's outputs that are
   states or time are read from the interpolated state; any other output settles the model
   there (one evaluation per sample). The result is the integrator's solution at its
   tolerance, not the bits of stepping sample by sample: the two differ by the order of the
   tolerance. A chunk that fails is rolled back and the rest of the batch is stepped by
   kaxan_@FMI@Record, so a failure is found and reported at its step, as there. */
#define KX_DENSE_CHUNK 64
#define KX_DENSE_MAX_DIRECT 64   /* outputs read from the interpolated state in one call, at most */

typedef struct KxDenseSink {
    double t0, h;                  /* sample i of the chunk is at t0 + (k0 + i + 1)*h */
    unsigned long long k0;
    size_t count, next;            /* samples in the chunk; interpolated so far */
    double states[KX_DENSE_CHUNK][STATE_LEN];
} KxDenseSink;

/* integrate_dopri5, for an accepted substep from (t, y0) of size h that ends at t1, with its
   seven stage derivatives k: the chunk's samples in (t, t1], except the last one (the state the
   step ends with, read after it). y(t + theta*h) = y0 + h*sum_j b_j(theta)*k_j with
   b_j(theta) = theta*(p_j1 + theta*(p_j2 + theta*(p_j3 + theta*p_j4))); b_j(1) are the
   fifth-order weights, so theta = 1 gives the substep's own solution. */
static void kx_dense_substep(ModelInstance* m, double t, double h, double t1, const double* y0,
                             double k[7][STATE_LEN]) {
    static const double p[7][4] = {
        {1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0},
        {0.0, 0.0, 0.0, 0.0},
        {0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0},
        {0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0},
        {0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0},
        {0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0},
        {0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0}};
    KxDenseSink* s = m->kx.dense;
    while (s->next + 1 < s->count) {
        const double ts = s->t0 + (double)(s->k0 + s->next + 1) * s->h;
        if (ts > t1) break;
        const double theta = fmin(fmax((ts - t) / h, 0.0), 1.0);
        double w[7];
        for (size_t j = 0; j < 7; ++j)
            w[j] = h * theta * (p[j][0] + theta * (p[j][1] + theta * (p[j][2] + theta * p[j][3])));
        double* y = s->states[s->next];
        for (size_t i = 0; i < STATE_LEN; ++i) {
            double sum = 0.0;
            for (size_t j = 0; j < 7; ++j) sum += w[j] * k[j][i];
            y[i] = y0[i] + sum;
        }
        ++s->next;
    }
}

/* Outputs that copy a state (kaxan build's state_aliases: z = eta[3] through copy equations):
   (output, state, element) value references, read from the interpolated state like the state. */
typedef struct { unsigned output, state, element; } KxStateAlias;
static const KxStateAlias kx_state_aliases[] = {@ALIASES@};
static const size_t kx_state_alias_count = @ALIAS_COUNT@;

/* The state index whose value vr reads (STATE_LEN: the time), or -1 if it needs a settle. */
static long kx_dense_state_index(unsigned vr) {
    const size_t nrefs = sizeof rmc_value_references / sizeof rmc_value_references[0];
    size_t offset = 0;
    for (size_t a = 0; a < kx_state_alias_count; ++a)
        if (kx_state_aliases[a].output == vr) { vr = kx_state_aliases[a].state; offset = kx_state_aliases[a].element; break; }
    if (vr >= nrefs) return -1;
    const RmcValueReference* ref = &rmc_value_references[vr];
    if (ref->column == RMC_COLUMN_TIME && offset == 0) return STATE_LEN;
    if (ref->column == RMC_COLUMN_Y && ref->access == RMC_ACCESS_STATE && offset < @REF_COUNT@
        && @REF_FIRST@ + offset < STATE_LEN)
        return (long)(@REF_FIRST@ + offset);
    return -1;
}

/* Whether every one of the nvr outputs is a state, a copy of one or the time (then index[r]
   is its state index, STATE_LEN for the time): the rows need no settle. */
static bool kx_dense_direct(const unsigned* vr, size_t nvr, size_t index[KX_DENSE_MAX_DIRECT]) {
    if (nvr > KX_DENSE_MAX_DIRECT) return false;
    for (size_t r = 0; r < nvr; ++r) {
        const long state = kx_dense_state_index(vr[r]);
        if (state < 0) return false;
        index[r] = (size_t)state;
    }
    return true;
}

/* The outputs of the chunk's samples (all but the last) into out (row stride `stride`):
   from the interpolated states if `direct` (every output a state or time: index[r] is the
   state's index, or STATE_LEN for time), else by settling the model at each sample and reading
   through @GET_FLOAT@ (read(c, row)). The instance is left as the step left it. */
static @FMI@Status kx_dense_rows(ModelInstance* m, const KxDenseSink* s, bool direct, const size_t* index,
                                 size_t nvr, double* out, size_t stride,
                                 @FMI@Status (*read)(ModelInstance* m, double* row, void* context), void* context) {
    if (direct) {
        for (size_t i = 0; i + 1 < s->count; ++i)
            for (size_t r = 0; r < nvr; ++r)
                out[i * stride + r] = index[r] < STATE_LEN ? s->states[i][index[r]]
                                                           : s->t0 + (double)(s->k0 + i + 1) * s->h;
        return @FMI@OK;
    }
    double end_y[Y_LEN];
    const double end_time = m->time;
    const bool settled = m->kx_settled, derivatives_settled = m->kx_derivatives_settled;
    memcpy(end_y, m->y, sizeof end_y);
    @FMI@Status status = @FMI@OK;
    for (size_t i = 0; i + 1 < s->count && status <= @FMI@Warning; ++i) {
        memcpy(m->y, s->states[i], sizeof s->states[i]);
        m->time = s->t0 + (double)(s->k0 + i + 1) * s->h;
        kx_invalidate(m, true);          /* keeps the derivative the next step starts from */
        status = read(m, out + i * stride, context);
    }
    memcpy(m->y, end_y, sizeof end_y);   /* back to the end of the step, settled as it was */
    m->time = end_time;
    m->kx_settled = settled;
    m->kx_derivatives_settled = derivatives_settled;
    return status;
}
