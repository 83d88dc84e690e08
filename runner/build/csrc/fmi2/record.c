/* ---- kaxan-build patch "batch-record" (runner/build/csrc/fmi2/record.c) ---------------------
   kaxan extension (not part of FMI): `steps` communication steps and the Reals `vr` after each,
   in one call, so that a batch run (kaxan sweep) pays one call from its interpreter per batch
   instead of two per step. It is a plain loop over this FMU's own exported fmi2DoStep and
   fmi2GetReal (so every check, message and cache of those applies): step j goes from
   t0 + (k0 + j)*h to the next point (the same arithmetic as the caller's grid) and its outputs
   go to out[j*nvr .. j*nvr + nvr - 1]. It stops at the first call that answers Discard, Error
   or Fatal and returns that status; *steps_done counts the steps taken (a step whose outputs
   could not be read is counted), *rows_done the rows written. */
FMI_EXPORT fmi2Status kaxan_fmi2Record(fmi2Component c, fmi2Real t0, fmi2Real h, unsigned long long k0,
                                       size_t steps, const fmi2ValueReference vr[], size_t nvr,
                                       fmi2Real out[], size_t* steps_done, size_t* rows_done) {
    size_t j = 0, taken = 0;
    fmi2Status status = fmi2OK;
    for (; j < steps; ++j) {
        status = fmi2DoStep(c, t0 + (double)(k0 + j) * h, h, fmi2True);
        if (status > fmi2Warning) break;
        taken = j + 1;
        status = fmi2GetReal(c, vr, nvr, out + j * nvr);
        if (status > fmi2Warning) break;
    }
    if (steps_done) *steps_done = taken;
    if (rows_done) *rows_done = j;
    return status > fmi2Warning ? status : fmi2OK;
}
