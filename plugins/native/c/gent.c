/*
 * Gent hyperelasticity as a deform material plugin written in C (C99).
 *
 *   Psi = -(mu Jm / 2) ln(1 - (I1bar - 3) / Jm) + kappa/2 (J - 1)^2
 *
 * I1bar = J^(-2/3) tr(F^T F). mu is the shear modulus at rest (Pa), Jm the limiting
 * value of I1bar - 3 (dimensionless; the chains lock as I1bar - 3 -> Jm), kappa the bulk
 * modulus (Pa). Source: A. N. Gent, "A new constitutive relation for rubber", Rubber
 * Chemistry and Technology 69 (1996) 59-61, with the usual decoupled volumetric term.
 * Outside the domain (J <= 0 or I1bar - 3 >= Jm) the energy is +inf and P is NaN.
 *
 * Build by hand:  cc -O2 -shared -fPIC -I include plugins/native/c/gent.c -o libgent_c.so -lm
 * (the workspace build does this in plugins/native/build.rs).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <stdlib.h>

#include "deform_material_plugin.h"

#define STR(s) {(const uint8_t *)(s), sizeof(s) - 1}

/* ---- 3x3 column-major helpers: m[r + 3 c] ---------------------------------------- */

static double det3(const double *f) {
    return f[0] * (f[4] * f[8] - f[7] * f[5]) - f[3] * (f[1] * f[8] - f[7] * f[2]) +
           f[6] * (f[1] * f[5] - f[4] * f[2]);
}

/* F^{-T} = cofactor(F) / det F. */
static void inv_t(const double *f, double j, double *out) {
    out[0] = (f[4] * f[8] - f[5] * f[7]) / j;
    out[1] = (f[5] * f[6] - f[3] * f[8]) / j;
    out[2] = (f[3] * f[7] - f[4] * f[6]) / j;
    out[3] = (f[2] * f[7] - f[1] * f[8]) / j;
    out[4] = (f[0] * f[8] - f[2] * f[6]) / j;
    out[5] = (f[1] * f[6] - f[0] * f[7]) / j;
    out[6] = (f[1] * f[5] - f[2] * f[4]) / j;
    out[7] = (f[2] * f[3] - f[0] * f[5]) / j;
    out[8] = (f[0] * f[4] - f[1] * f[3]) / j;
}

static double ddot(const double *a, const double *b) {
    double s = 0.0;
    for (int i = 0; i < 9; ++i) s += a[i] * b[i];
    return s;
}

/* out = A B^T C for column-major 3x3 matrices. */
static void a_bt_c(const double *a, const double *b, const double *c, double *out) {
    double t[9];
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) {
            double s = 0.0; /* (A B^T)_{rk} = sum_m A_{rm} B_{km} */
            for (int m = 0; m < 3; ++m) s += a[r + 3 * m] * b[k + 3 * m];
            t[r + 3 * k] = s;
        }
    for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q) {
            double s = 0.0;
            for (int k = 0; k < 3; ++k) s += t[r + 3 * k] * c[k + 3 * q];
            out[r + 3 * q] = s;
        }
}

/* ---- the law ------------------------------------------------------------------- */

typedef struct {
    double mu, jm, kappa;
} Gent;

/* W(x) with x = I1bar - 3 and its first two derivatives; returns 0 outside x < Jm. */
static int gent_w(const Gent *g, double x, double *w, double *w1, double *w2) {
    double s = 1.0 - x / g->jm;
    if (!(s > 0.0)) return 0;
    *w = -0.5 * g->mu * g->jm * log(s);
    *w1 = 0.5 * g->mu / s;
    *w2 = 0.5 * g->mu / (g->jm * s * s);
    return 1;
}

static void nan9(double *p) {
    for (int i = 0; i < 9; ++i) p[i] = NAN;
}

static void gent_p(const Gent *g, const double *f, double *p) {
    double j = det3(f);
    if (!(j > 0.0)) { nan9(p); return; }
    double a = pow(j, -2.0 / 3.0), i1 = ddot(f, f), w, w1, w2;
    if (!gent_w(g, a * i1 - 3.0, &w, &w1, &w2)) { nan9(p); return; }
    double fit[9];
    inv_t(f, j, fit);
    double u1 = g->kappa * (j - 1.0);
    for (int i = 0; i < 9; ++i)
        p[i] = w1 * a * (2.0 * f[i] - (2.0 / 3.0) * i1 * fit[i]) + u1 * j * fit[i];
}

