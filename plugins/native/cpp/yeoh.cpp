// Yeoh hyperelasticity as a deform material plugin written in C++ (C++17).
//
//   Psi = C10 (I1bar - 3) + C20 (I1bar - 3)^2 + C30 (I1bar - 3)^3 + kappa/2 (J - 1)^2
//
// I1bar = J^(-2/3) tr(F^T F); C10, C20, C30 in Pa (shear modulus at rest mu = 2 C10),
// kappa the bulk modulus in Pa. Source: O. H. Yeoh, "Some forms of the strain energy
// function for rubber", Rubber Chemistry and Technology 66 (1993) 754-771, with the usual
// decoupled volumetric term. For J <= 0 the energy is +inf and P is NaN.
//
// Every entry point catches C++ exceptions: nothing unwinds into deform (the ABI forbids
// it), a caught exception becomes DeformStatus_PANICKED with its what() text.
//
// Build by hand:
//   c++ -std=c++17 -O2 -shared -fPIC -I include plugins/native/cpp/yeoh.cpp -o libyeoh_cpp.so
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>

#include "deform_material_plugin.h"

namespace {

// A column-major 3x3 matrix: m[r + 3 c], the ABI's layout.
struct Mat3 {
    std::array<double, 9> m{};
    static Mat3 load(const double* p) {
        Mat3 a;
        std::memcpy(a.m.data(), p, sizeof(double) * 9);
        return a;
    }
    void store(double* p) const { std::memcpy(p, m.data(), sizeof(double) * 9); }
    double& operator()(int r, int c) { return m[r + 3 * c]; }
    double operator()(int r, int c) const { return m[r + 3 * c]; }
    double det() const {
        const Mat3& f = *this;
        return f(0, 0) * (f(1, 1) * f(2, 2) - f(1, 2) * f(2, 1)) -
               f(0, 1) * (f(1, 0) * f(2, 2) - f(1, 2) * f(2, 0)) +
               f(0, 2) * (f(1, 0) * f(2, 1) - f(1, 1) * f(2, 0));
    }
    // F^{-T}: the cofactor matrix over det F.
    Mat3 inverse_transpose(double j) const {
        const Mat3& f = *this;
        Mat3 c;
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k) {
                int r1 = (r + 1) % 3, r2 = (r + 2) % 3, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
                c(r, k) = (f(r1, k1) * f(r2, k2) - f(r1, k2) * f(r2, k1)) / j;
            }
        return c;
    }
    Mat3 transpose() const {
        Mat3 t;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t(r, c) = (*this)(c, r);
        return t;
    }
    Mat3 operator*(const Mat3& b) const {
        Mat3 out;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) {
                double s = 0.0;
                for (int k = 0; k < 3; ++k) s += (*this)(r, k) * b(k, c);
                out(r, c) = s;
            }
        return out;
    }
    static Mat3 nan() {
        Mat3 a;
        a.m.fill(std::numeric_limits<double>::quiet_NaN());
        return a;
    }
};

double ddot(const Mat3& a, const Mat3& b) {
    double s = 0.0;
    for (int i = 0; i < 9; ++i) s += a.m[i] * b.m[i];
    return s;
}

struct Yeoh {
    double c10, c20, c30, kappa;

    // W(x), W'(x), W''(x) of x = I1bar - 3.
    double w(double x) const { return x * (c10 + x * (c20 + x * c30)); }
    double w1(double x) const { return c10 + x * (2.0 * c20 + 3.0 * c30 * x); }
    double w2(double x) const { return 2.0 * c20 + 6.0 * c30 * x; }

    double psi(const Mat3& f) const {
        double j = f.det();
        if (!(j > 0.0)) return std::numeric_limits<double>::infinity();
        double x = std::pow(j, -2.0 / 3.0) * ddot(f, f) - 3.0;
        return w(x) + 0.5 * kappa * (j - 1.0) * (j - 1.0);
    }

