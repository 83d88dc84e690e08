/* kaxan_fmi3RecordDense: kaxan_fmi3Record's arguments and results (csrc/fmi3/record.c), the
   samples from the integrator's continuous extension (csrc/common/dense.c). */
/* Outputs that copy a state (kaxan build's state_aliases: z = eta[3] through copy equations):
   (output, state, element) value references, read from the interpolated state like the state. */
typedef struct { unsigned output, state, element; } KxStateAlias;
static const KxStateAlias kx_state_aliases[] = {@ALIASES@};
static const size_t kx_state_alias_count = @ALIAS_COUNT@;

/* The state index whose value vr reads (STATE_LEN: the time), or -1 if it needs a settle. */
static long kx_dense_state_index(fmi3ValueReference vr) {
    const size_t nrefs = sizeof rmc_value_references / sizeof rmc_value_references[0];
    size_t offset = 0;
    for (size_t a = 0; a < kx_state_alias_count; ++a)
        if (kx_state_aliases[a].output == vr) { vr = kx_state_aliases[a].state; offset = kx_state_aliases[a].element; break; }
    if (vr >= nrefs) return -1;
    const RmcValueReference* ref = &rmc_value_references[vr];
    if (ref->column == RMC_COLUMN_TIME && offset == 0) return STATE_LEN;
    if (ref->column == RMC_COLUMN_Y && ref->access == RMC_ACCESS_STATE && offset < ref->count && ref->base + offset < STATE_LEN)
        return (long)(ref->base + offset);
    return -1;
}

typedef struct { const fmi3ValueReference* vr; size_t nvr, nvalues; } KxDenseRead3;

static fmi3Status kx_dense_read3(ModelInstance* m, double* row, void* context) {
    const KxDenseRead3* r = context;
    return fmi3GetFloat64(m, r->vr, r->nvr, row, r->nvalues);
}

FMI_EXPORT fmi3Status kaxan_fmi3RecordDense(fmi3Instance instance, fmi3Float64 t0, fmi3Float64 h, unsigned long long k0,
                                            size_t steps, const fmi3ValueReference vr[], size_t nvr, size_t nvalues,
                                            fmi3Float64 out[], size_t* steps_done, size_t* rows_done) {
    ModelInstance* m = instance;
    size_t index[64];
    bool direct = nvr <= 64 && nvalues == nvr;
    if (!m || m->type != INTERFACE_CS || m->kx.dense || !(h > 0.0) || !isfinite(t0) || (nvr && !vr) || !out)
        return kaxan_fmi3Record(instance, t0, h, k0, steps, vr, nvr, nvalues, out, steps_done, rows_done);
    for (size_t r = 0; r < nvr && direct; ++r) {
        const long state = kx_dense_state_index(vr[r]);
        if (state < 0) direct = false;
        else index[r] = (size_t)state;
    }
    KxDenseRead3 reader = {vr, nvr, nvalues};
    KxDenseSink sink;
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 last = t0;
    size_t j = 0;
    while (j < steps) {
        const size_t n = steps - j < KX_DENSE_CHUNK ? steps - j : KX_DENSE_CHUNK;
        const double start = t0 + (double)(k0 + j) * h, stop = t0 + (double)(k0 + j + n) * h;
        sink.t0 = t0; sink.h = h; sink.k0 = k0 + j; sink.count = n; sink.next = 0;
        kx_invalidate(m, true);
        m->kx.dense = &sink;
        fmi3Status status = kx_rumoca_fmi3DoStep(instance, start, stop - start, fmi3True, &event, &terminate, &early, &last);
        m->kx.dense = NULL;
        if (status > fmi3Warning) {     /* rolled back: step the rest sample by sample */
            size_t taken = 0, rows = 0;
            status = kaxan_fmi3Record(instance, t0, h, k0 + j, steps - j, vr, nvr, nvalues, out + j * nvalues,
                                      &taken, &rows);
            if (steps_done) *steps_done = j + taken;
            if (rows_done) *rows_done = j + rows;
            return status;
        }
        status = kx_dense_rows(m, &sink, direct, index, nvr, out + j * nvalues, nvalues, kx_dense_read3, &reader);
        if (status <= fmi3Warning) status = fmi3GetFloat64(instance, vr, nvr, out + (j + n - 1) * nvalues, nvalues);
        if (status > fmi3Warning) {
            if (steps_done) *steps_done = j + n;
            if (rows_done) *rows_done = j;
            return status;
        }
        j += n;
    }
    if (steps_done) *steps_done = steps;
    if (rows_done) *rows_done = steps;
    return fmi3OK;
}
