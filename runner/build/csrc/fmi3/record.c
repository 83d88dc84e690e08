/* ---- kaxan-build patch "batch-record" (runner/build/csrc/fmi3/record.c) ---------------------
   kaxan extension (not part of FMI): `steps` communication steps and the Float64s `vr` after
   each, in one call, so that a batch run (kaxan sweep) pays one call from its interpreter per
   batch instead of two per step. It is a plain loop over this FMU's own exported fmi3DoStep and
   fmi3GetFloat64 (every check, message and cache of those applies): step j goes from
   t0 + (k0 + j)*h to the next point and its nvalues outputs go to
   out[j*nvalues .. j*nvalues + nvalues - 1]. It stops at the first call that answers Discard,
   Error or Fatal and returns that status (the step's event and termination flags are not
   looked at, as by the interpreted loop it replaces); *steps_done counts the steps taken (a
   step whose outputs could not be read is counted), *rows_done the rows written. */
FMI_EXPORT fmi3Status kaxan_fmi3Record(fmi3Instance instance, fmi3Float64 t0, fmi3Float64 h, unsigned long long k0,
                                       size_t steps, const fmi3ValueReference vr[], size_t nvr, size_t nvalues,
                                       fmi3Float64 out[], size_t* steps_done, size_t* rows_done) {
    size_t j = 0, taken = 0;
    fmi3Status status = fmi3OK;
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 last = t0;
    for (; j < steps; ++j) {
        status = fmi3DoStep(instance, t0 + (double)(k0 + j) * h, h, fmi3True, &event, &terminate, &early, &last);
        if (status > fmi3Warning) break;
        taken = j + 1;
        status = fmi3GetFloat64(instance, vr, nvr, out + j * nvalues, nvalues);
        if (status > fmi3Warning) break;
    }
    if (steps_done) *steps_done = taken;
    if (rows_done) *rows_done = j;
    return status > fmi3Warning ? status : fmi3OK;
}
