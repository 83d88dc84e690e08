/* kaxan_fmi3RecordDense: kaxan_fmi3Record's arguments and results (csrc/fmi3/record.c), the
   samples from the integrator's continuous extension (csrc/common/dense.c). */
typedef struct { const fmi3ValueReference* vr; size_t nvr, nvalues; } KxDenseRead3;

static fmi3Status kx_dense_read3(ModelInstance* m, double* row, void* context) {
    const KxDenseRead3* r = context;
    return fmi3GetFloat64(m, r->vr, r->nvr, row, r->nvalues);
}

FMI_EXPORT fmi3Status kaxan_fmi3RecordDense(fmi3Instance instance, fmi3Float64 t0, fmi3Float64 h, unsigned long long k0,
                                            size_t steps, const fmi3ValueReference vr[], size_t nvr, size_t nvalues,
                                            fmi3Float64 out[], size_t* steps_done, size_t* rows_done) {
    ModelInstance* m = instance;
    size_t index[KX_DENSE_MAX_DIRECT];
    if (!m || m->type != INTERFACE_CS || m->kx.dense || !(h > 0.0) || !isfinite(t0) || (nvr && !vr) || !out)
        return kaxan_fmi3Record(instance, t0, h, k0, steps, vr, nvr, nvalues, out, steps_done, rows_done);
    const bool direct = nvalues == nvr && kx_dense_direct(vr, nvr, index);   /* no arrays */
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
