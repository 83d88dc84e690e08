/* ---- kaxan-build patch "chebyshev-steps" (runner/build/csrc/common/rkc.c) ------------------
   @FMI@DoStep of a model built with integrator = "rkc" (fmus/manifest.toml) takes its
   error-controlled substeps with RKC, the second-order Runge-Kutta-Chebyshev method of
   Sommeijer, Shampine and Verwer (1997), "RKC: An explicit solver for parabolic PDEs",
   J. Comput. Appl. Math. 88, 315-326, instead of Dormand-Prince 5(4).

   Why: a model whose stiffness lies on the negative real axis (the umbilical's axial damping:
   its highest modes are overdamped, eigenvalues down to -6000 1/s, while every oscillatory
   mode is slower than 100 rad/s) holds Dormand-Prince, whose real stability interval is 3.3,
   to substeps of 0.5 ms whatever the tolerance. An s-stage RKC step is stable on [-beta(s), 0]
   (damped Chebyshev polynomials, eq. 2.2 of the paper), so the number of stages grows with the
   square root of h * rho and the substep is set by the accuracy asked. The damping is
   eps = 5, not the paper's 2/13 (made for parabolic problems): beta(s) = 0.43 s^2 instead of
   0.65 s^2, but the stability polynomial is at most 0.4 in magnitude over [-beta, -0.1 beta]
   (s >= 6) instead of 0.95, so what a substep leaves in the stiff modes (the cable's tension)
   is damped out instead of lingering: with 2/13 a hanging cable's tension wandered by 0.5 %
   at tolerance 1e-3, with 5 it settles on the catenary's as Dormand-Prince's does.

   The step (eqs. 2.1-2.4): w0 = 1 + eps/s^2, w1 = T_s'(w0)/T_s''(w0), b_j = T_j''(w0)/T_j'(w0)^2
   (b_0 = b_1 = b_2), a_j = 1 - b_j T_j(w0);
     Y_0 = y_n,  Y_1 = Y_0 + b_1 w1 h F(Y_0),
     Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_{j-1} + nu_j Y_{j-2} + mut_j h F(Y_{j-1}) + gam_j h F(Y_0),
     mu_j = 2 b_j w0/b_{j-1}, nu_j = -b_j/b_{j-2}, mut_j = 2 b_j w1/b_{j-1}, gam_j = -a_{j-1} mut_j,
   y_{n+1} = Y_s; its local error estimate (eq. 2.6) is (12 (y_n - y_{n+1}) + 6 h (F_n + F_{n+1}))/15,
   in the max norm of Dormand-Prince's (scale tol * (1 + max(|y_n|, |y_{n+1}|))); the next substep
   h * min(max(0.8 err^(-1/3), 0.1), 10), not more than h right after a rejection (Hairer,
   Norsett and Wanner I, section II.4). F(y_{n+1}) is the next substep's F(Y_0) (and, kept by
   derivative-reuse, the next communication step's). s is the fewest stages with
   beta(s) = (1 + w0) T_s''(w0)/T_s'(w0) >= h rho (0.36 s^2 at s = 2, 0.43 s^2 from s = 6), with
   rho the spectral radius of the Jacobian from a nonlinear power method (section 4 of the paper):
   F(y + v) - F(y) iterated from the last eigenvector, 1.2 times the converged ratio, estimated
   again every KX_RKC_RHO_AGE accepted substeps and after a rejected one. rho, its eigenvector,
   their age and the first substep's size are fields of ModelInstance: an FMU state restores
   them, fmi*Reset forgets them, so a run's bits depend on its own calls only.

   Dense output (dense-record): the samples inside an accepted substep come from the cubic
   Hermite interpolant of (y_n, F_n, y_{n+1}, F_{n+1}), third order, above RKC's second.
   kaxan_integrator(instance, 1) switches an instance to Dormand-Prince (rumoca's integrator,
   the reference the bench and the tests compare with); 0 back to RKC. */