    // P = W' a G + kappa (J - 1) J F^-T, a = J^(-2/3), G = 2F - (2/3) I1 F^-T.
    Mat3 p(const Mat3& f) const {
        double j = f.det();
        if (!(j > 0.0)) return Mat3::nan();
        double a = std::pow(j, -2.0 / 3.0), i1 = ddot(f, f);
        double d1 = w1(a * i1 - 3.0), u1 = kappa * (j - 1.0);
        Mat3 fit = f.inverse_transpose(j), out;
        for (int i = 0; i < 9; ++i)
            out.m[i] = d1 * a * (2.0 * f.m[i] - (2.0 / 3.0) * i1 * fit.m[i]) + u1 * j * fit.m[i];
        return out;
    }

    Mat3 dp(const Mat3& f, const Mat3& df) const {
        double j = f.det();
        if (!(j > 0.0)) return Mat3::nan();
        double a = std::pow(j, -2.0 / 3.0), i1 = ddot(f, f), x = a * i1 - 3.0;
        double d1 = w1(x), d2 = w2(x), u1 = kappa * (j - 1.0), u2 = kappa;
        Mat3 fit = f.inverse_transpose(j);
        Mat3 dfit = fit * df.transpose() * fit;  // d(F^-T) = -F^-T dF^T F^-T
        double tr = ddot(fit, df), di1 = 2.0 * ddot(f, df);
        double da = -(2.0 / 3.0) * a * tr, dj = j * tr;
        Mat3 g, dg, out;
        for (int i = 0; i < 9; ++i) {
            g.m[i] = 2.0 * f.m[i] - (2.0 / 3.0) * i1 * fit.m[i];
            dg.m[i] = 2.0 * df.m[i] - (2.0 / 3.0) * di1 * fit.m[i] + (2.0 / 3.0) * i1 * dfit.m[i];
        }
        double dibar = a * ddot(g, df);
        for (int i = 0; i < 9; ++i)
            out.m[i] = d2 * dibar * a * g.m[i] + d1 * da * g.m[i] + d1 * a * dg.m[i] +
                       (u2 * j + u1) * dj * fit.m[i] - u1 * j * dfit.m[i];
        return out;
    }
};

void set_error(DeformErrorBuffer* err, const std::string& msg) {
    if (err == nullptr || err->ptr == nullptr) return;
    std::size_t n = msg.size() < err->capacity ? msg.size() : err->capacity;
    std::memcpy(err->ptr, msg.data(), n);
    err->len = n;
}

// Runs body, turning an exception into DeformStatus_PANICKED.
template <class Body>
DeformStatus guarded(DeformErrorBuffer* err, Body body) noexcept {
    try {
        return body();
    } catch (const std::exception& e) {
        set_error(err, std::string("yeoh-cpp: C++ exception: ") + e.what());
    } catch (...) {
        set_error(err, "yeoh-cpp: unknown C++ exception");
    }
    return DeformStatus_PANICKED;
}

DeformStrRef str(const char* s) { return DeformStrRef{reinterpret_cast<const uint8_t*>(s), std::strlen(s)}; }

bool str_is(DeformStrRef s, const char* name) {
    std::size_t n = std::strlen(name);
    return s.len == n && (n == 0 || std::memcmp(s.ptr, name, n) == 0);
}

constexpr double INF = std::numeric_limits<double>::infinity();

DeformParamSpecAbi spec(const char* name, const char* doc, bool positive, double dflt) {
    DeformParamSpecAbi p{};
    p.default_ = dflt;
    p.min = positive ? 0.0 : -INF;
    p.max = INF;
    p.name = str(name);
    p.unit = str("Pa");
    p.doc = str(doc);
    p.has_default = positive ? 0 : 1;
    p.min_inclusive = 0;
    p.max_inclusive = 0;
    return p;
}

const DeformParamSpecAbi PARAMS[] = {
    spec("c10", "first Yeoh coefficient (mu = 2 c10)", true, 0.0),
    spec("c20", "second Yeoh coefficient", false, 0.0),
    spec("c30", "third Yeoh coefficient", false, 0.0),
    spec("kappa", "bulk modulus", true, 0.0),
};

const Yeoh& law(const void* inst) {
    if (inst == nullptr) throw std::invalid_argument("null instance");
    return *static_cast<const Yeoh*>(inst);
}

