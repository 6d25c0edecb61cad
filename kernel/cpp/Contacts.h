// Contact forces (eq. 3-7) and the Cundall stress sums (eq. 8) over the pair list.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "Params.h"
#include "State.h"

namespace floedem {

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

// Forces on every disk from every listed pair. Returns false on coincident centres.
// Friction = false skips the tangential spring and the torques (mu = 0).
template <ForceLaw Law, bool Friction, bool Record>
inline bool contact_forces(State& s, const Params& p, double ex, double ey,
                           std::vector<double>& fx, std::vector<double>& fy,
                           std::vector<double>& torque, StepSums& sums,
                           std::vector<ContactRecord>* record) {
    const std::size_t np = s.n_pairs();
    const double* __restrict x = s.x.data();
    const double* __restrict y = s.y.data();
    const double* __restrict vx = s.vx.data();
    const double* __restrict vy = s.vy.data();
    const double* __restrict w = s.omega.data();
    const double* __restrict r = s.radius.data();
    const std::int32_t* __restrict pi = s.pair_i.data();
    const std::int32_t* __restrict pj = s.pair_j.data();
    const std::int32_t* __restrict shx = s.shift_x.data();
    const std::int32_t* __restrict shy = s.shift_y.data();
    double* __restrict ftang = s.ft.data();
    std::int8_t* __restrict fstate = s.fstate.data();
    double* __restrict fxp = fx.data();
    double* __restrict fyp = fy.data();
    double* __restrict tq = torque.data();
    const double lx = s.lx, ly = s.ly;
    const double ks_dt = p.ks * p.dt;

    double sn_xx = 0, sn_xy = 0, sn_yy = 0, st_xx = 0, st_xy = 0, st_yx = 0, st_yy = 0;
    std::int64_t contacts = 0, failing = 0, chatter = 0;

    for (std::size_t k = 0; k < np; ++k) {
        const std::int32_t i = pi[k], j = pj[k];
        const double dx = x[j] - x[i] + shx[k] * lx;
        const double dy = y[j] - y[i] + shy[k] * ly;
        const double reach = r[i] + r[j];
        const double d2 = dx * dx + dy * dy;
        if (d2 >= reach * reach) {  // open: the contact history is dropped
            ftang[k] = 0.0;
            fstate[k] = 0;
            continue;
        }
        if (d2 == 0.0) return false;
        const double d = std::sqrt(d2);
        const double nx = dx / d, ny = dy / d;
        const double tx = -ny, ty = nx;
        // eq. (3): relative velocity of j with respect to i, with the deformation of space
        // eps_s = diag(-ex, -ey); rotation enters the tangential part only
        const double ux = vx[j] - vx[i] - ex * dx;
        const double uy = vy[j] - vy[i] - ey * dy;
        const double un = ux * nx + uy * ny;  // separating speed (> 0 opens)
        double fn;
        std::int8_t state;
        if constexpr (Law == ForceLaw::ViscousPlastic) {
            fn = -p.kv * un;  // eq. (4): viscous, compressive only
            if (fn <= 0.0) {
                fn = 0.0;
                state = 0;
            } else if (fn >= p.pstar) {  // eq. (5): plastic limit
                fn = p.pstar;
                state = 2;
            } else {
                state = 1;
            }
        } else {
            fn = p.kn * (reach - d) - p.cn * un;
            if (fn <= 0.0) {
                fn = 0.0;
                state = 0;
            } else {
                state = 1;
            }
        }
        ++contacts;
        failing += (state == 2);
        chatter += ((state ^ fstate[k]) == 2);  // 0 <-> 2 since the last step
        fstate[k] = state;

        double f = 0.0;
        if constexpr (Friction) {
            // eq. (6): incremental spring on the tangential relative velocity at the contact
            const double ut = ux * tx + uy * ty - w[i] * r[i] - w[j] * r[j];
            f = ftang[k] - ks_dt * ut;
            const double cap = p.mu * fn;  // eq. (7): Coulomb
            if (f > cap) f = cap;
            if (f < -cap) f = -cap;
            ftang[k] = f;
            tq[i] -= r[i] * f;
            tq[j] -= r[j] * f;
        }
        const double fxk = fn * nx + f * tx;
        const double fyk = fn * ny + f * ty;
        fxp[j] += fxk;
        fyp[j] += fyk;
        fxp[i] -= fxk;
        fyp[i] -= fyk;

        // eq. (8): both disks together contribute (r_i + r_j) n_a F_b, F the force on j
        const double rfn = reach * fn;
        sn_xx += rfn * nx * nx;
        sn_xy += rfn * nx * ny;
        sn_yy += rfn * ny * ny;
        if constexpr (Friction) {
            const double rft = reach * f;
            st_xx += rft * nx * tx;
            st_xy += rft * nx * ty;
            st_yx += rft * ny * tx;
            st_yy += rft * ny * ty;
        }
        if constexpr (Record) {
            const double a = r[i] - 0.5 * (reach - d);
            record->push_back({i, j, x[i] + a * nx, y[i] + a * ny, nx, ny, fn, f});
        }
    }
    sums.sn_xx = sn_xx; sums.sn_xy = sn_xy; sums.sn_yy = sn_yy;
    sums.st_xx = st_xx; sums.st_xy = st_xy; sums.st_yx = st_yx; sums.st_yy = st_yy;
    sums.contacts = contacts;
    sums.failing = failing;
    sums.chatter = chatter;
    return true;
}

}  // namespace floedem
