/* kaxan_fmi2RecordDense: kaxan_fmi2Record's arguments and results (csrc/fmi2/record.c), the
   samples from the integrator's continuous extension (csrc/common/dense.c). */
static fmi2Status kx_dense_read2(ModelInstance* m, double* row, void* context) {
    const fmi2ValueReference* const* vr = context;
    return fmi2GetReal(m, vr[0], (size_t)(vr[1] - vr[0]), row);
}

FMI_EXPORT fmi2Status kaxan_fmi2RecordDense(fmi2Component c, fmi2Real t0, fmi2Real h, unsigned long long k0,
                                            size_t steps, const fmi2ValueReference vr[], size_t nvr,
                                            fmi2Real out[], size_t* steps_done, size_t* rows_done) {
    ModelInstance* m = c;
    size_t index[KX_DENSE_MAX_DIRECT];
    if (!m || m->type != fmi2CoSimulation || m->kx.dense || !(h > 0.0) || !isfinite(t0) || (nvr && !vr) || !out)
        return kaxan_fmi2Record(c, t0, h, k0, steps, vr, nvr, out, steps_done, rows_done);   /* its checks */
    const bool direct = kx_dense_direct(vr, nvr, index);
    const fmi2ValueReference* span[2] = {vr, vr + nvr};
    KxDenseSink sink;
    size_t j = 0;
    while (j < steps) {
        const size_t n = steps - j < KX_DENSE_CHUNK ? steps - j : KX_DENSE_CHUNK;
        const double start = t0 + (double)(k0 + j) * h, stop = t0 + (double)(k0 + j + n) * h;
        sink.t0 = t0; sink.h = h; sink.k0 = k0 + j; sink.count = n; sink.next = 0;
        kx_invalidate(m, true);
        m->kx.dense = &sink;
        fmi2Status status = kx_rumoca_fmi2DoStep(c, start, stop - start, fmi2True);
        m->kx.dense = NULL;
        if (status > fmi2Warning) {     /* rolled back: step the rest sample by sample */
            size_t taken = 0, rows = 0;
            status = kaxan_fmi2Record(c, t0, h, k0 + j, steps - j, vr, nvr, out + j * nvr, &taken, &rows);
            if (steps_done) *steps_done = j + taken;
            if (rows_done) *rows_done = j + rows;
            return status;
        }
        status = kx_dense_rows(m, &sink, direct, index, nvr, out + j * nvr, nvr, kx_dense_read2, span);
        if (status <= fmi2Warning) status = fmi2GetReal(c, vr, nvr, out + (j + n - 1) * nvr);
        if (status > fmi2Warning) {
            if (steps_done) *steps_done = j + n;
            if (rows_done) *rows_done = j;
            return status;
        }
        j += n;
    }
    if (steps_done) *steps_done = steps;
    if (rows_done) *rows_done = steps;
    return fmi2OK;
}