DeformStatus create(const DeformStrRef* names, const double* values, std::size_t n, void** out,
                    DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        if (out == nullptr || (n > 0 && (names == nullptr || values == nullptr))) {
            set_error(err, "yeoh-cpp: null argument to create");
            return DeformStatus_BAD_ARGUMENT;
        }
        double c10 = std::nan(""), c20 = 0.0, c30 = 0.0, kappa = std::nan("");
        for (std::size_t i = 0; i < n; ++i) {
            if (str_is(names[i], "c10")) c10 = values[i];
            else if (str_is(names[i], "c20")) c20 = values[i];
            else if (str_is(names[i], "c30")) c30 = values[i];
            else if (str_is(names[i], "kappa")) kappa = values[i];
            else {
                set_error(err, "yeoh-cpp: unknown parameter (expected c10, c20, c30, kappa)");
                return DeformStatus_INVALID_PARAMS;
            }
        }
        if (!(c10 > 0.0) || !(kappa > 0.0) || !std::isfinite(c10 + c20 + c30 + kappa)) {
            set_error(err, "yeoh-cpp: c10 and kappa are required and > 0; all finite");
            return DeformStatus_INVALID_PARAMS;
        }
        *out = new Yeoh{c10, c20, c30, kappa};
        return DeformStatus_OK;
    });
}

void destroy(void* inst) { delete static_cast<Yeoh*>(inst); }

DeformStatus energy(const void* inst, const double* f, std::size_t n, double* out,
                    DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        const Yeoh& y = law(inst);
        for (std::size_t i = 0; i < n; ++i) out[i] = y.psi(Mat3::load(f + 9 * i));
        return DeformStatus_OK;
    });
}

DeformStatus first_piola(const void* inst, const double* f, std::size_t n, double* out,
                         DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        const Yeoh& y = law(inst);
        for (std::size_t i = 0; i < n; ++i) y.p(Mat3::load(f + 9 * i)).store(out + 9 * i);
        return DeformStatus_OK;
    });
}

DeformStatus differential(const void* inst, const double* f, const double* df, std::size_t n,
                          double* out, DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        const Yeoh& y = law(inst);
        for (std::size_t i = 0; i < n; ++i)
            y.dp(Mat3::load(f + 9 * i), Mat3::load(df + 9 * i)).store(out + 9 * i);
        return DeformStatus_OK;
    });
}

DeformStatus p_wave_modulus(const void* inst, double* out, DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        const Yeoh& y = law(inst);
        *out = y.kappa + 4.0 / 3.0 * (2.0 * y.c10);
        return DeformStatus_OK;
    });
}

DeformStatus invertible(const void* inst, uint8_t* out, DeformErrorBuffer* err) {
    return guarded(err, [&]() -> DeformStatus {
        law(inst);
        *out = 0;
        return DeformStatus_OK;
    });
}

DeformPluginDescriptor make_descriptor() {
    DeformPluginDescriptor d{};
    d.header.abi_version = DeformABI_VERSION;
    d.header.abi_minor = DeformABI_MINOR;
    d.header.size = sizeof(DeformPluginDescriptor);
    d.name = str("yeoh-cpp");
    d.summary = str("Yeoh three-term hyperelasticity (plugin written in C++)");
    d.energy = str("C10 (I1bar - 3) + C20 (I1bar - 3)^2 + C30 (I1bar - 3)^3 + kappa/2 (J - 1)^2");
    d.source = str("O. H. Yeoh 1993, Rubber Chem. Technol. 66, 754-771");
    d.params = PARAMS;
    d.n_params = sizeof(PARAMS) / sizeof(PARAMS[0]);
    d.create = create;
    d.destroy = destroy;
    d.energy_density = energy;
    d.first_piola = first_piola;
    d.first_piola_differential = differential;
    d.p_wave_modulus = p_wave_modulus;
    d.invertible = invertible;
    return d;
}

const DeformPluginDescriptor DESCRIPTOR = make_descriptor();

}  // namespace

extern "C" __attribute__((visibility("default"))) const DeformPluginDescriptor* deform_material_plugin_v1() {
    return &DESCRIPTOR;
}