/* dP(F)[dF] of P = W' a G + U' J F^-T with a = J^(-2/3), G = 2F - (2/3) I1 F^-T. */
static void gent_dp(const Gent *g, const double *f, const double *df, double *out) {
    double j = det3(f);
    if (!(j > 0.0)) { nan9(out); return; }
    double a = pow(j, -2.0 / 3.0), i1 = ddot(f, f), w, w1, w2;
    if (!gent_w(g, a * i1 - 3.0, &w, &w1, &w2)) { nan9(out); return; }
    double fit[9], dfit[9];
    inv_t(f, j, fit);
    a_bt_c(fit, df, fit, dfit); /* F^-T dF^T F^-T; d(F^-T) = -dfit */
    double tr = ddot(fit, df);  /* tr(F^-1 dF) */
    double di1 = 2.0 * ddot(f, df);
    double da = -(2.0 / 3.0) * a * tr;
    double dj = j * tr;
    double u1 = g->kappa * (j - 1.0), u2 = g->kappa;
    double gm[9], dg[9];
    for (int i = 0; i < 9; ++i) {
        gm[i] = 2.0 * f[i] - (2.0 / 3.0) * i1 * fit[i];
        dg[i] = 2.0 * df[i] - (2.0 / 3.0) * di1 * fit[i] + (2.0 / 3.0) * i1 * dfit[i];
    }
    double dibar = a * ddot(gm, df); /* dI1bar = a G : dF */
    for (int i = 0; i < 9; ++i)
        out[i] = w2 * dibar * a * gm[i] + w1 * da * gm[i] + w1 * a * dg[i] +
                 (u2 * j + u1) * dj * fit[i] - u1 * j * dfit[i];
}

static double gent_psi(const Gent *g, const double *f) {
    double j = det3(f);
    if (!(j > 0.0)) return INFINITY;
    double w, w1, w2;
    if (!gent_w(g, pow(j, -2.0 / 3.0) * ddot(f, f) - 3.0, &w, &w1, &w2)) return INFINITY;
    return w + 0.5 * g->kappa * (j - 1.0) * (j - 1.0);
}

/* ---- the C ABI ----------------------------------------------------------------- */

static void set_error(DeformErrorBuffer *err, const char *msg) {
    if (err == NULL || err->ptr == NULL) return;
    size_t n = strlen(msg);
    if (n > err->capacity) n = err->capacity;
    memcpy(err->ptr, msg, n);
    err->len = n;
}

static int str_is(DeformStrRef s, const char *name) {
    size_t n = strlen(name);
    return s.len == n && (n == 0 || memcmp(s.ptr, name, n) == 0);
}

static const DeformParamSpecAbi PARAMS[] = {
    {.default_ = 0.0, .min = 0.0, .max = INFINITY, .name = STR("mu"), .unit = STR("Pa"),
     .doc = STR("shear modulus at rest"), .has_default = 0, .min_inclusive = 0, .max_inclusive = 0},
    {.default_ = 0.0, .min = 0.0, .max = INFINITY, .name = STR("jm"), .unit = STR("1"),
     .doc = STR("limiting value of I1bar - 3 (chain locking)"), .has_default = 0,
     .min_inclusive = 0, .max_inclusive = 0},
    {.default_ = 0.0, .min = 0.0, .max = INFINITY, .name = STR("kappa"), .unit = STR("Pa"),
     .doc = STR("bulk modulus"), .has_default = 0, .min_inclusive = 0, .max_inclusive = 0},
};