#define KX_RKC_EPS 5.0
#define KX_RKC_MAX_STAGES 250
#define KX_RKC_RHO_AGE 25UL
#define KX_RKC_RHO_ITERATIONS 30
#define KX_RKC_MAX_REJECTED 20UL      /* substeps rejected in a row: then Dormand-Prince */
#define KX_RKC_FALLBACK_STEPS 100UL   /* steps Dormand-Prince takes after RKC gave one up */

static double kx_rkc_norm(const double* v) {
    double sum = 0.0;
    for (size_t i = 0; i < STATE_LEN; ++i) sum += v[i] * v[i];
    return sqrt(sum);
}

/* The derivative at (t, y) into f (m->y holds y afterwards). */
static @FMI@Status kx_rkc_derivative(ModelInstance* m, double t, const double* y, double* f) {
    for (size_t i = 0; i < STATE_LEN; ++i) m->y[i] = y[i];
    m->time = t;
    if (evaluate_derivatives(m) != @FMI@OK) return @FMI@Error;
    for (size_t i = 0; i < STATE_LEN; ++i) f[i] = m->derivative[i];
    return @FMI@OK;
}

/* The spectral radius of dF/dy at (t, y) whose derivative is f0 (nonlinear power method). */
static @FMI@Status kx_rkc_spectral_radius(ModelInstance* m, double t, const double* y, const double* f0) {
    double v[STATE_LEN], yv[STATE_LEN], fv[STATE_LEN];
    double* start = m->kx_rkc_vector;
    if (!(kx_rkc_norm(start) > 0.0)) {         /* no eigenvector yet: the derivative, else a pattern */
        const bool moving = kx_rkc_norm(f0) > 0.0;
        for (size_t i = 0; i < STATE_LEN; ++i) start[i] = moving ? f0[i] : (i % 2 ? -1.0 : 1.0);
    }
    const double ynorm = kx_rkc_norm(y);
    const double size = ynorm > 0.0 ? ynorm * 1.4901161193847656e-08 : 1.4901161193847656e-08;   /* sqrt(eps) */
    const double scale = size / kx_rkc_norm(start);
    for (size_t i = 0; i < STATE_LEN; ++i) v[i] = start[i] * scale;
    double rho = 0.0;
    bool converged = false;
    for (int iteration = 0; iteration < KX_RKC_RHO_ITERATIONS && !converged; ++iteration) {
        for (size_t i = 0; i < STATE_LEN; ++i) yv[i] = y[i] + v[i];
        if (kx_rkc_derivative(m, t, yv, fv) != @FMI@OK) return @FMI@Error;
        for (size_t i = 0; i < STATE_LEN; ++i) fv[i] -= f0[i];
        const double dfnorm = kx_rkc_norm(fv), previous = rho;
        rho = dfnorm / size;
        if (!(dfnorm > 0.0)) { rho = 0.0; converged = true; break; }   /* F does not depend on y here */
        for (size_t i = 0; i < STATE_LEN; ++i) v[i] = fv[i] * (size / dfnorm);
        converged = iteration > 0 && fabs(rho - previous) <= 0.01 * fmax(rho, previous);
    }
    /* a complex dominant pair (oscillatory stiffness) keeps the ratio from settling: Chebyshev
       stages are no help there (the caller leaves the step to Dormand-Prince) */
    if (!converged) return @FMI@Discard;
    for (size_t i = 0; i < STATE_LEN; ++i) m->kx_rkc_vector[i] = v[i];
    m->kx_rkc_rho = 1.2 * rho;
    m->kx_rkc_age = 0;
    for (size_t i = 0; i < STATE_LEN; ++i) m->y[i] = y[i];   /* the state the step starts from */
    return @FMI@OK;
}

