// Contact forces (eq. 3-7), the Cundall stress sums (eq. 8) and, for the elastic law, the
// sums of its energy balance (Energy.h) over the pair list: the scalar reference of the pair
// loop. The contact geometry is ContactGeometry.h's, shared with the implicit scheme and the
// SIMD paths; SimdKernels.h (the AVX2 and AVX-512 paths) repeats the rest operation for
// operation (see Paths.h for the summation orders every path shares).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "ContactGeometry.h"
#include "Params.h"
#include "Paths.h"
#include "State.h"

namespace floedem {

// ContactGeometry.h's lane traits for the scalar paths: one double a lane.
struct ScalarLane {
    using V = double;
    static double set1(double x) { return x; }
    static double sqrt(double x) { return std::sqrt(x); }
};
using ScalarPlane = Plane<ScalarLane>;
using ScalarReach = Reach<ScalarLane>;
using ScalarNormal = Normal<ScalarLane>;

// Sums over the contacts of one step, before division by the cell area.
struct StepSums {
    // eq. (8) summed over contacts: (r_1 + r_2) n_i F_j, split by force part
    double sn_xx = 0, sn_xy = 0, sn_yy = 0;            // normal part (symmetric)
    double st_xx = 0, st_xy = 0, st_yx = 0, st_yy = 0;  // tangential part
    std::int64_t contacts = 0, failing = 0, chatter = 0;
};

// One snapshot row of the contact network.
struct ContactRecord {
    std::int32_t i, j;
    double px, py;  // contact point (m): on the line of centres, mid-overlap
    double nx, ny;  // unit normal from i to j
    double fn, ft;  // normal force (compressive positive) and tangential force on j along t
};

inline PairArgs pair_args(State& s, const Params& p, double ex, double ey,
                          double* f4, EnergySums* energy = nullptr) {
    PairArgs a;
    a.x = s.x.data(); a.y = s.y.data(); a.vx = s.vx.data(); a.vy = s.vy.data();
    a.w = s.omega.data(); a.r = s.radius.data();
    a.pi = s.pair_i.data(); a.pj = s.pair_j.data();
    a.shx = s.shift_x.data(); a.shy = s.shift_y.data();
    a.ft = s.ft.data(); a.fstate = s.fstate.data();
    a.f4 = f4;
    a.n_pairs = static_cast<std::int64_t>(s.n_pairs());
    a.lx = s.lx; a.ly = s.ly; a.ex = ex; a.ey = ey;
    a.kv = p.kv; a.pstar = p.pstar; a.kn = p.kn; a.cn = p.cn; a.mu = p.mu;
    a.ks_dt = p.ks * p.dt;
    a.energy = energy;
    a.ut_space = p.model.tangential_space;
    // the explicit pair loop keeps each pair's normal force for the next step's cap in the
    // State's fn (the implicit scheme keeps it there anyway); a.cap_previous is set per step
    if (p.model.coulomb_cap == CoulombCap::Previous && p.scheme == Scheme::Explicit)
        a.fn_prev = s.fn.data();
    return a;
}

inline double sum8(const double* a) {
    return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

inline StepSums reduce(const PairSums& t) {
    StepSums s;
    s.sn_xx = sum8(t.sn_xx); s.sn_xy = sum8(t.sn_xy); s.sn_yy = sum8(t.sn_yy);
    s.st_xx = sum8(t.st_xx); s.st_xy = sum8(t.st_xy);
    s.st_yx = sum8(t.st_yx); s.st_yy = sum8(t.st_yy);
    s.contacts = t.contacts; s.failing = t.failing; s.chatter = t.chatter;
    return s;
}

// Forces on every disk from the listed pairs begin, begin + 1, ...: adds to the forces and
// torques (f4, see Paths.h) and to the partial sums; where a.deferred is set, keeps what a pair
// gives a disk whose first listed pair precedes the range there instead, and where a.terms is
// set, each pair's terms of the sums (Paths.h, PairArgs). Returns false on coincident centres.
// Friction = false skips the tangential spring and the torques (mu = 0).
template <ForceLaw Law, bool Friction, bool Record>
inline bool contact_forces(const PairArgs& a, std::int64_t begin, PairSums& sums,
                           std::vector<ContactRecord>* record) {
    double* const terms = a.terms;
    const std::int64_t stride = a.term_stride;
    // a sum's term of pair k: into its partial sum (lane k mod 8), or stored
    auto add = [terms, stride](double* partial, int c, std::int64_t k, double x) {
        if (terms) terms[c * stride + k] = x;
        else partial[k & 7] += x;
    };
    const double* __restrict x = a.x;
    const double* __restrict y = a.y;
    const double* __restrict vx = a.vx;
    const double* __restrict vy = a.vy;
    const double* __restrict w = a.w;
    const double* __restrict r = a.r;
    double* __restrict ftang = a.ft;
    std::int8_t* __restrict fstate = a.fstate;
    double* __restrict f4 = a.f4;
    // what pair k gives disk d, (fx, fy, torque): added to f4, or kept (PairArgs::deferred)
    auto give = [&a, f4](std::int32_t d, double fx, double fy, double torque) {
        if (a.first_pair[d] < a.range_begin) {
            DeferredForces& df = *a.deferred;
            double* row = df.rows + 4 * df.n;
            row[0] = fx;
            row[1] = fy;
            row[2] = torque;
            row[3] = 0.0;
            df.disks[df.n++] = d;
            return;
        }
        double* out = f4 + 4 * d;
        out[0] += fx;
        out[1] += fy;
        out[2] += torque;
    };
    const double lx = a.lx, ly = a.ly, ex = a.ex, ey = a.ey;
    const double kv = a.kv, pstar = a.pstar, kn = a.kn, cn = a.cn, mu = a.mu;
    const double ks_dt = a.ks_dt;

    for (std::int64_t k = begin; k < a.n_pairs; ++k) {
        const std::int32_t i = a.pi[k], j = a.pj[k];
        const ScalarPlane b = branch<ScalarLane>(x[i], y[i], x[j], y[j], a.shx[k], a.shy[k],
                                                 lx, ly);
        const ScalarReach g = reach<ScalarLane>(b, r[i], r[j]);
        if (g.d2 >= g.reach * g.reach) {  // open: the contact history is dropped
            ftang[k] = 0.0;
            fstate[k] = 0;
            if (a.fn_prev) a.fn_prev[k] = 0.0;
            if (terms)  // terms that add nothing
                for (int c = 0; c < kTermRows; ++c) terms[c * stride + k] = 0.0;
            continue;
        }
        if (g.d2 == 0.0) return false;
        const ScalarNormal n = normal<ScalarLane>(b, g.d2);
        const double nx = n.nx, ny = n.ny, tx = n.tx, ty = n.ty;
        const ScalarPlane u =  // eq. (3)
            relative_velocity<ScalarLane>(vx[i], vy[i], vx[j], vy[j], ex, ey, b);
        const double un = along_normal(n, u);  // separating speed (> 0 opens)
        double fn, delta = 0.0, spring = 0.0;
        std::int8_t state;
        if constexpr (Law == ForceLaw::ViscousPlastic) {
            fn = -kv * un;  // eq. (4): viscous, compressive only
            if (fn <= 0.0) {
                fn = 0.0;
                state = 0;
            } else if (fn >= pstar) {  // eq. (5): plastic limit
                fn = pstar;
                state = 2;
            } else {
                state = 1;
            }
        } else {
            delta = g.reach - n.d;
            spring = kn * delta;
            fn = spring - cn * un;
            if (fn <= 0.0) {
                fn = 0.0;
                state = 0;
            } else {
                state = 1;
            }
        }
        ++sums.contacts;
        sums.failing += (state == 2);
        sums.chatter += ((state ^ fstate[k]) == 2);  // 0 <-> 2 since the last step
        fstate[k] = state;

        double f = 0.0, f_trial = 0.0;
        if constexpr (Friction) {
            // eq. (6): incremental spring on the tangential relative velocity at the contact
            const ScalarPlane ut_u = a.ut_space ? u : ScalarPlane{vx[j] - vx[i], vy[j] - vy[i]};
            const double ut = along_tangent(n, ut_u, w[i] * r[i], w[j] * r[j]);
            f = ftang[k] - ks_dt * ut;
            f_trial = f;
            const double cap = mu * (a.cap_previous ? a.fn_prev[k] : fn);  // eq. (7): Coulomb
            if (cap < f) f = cap;
            if (-cap > f) f = -cap;
            ftang[k] = f;
            if (!a.deferred) {
                f4[4 * i + 2] -= r[i] * f;
                f4[4 * j + 2] -= r[j] * f;
            }
        }
        if (a.fn_prev) a.fn_prev[k] = fn;
        const double fxk = fn * nx + f * tx;
        const double fyk = fn * ny + f * ty;
        if (a.deferred) {  // x - y is x + (-y), bit for bit
            give(j, fxk, fyk, -(r[j] * f));
            give(i, -fxk, -fyk, -(r[i] * f));
        } else {
            f4[4 * j] += fxk;
            f4[4 * j + 1] += fyk;
            f4[4 * i] -= fxk;
            f4[4 * i + 1] -= fyk;
        }

        // eq. (8): both disks together contribute (r_i + r_j) n_a F_b, F the force on j
        const double rfn = g.reach * fn, rft = g.reach * f;
        if (terms) {  // the factors (Paths.h, TermRow)
            terms[kReachFn * stride + k] = rfn;
            terms[kReachF * stride + k] = rft;
            terms[kNx * stride + k] = nx;
            terms[kNy * stride + k] = ny;
        } else {
            const int l = k & 7;
            sums.sn_xx[l] += rfn * nx * nx;
            sums.sn_xy[l] += rfn * nx * ny;
            sums.sn_yy[l] += rfn * ny * ny;
            if constexpr (Friction) {
                sums.st_xx[l] += rft * nx * tx;
                sums.st_xy[l] += rft * nx * ty;
                sums.st_yx[l] += rft * ny * tx;
                sums.st_yy[l] += rft * ny * ty;
            }
        }
        if constexpr (Law == ForceLaw::Elastic) {  // the energy balance (Energy.h)
            EnergySums& e = *a.energy;
            add(e.spring, kSpring, k, spring * delta);
            add(e.dashpot, kDashpot, k, (spring - fn) * un);
            add(e.virial_x, kVirialX, k, fxk * b.x);
            add(e.virial_y, kVirialY, k, fyk * b.y);
            if constexpr (Friction) {
                add(e.tangent2, kTangent2, k, f * f);
                add(e.slip, kSlip, k, f * (f_trial - f));
            }
        }
        if constexpr (Record) {
            const ScalarPlane point =
                contact_point<ScalarLane>(x[i], y[i], r[i], g.reach, n.d, nx, ny);
            record->push_back({i, j, point.x, point.y, nx, ny, fn, f});
        }
    }
    return true;
}

}  // namespace floedem