static DeformStatus create(const DeformStrRef *names, const double *values, size_t n,
                           void **out, DeformErrorBuffer *err) {
    if (out == NULL || (n > 0 && (names == NULL || values == NULL))) {
        set_error(err, "gent-c: null argument to create");
        return DeformStatus_BAD_ARGUMENT;
    }
    double v[3] = {NAN, NAN, NAN};
    for (size_t i = 0; i < n; ++i) {
        int k = str_is(names[i], "mu") ? 0 : str_is(names[i], "jm") ? 1 : str_is(names[i], "kappa") ? 2 : -1;
        if (k < 0) {
            set_error(err, "gent-c: unknown parameter (expected mu, jm, kappa)");
            return DeformStatus_INVALID_PARAMS;
        }
        v[k] = values[i];
    }
    for (int k = 0; k < 3; ++k)
        if (!(v[k] > 0.0) || isinf(v[k])) {
            set_error(err, "gent-c: mu, jm and kappa are required, finite and > 0");
            return DeformStatus_INVALID_PARAMS;
        }
    Gent *g = (Gent *)malloc(sizeof(Gent));
    if (g == NULL) {
        set_error(err, "gent-c: out of memory");
        return DeformStatus_FAILED;
    }
    g->mu = v[0];
    g->jm = v[1];
    g->kappa = v[2];
    *out = g;
    return DeformStatus_OK;
}

static void destroy(void *instance) { free(instance); }

#define CHECK(cond)                                                  \
    if (!(cond)) {                                                   \
        set_error(err, "gent-c: null instance or buffer");           \
        return DeformStatus_BAD_ARGUMENT;                           \
    }

static DeformStatus energy(const void *inst, const double *f, size_t n, double *out,
                           DeformErrorBuffer *err) {
    CHECK(inst != NULL && (n == 0 || (f != NULL && out != NULL)));
    for (size_t i = 0; i < n; ++i) out[i] = gent_psi((const Gent *)inst, f + 9 * i);
    return DeformStatus_OK;
}

static DeformStatus first_piola(const void *inst, const double *f, size_t n, double *out,
                                DeformErrorBuffer *err) {
    CHECK(inst != NULL && (n == 0 || (f != NULL && out != NULL)));
    for (size_t i = 0; i < n; ++i) gent_p((const Gent *)inst, f + 9 * i, out + 9 * i);
    return DeformStatus_OK;
}

static DeformStatus differential(const void *inst, const double *f, const double *df, size_t n,
                                 double *out, DeformErrorBuffer *err) {
    CHECK(inst != NULL && (n == 0 || (f != NULL && df != NULL && out != NULL)));
    for (size_t i = 0; i < n; ++i)
        gent_dp((const Gent *)inst, f + 9 * i, df + 9 * i, out + 9 * i);
    return DeformStatus_OK;
}

static DeformStatus p_wave_modulus(const void *inst, double *out, DeformErrorBuffer *err) {
    CHECK(inst != NULL && out != NULL);
    const Gent *g = (const Gent *)inst;
    *out = g->kappa + 4.0 / 3.0 * g->mu;
    return DeformStatus_OK;
}

static DeformStatus invertible(const void *inst, uint8_t *out, DeformErrorBuffer *err) {
    CHECK(inst != NULL && out != NULL);
    *out = 0;
    return DeformStatus_OK;
}

static const DeformPluginDescriptor DESCRIPTOR = {
    .header = {.abi_version = DeformABI_VERSION, .abi_minor = DeformABI_MINOR,
               .size = sizeof(DeformPluginDescriptor)},
    .name = STR("gent-c"),
    .summary = STR("Gent limiting-chain hyperelasticity (plugin written in C)"),
    .energy = STR("-(mu Jm/2) ln(1 - (I1bar - 3)/Jm) + kappa/2 (J - 1)^2"),
    .source = STR("A. N. Gent 1996, Rubber Chem. Technol. 69, 59-61"),
    .params = PARAMS,
    .n_params = sizeof(PARAMS) / sizeof(PARAMS[0]),
    .create = create,
    .destroy = destroy,
    .energy_density = energy,
    .first_piola = first_piola,
    .first_piola_differential = differential,
    .p_wave_modulus = p_wave_modulus,
    .invertible = invertible,
    .stress_bound = NULL,
    .has_plasticity = NULL,
    .plastic_return = NULL,
};

#if defined(_WIN32)
__declspec(dllexport)
#else
__attribute__((visibility("default")))
#endif
const DeformPluginDescriptor *deform_material_plugin_v1(void) {
    return &DESCRIPTOR;
}