/* The dense sink's samples in (t, t1] but the last, from the cubic Hermite interpolant. */
static void kx_rkc_dense_substep(ModelInstance* m, double t, double h, double t1, const double* y0,
                                 const double* f0, const double* y1, const double* f1) {
    KxDenseSink* s = m->kx.dense;
    while (s->next + 1 < s->count) {
        const double ts = s->t0 + (double)(s->k0 + s->next + 1) * s->h;
        if (ts > t1) break;
        const double u = fmin(fmax((ts - t) / h, 0.0), 1.0), u2 = u * u, u3 = u2 * u;
        const double h00 = 2.0 * u3 - 3.0 * u2 + 1.0, h10 = u3 - 2.0 * u2 + u, h01 = -2.0 * u3 + 3.0 * u2, h11 = u3 - u2;
        double* y = s->states[s->next];
        for (size_t i = 0; i < STATE_LEN; ++i) y[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
        ++s->next;
    }
}

/* The real stability interval [-beta, 0] of s damped stages: (1 + w0) T_s''(w0) / T_s'(w0). */
static double kx_rkc_beta(size_t s) {
    const double w0 = 1.0 + KX_RKC_EPS / ((double)s * (double)s);
    double T0 = 1.0, T1 = w0, d0 = 0.0, d1 = 1.0, e0 = 0.0, e1 = 0.0;
    for (size_t j = 2; j <= s; ++j) {
        const double T2 = 2.0 * w0 * T1 - T0, d2 = 2.0 * T1 + 2.0 * w0 * d1 - d0, e2 = 4.0 * d1 + 2.0 * w0 * e1 - e0;
        T0 = T1; T1 = T2; d0 = d1; d1 = d2; e0 = e1; e1 = e2;
    }
    return (1.0 + w0) * e1 / d1;
}

/* The fewest stages (at least 2) stable for h * rho; KX_RKC_MAX_STAGES + 1 if none is. */
static size_t kx_rkc_stages(double hrho) {
    size_t s = (size_t)sqrt(hrho / 0.44);          /* beta(s) < 0.44 s^2: no fewer than this */
    if (s < 2) s = 2;
    while (s <= KX_RKC_MAX_STAGES && kx_rkc_beta(s) < hrho) ++s;
    return s;
}

static @FMI@Status integrate_rkc(ModelInstance* m, double start, double step, bool* unsuited) {
    double y0[STATE_LEN], f0[STATE_LEN], f1[STATE_LEN], ym2[STATE_LEN];
    double T[KX_RKC_MAX_STAGES + 1], dT[KX_RKC_MAX_STAGES + 1], ddT[KX_RKC_MAX_STAGES + 1], b[KX_RKC_MAX_STAGES + 1];
    const size_t n = STATE_LEN;
    const double tol = m->tolerance > 0.0 ? m->tolerance : @DEFAULT_TOLERANCE@;   /* none defined: the DefaultExperiment's */
    const double end = start + step;
    double t = start;
    double h = m->rmc_cs_substep > 0.0 ? fmin(m->rmc_cs_substep, step) : step;
    /* the first substep after new inputs starts from the size the last first substep was
       accepted with: the inputs' jump at a communication point makes it fail from the size the
       smooth inside of the step proposes, every other step (a fifth of the evaluations) */
    if (m->kx_rkc_first > 0.0 && m->kx_rkc_first < h) h = m->kx_rkc_first;
    bool first = true;
    unsigned long rejected = 0, attempt = 0, in_a_row = 0;
    for (size_t i = 0; i < n; ++i) y0[i] = m->y[i];
    /* derivative-reuse: a derivative of equations that read the time only at that very time */
    m->kx_time_read = false;
    if (m->kx_has_start_derivative && (!m->kx_start_derivative_timed || start == m->time)) {
        for (size_t i = 0; i < n; ++i) f0[i] = m->kx_start_derivative[i];
    } else if (kx_rkc_derivative(m, t, y0, f0) != @FMI@OK) {
        *unsuited = true;
        return @FMI@Error;
    }
    m->kx_has_start_derivative = false;
    bool fresh = false;                           /* rho estimated at this substep's start */
    bool retry = false;                           /* the substep before was rejected */
    for (; t < end; ++attempt) {
        const bool last = h >= end - t;
        if (last) h = end - t;
        if (!(h > 0.0) || t + h == t) { *unsuited = true; return @FMI@Error; }
        if (!(m->kx_rkc_rho > 0.0) || m->kx_rkc_age >= KX_RKC_RHO_AGE) {
            if (kx_rkc_spectral_radius(m, t, y0, f0) != @FMI@OK) { *unsuited = true; return @FMI@Error; }
            fresh = true;
        }
        size_t s = kx_rkc_stages(h * m->kx_rkc_rho);
        if (s > KX_RKC_MAX_STAGES) {             /* too stiff for one substep of this size: shorter */
            s = KX_RKC_MAX_STAGES;
            h = kx_rkc_beta(s) / m->kx_rkc_rho;
        }
        const bool final = last && h >= end - t;
        /* Chebyshev polynomials of the first kind and their derivatives at w0 */
        const double w0 = 1.0 + KX_RKC_EPS / ((double)s * (double)s);
        T[0] = 1.0; T[1] = w0; dT[0] = 0.0; dT[1] = 1.0; ddT[0] = 0.0; ddT[1] = 0.0;
        for (size_t j = 2; j <= s; ++j) {
            T[j] = 2.0 * w0 * T[j - 1] - T[j - 2];
            dT[j] = 2.0 * T[j - 1] + 2.0 * w0 * dT[j - 1] - dT[j - 2];
            ddT[j] = 4.0 * dT[j - 1] + 2.0 * w0 * ddT[j - 1] - ddT[j - 2];
        }
        const double w1 = dT[s] / ddT[s];
        for (size_t j = 2; j <= s; ++j) b[j] = ddT[j] / (dT[j] * dT[j]);
        b[0] = b[1] = b[2];
        /* the stages, Y_{j-1} in m->y where the model reads it and Y_{j-2} in ym2; F(Y_{j-1}) is
           evaluated at t + c_{j-1} h, c_j = w1 T_j''/T_j' (c_1 = c_2/T_2'), c_s = 1 */
        double c_prev = w1 * ddT[2] / dT[2] / dT[2];
        const double mut1 = b[1] * w1;
        for (size_t i = 0; i < n; ++i) { ym2[i] = y0[i]; m->y[i] = y0[i] + mut1 * h * f0[i]; }
        bool evaluated = true;                   /* false: a stage left the model's domain */
        for (size_t j = 2; j <= s && evaluated; ++j) {
            m->time = t + c_prev * h;
            if (evaluate_derivatives(m) != @FMI@OK) { evaluated = false; break; }
            const double mu = 2.0 * b[j] * w0 / b[j - 1], nu = -b[j] / b[j - 2], mut = 2.0 * b[j] * w1 / b[j - 1];
            const double gam = -(1.0 - b[j - 1] * T[j - 1]) * mut, keep = 1.0 - mu - nu;
            const double* f = m->derivative;
            for (size_t i = 0; i < n; ++i) {
                const double previous = m->y[i];
                m->y[i] = keep * y0[i] + mu * previous + nu * ym2[i] + mut * h * f[i] + gam * h * f0[i];
                ym2[i] = previous;
            }
            c_prev = j == s ? 1.0 : w1 * ddT[j] / dT[j];
        }
        /* F at the substep's end: the error estimate, the next substep's start; at the step's end
           it also settles the values the step ends with (last-stage-settle) */
        m->time = final ? end : t + h;
        evaluated = evaluated && (!final || settle_values(m) == @FMI@OK) && evaluate_derivatives(m) == @FMI@OK;
        const double* y1 = m->y;
        for (size_t i = 0; i < n; ++i) f1[i] = m->derivative[i];
        /* an unstable substep (rho grew since its estimate) can leave the model's domain before
           its end: rejected as one whose error is infinite */
        double error = evaluated ? 0.0 : INFINITY;
        for (size_t i = 0; i < n && evaluated; ++i) {    /* max |estimate_i| / (tol (1 + max(|y0_i|, |y1_i|))) */
            const double estimate = (12.0 * (y0[i] - y1[i]) + 6.0 * h * (f0[i] + f1[i])) / 15.0;
            const double a0 = fabs(y0[i]), a1 = fabs(y1[i]);
            const double ratio = fabs(estimate) / (tol + tol * (a0 > a1 ? a0 : a1));
            if (!(ratio <= error)) error = isfinite(ratio) ? ratio : INFINITY;
        }
        double factor = error > 0.0 ? fmin(fmax(0.8 * pow(error, -1.0 / 3.0), 0.1), 10.0) : 10.0;
        if (error <= 1.0 && retry && factor > 1.0) factor = 1.0;   /* no growth right after a rejection */
        retry = error > 1.0;
        if (error <= 1.0) {
            if (first) { m->kx_rkc_first = h * fmin(factor, 1.2); first = false; }
            in_a_row = 0;
            if (m->kx.dense) kx_rkc_dense_substep(m, t, h, final ? end : t + h, y0, f0, y1, f1);   /* dense-record */
            for (size_t i = 0; i < n; ++i) { y0[i] = y1[i]; f0[i] = f1[i]; }
            t = final ? end : t + h;
            ++m->kx_rkc_age;
            fresh = false;
            if (!final) m->rmc_cs_substep = h * factor;
        } else {
            for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];
            m->time = t;
            m->kx_settled = false;               /* the settled end was rejected */
            ++rejected;
            if (++in_a_row > KX_RKC_MAX_REJECTED) { *unsuited = true; return @FMI@Error; }
            if (!fresh) m->kx_rkc_age = KX_RKC_RHO_AGE;   /* perhaps rho grew: estimate it again */
        }
        h *= factor;
    }
    for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];
    m->time = end;
    kx_step_done(m, start, step, attempt, rejected);
    for (size_t i = 0; i < n; ++i) m->kx_start_derivative[i] = f0[i];   /* derivative-reuse */
    m->kx_has_start_derivative = true;
    m->kx_start_derivative_timed = m->kx_time_read;
    return settle_assertion_event(m);
}

/* The integrator of this instance's co-simulation steps (chebyshev-steps). RKC gives a step
   up when an evaluation fails (a stage left the model's domain) or more than
   KX_RKC_MAX_REJECTED of its substeps in a row are rejected: the stiffness is not where Chebyshev stages
   help (oscillatory, e.g. a cable of EA = 1e7 or more held taut: eigenvalues far off the real
   axis, which only an explicit step short enough for their frequency resolves; the power
   method does not settle on them either, which gives the step up too). The step starts again
   from where it began with Dormand-Prince, which also takes the next KX_RKC_FALLBACK_STEPS
   steps; then RKC tries again, with a new estimate of the spectral radius. */
static @FMI@Status kx_integrate(ModelInstance* m, double start, double step) {
    if (m->kx.dormand_prince) return integrate_dopri5(m, start, step);
    if (m->kx_rkc_fallback > 0) {
        --m->kx_rkc_fallback;
        return integrate_dopri5(m, start, step);
    }
    double y[Y_LEN];
    memcpy(y, m->y, sizeof y);
    const double substep = m->rmc_cs_substep;
    const bool reuse = m->kx_has_start_derivative;
    const size_t samples = m->kx.dense ? m->kx.dense->next : 0;
    bool unsuited = false;
    const @FMI@Status status = integrate_rkc(m, start, step, &unsuited);
    if (!unsuited) return status;
    memcpy(m->y, y, sizeof y);
    m->time = start;
    m->rmc_cs_substep = substep;
    m->kx_has_start_derivative = reuse;
    m->kx_settled = false;
    if (m->kx.dense) m->kx.dense->next = samples;
    m->kx_rkc_fallback = KX_RKC_FALLBACK_STEPS;
    m->kx_rkc_rho = 0.0;
    kx_log(m, @FMI@OK, "step", "@FMI@DoStep(%.9g s, %.9g s): the Runge-Kutta-Chebyshev substeps gave up "
           "(oscillatory stiffness, or the model left its domain); Dormand-Prince takes this step and the "
           "next %lu", start, step, (unsigned long)KX_RKC_FALLBACK_STEPS);
    return integrate_dopri5(m, start, step);
}

/* kaxan extension (not part of FMI): 1 = step this instance with Dormand-Prince (rumoca's
   integrator), 0 = with RKC (the model's). For comparisons; -1 if c is NULL. */
FMI_EXPORT int kaxan_integrator(@INSTANCE@ c, int dormand_prince) {
    ModelInstance* m = c;
    if (!m) return -1;
    m->kx.dormand_prince = dormand_prince != 0;
    kx_invalidate(m, false);
    return 0;
}
