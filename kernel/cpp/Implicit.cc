#include "Implicit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace floedem {

ImplicitScheme::ImplicitScheme(const Params& p, std::size_t n_disks)
    : kv_(p.kv), pstar_(p.pstar), mu_(p.mu), tol_(p.solver.tolerance * p.pstar),
      omega_(p.solver.relaxation),
      omega_t_(p.solver.tangential_relaxation > 0.0 ? p.solver.tangential_relaxation
                                                    : p.solver.relaxation),
      theta_(p.solver.tangential_theta), fail_(p.solver.fail_factor),
      tangent_(p.solver.tangential == Tangential::Implicit),
      max_sweeps_(p.solver.max_sweeps), vx_(n_disks), vy_(n_disks),
      wz_(p.solver.tangential == Tangential::Implicit ? n_disks : 0) {}

bool ImplicitScheme::forces(const PairArgs& a, double* fn, const double* dt_m,
                            const double* dt_i, PairSums& sums,
                            std::vector<ContactRecord>* record) {
    if (!(mu_ > 0.0)) return solve<false, false>(a, fn, dt_m, dt_i, sums, record);
    return tangent_ ? solve<true, true>(a, fn, dt_m, dt_i, sums, record)
                    : solve<true, false>(a, fn, dt_m, dt_i, sums, record);
}

template <bool Friction, bool TangentImplicit>
bool ImplicitScheme::solve(const PairArgs& a, double* fn, const double* dt_m,
                           const double* dt_i, PairSums& sums,
                           std::vector<ContactRecord>* record) {
    const double* __restrict x = a.x;
    const double* __restrict y = a.y;
    const double* __restrict r = a.r;
    const double* __restrict w = a.w;
    const std::int32_t* __restrict pi = a.pi;
    const std::int32_t* __restrict pj = a.pj;
    const std::int32_t* __restrict shx = a.shx;
    const std::int32_t* __restrict shy = a.shy;
    double* __restrict ftang = a.ft;
    std::int8_t* __restrict fstate = a.fstate;
    const double lx = a.lx, ly = a.ly, ex = a.ex, ey = a.ey, ks_dt = a.ks_dt;
    const double kv = kv_, pstar = pstar_, mu = mu_;
    const std::int64_t n_pairs = a.n_pairs;
    const std::size_t n = vx_.size();
    std::copy(a.vx, a.vx + n, vx_.begin());
    std::copy(a.vy, a.vy + n, vy_.begin());
    double* __restrict vx = vx_.data();
    double* __restrict vy = vy_.data();
    double* __restrict wz = wz_.data();
    if constexpr (TangentImplicit) std::copy(w, w + n, wz_.begin());

    // the contacts at x^n, with the velocities of the warm start,
    // v^{n-1/2} + dt M^-1 J^T (F_n, F_t), F_n the last step's normal forces
    const std::size_t np = static_cast<std::size_t>(n_pairs);
    if (c_.size() < np) {
        c_.resize(np);
        pair_.resize(np);
        d_.resize(np);
        ft_trial_.resize(np);
        if constexpr (TangentImplicit) t_.resize(np);
    }
    TangentRow* __restrict tw = t_.data();
    Contact* __restrict cw = c_.data();
    std::int64_t* __restrict pair = pair_.data();
    double* __restrict dist = d_.data();
    double* __restrict ft_trial = ft_trial_.data();
    std::size_t nc = 0;
    for (std::int64_t k = 0; k < n_pairs; ++k) {
        const std::int32_t i = pi[k], j = pj[k];
        const ScalarPlane b = branch<ScalarLane>(x[i], y[i], x[j], y[j], shx[k], shy[k], lx, ly);
        const ScalarReach g = reach<ScalarLane>(b, r[i], r[j]);
        if (g.d2 >= g.reach * g.reach) {  // open: the contact history is dropped
            ftang[k] = 0.0;
            fstate[k] = 0;
            fn[k] = 0.0;
            continue;
        }
        if (g.d2 == 0.0) return false;
        const ScalarNormal n = normal<ScalarLane>(b, g.d2);
        const double nx = n.nx, ny = n.ny;
        const double ak = kv * (dt_m[i] + dt_m[j]);  // kv dt (1/m_i + 1/m_j)
        const double f = std::min(pstar, std::max(0.0, fn[k]));
        Contact& c = cw[nc];
        c.i = i;
        c.j = j;
        c.nx = nx;
        c.ny = ny;
        c.s = along_normal(n, ScalarPlane{ex * b.x, ey * b.y});
        c.A = ak / (1.0 + ak);
        c.B = kv / (1.0 + ak);
        c.fn = f;
        double ft = 0.0;
        if constexpr (TangentImplicit) {
            // warm start: the last step's tangential force, under the warm cap
            const double bk = ks_dt * ((dt_m[i] + dt_m[j]) +
                                       ((r[i] * r[i]) * dt_i[i] + (r[j] * r[j]) * dt_i[j]));
            TangentRow& t = tw[nc];
            t.s = a.ut_space ? along_tangent(n, ScalarPlane{ex * b.x, ey * b.y}, 0.0, 0.0) : 0.0;
            const double theta = theta_, tb = theta * bk;
            double spring = ftang[k];
            if (theta != 1.0) {  // the old velocity's share: eq. (3), (6) at v^{n-1/2}
                const ScalarPlane u =
                    a.ut_space ? relative_velocity<ScalarLane>(a.vx[i], a.vy[i], a.vx[j],
                                                               a.vy[j], ex, ey, b)
                               : ScalarPlane{a.vx[j] - a.vx[i], a.vy[j] - a.vy[i]};
                spring -= (1.0 - theta) * ks_dt * along_tangent(n, u, w[i] * r[i], w[j] * r[j]);
            }
            t.At = tb / (1.0 + tb);
            t.Bt = theta * ks_dt / (1.0 + tb);
            t.Ct = spring / (1.0 + tb);
            t.ri = r[i];
            t.rj = r[j];
            t.qi = r[i] * dt_i[i];
            t.qj = r[j] * dt_i[j];
            ft = std::min(mu * f, std::max(-mu * f, ftang[k]));
            t.ft = ft;
            t.cap = mu * f;  // the cap of the previous step's normal force
            wz[i] -= t.qi * ft;
            wz[j] -= t.qj * ft;
        } else if constexpr (Friction) {
            // eq. (3), (6): tangential relative velocity at the contact, at v^{n-1/2}
            const ScalarPlane u =
                a.ut_space
                    ? relative_velocity<ScalarLane>(a.vx[i], a.vy[i], a.vx[j], a.vy[j], ex, ey, b)
                    : ScalarPlane{a.vx[j] - a.vx[i], a.vy[j] - a.vy[i]};
            const double ut = along_tangent(n, u, w[i] * r[i], w[j] * r[j]);
            const double trial = ftang[k] - ks_dt * ut;
            ft_trial[nc] = trial;
            ft = std::min(mu * f, std::max(-mu * f, trial));  // eq. (7), lagged
        }
        const double fx = f * nx - ft * ny;
        const double fy = f * ny + ft * nx;
        vx[j] += dt_m[j] * fx;
        vy[j] += dt_m[j] * fy;
        vx[i] -= dt_m[i] * fx;
        vy[i] -= dt_m[i] * fy;
        pair[nc] = k;
        dist[nc] = n.d;
        ++nc;
    }

    // the sweep order: a greedy edge colouring of the contacts in list order, colour by
    // colour, so that consecutive contacts rarely share a disk (no two of one colour do; a
    // disk with more than 63 contacts puts the rest in the last colour) and the processor can
    // overlap their updates (measured: about 25% less time per sweep than list order)
    {
        mask_.assign(n, 0);
        colour_.resize(nc);
        start_.assign(65, 0);
        for (std::size_t m = 0; m < nc; ++m) {
            const std::uint64_t used = mask_[cw[m].i] | mask_[cw[m].j];
            int col = 0;
            while (col < 63 && ((used >> col) & 1)) ++col;
            mask_[cw[m].i] |= std::uint64_t(1) << col;
            mask_[cw[m].j] |= std::uint64_t(1) << col;
            colour_[m] = col;
            ++start_[col + 1];
        }
        for (int k = 0; k < 64; ++k) start_[k + 1] += start_[k];
        sweep_.resize(nc);
        if constexpr (TangentImplicit) {
            tsweep_.resize(nc);
            for (std::size_t m = 0; m < nc; ++m) {
                tsweep_[start_[colour_[m]]] = tw[m];
                sweep_[start_[colour_[m]]++] = cw[m];
            }
        } else {
            for (std::size_t m = 0; m < nc; ++m) sweep_[start_[colour_[m]]++] = cw[m];
        }
    }
    Contact* __restrict cs = sweep_.data();

    // projected Gauss-Seidel (see Implicit.h)
    const double omega = omega_;
    sweeps_ = 0;
    residual_ = 0.0;
    if constexpr (TangentImplicit) {
        if (nc > 0 && a.cap_previous) sweep_tangent<true>(cs, tsweep_.data(), nc, dt_m);
        else if (nc > 0) sweep_tangent<false>(cs, tsweep_.data(), nc, dt_m);
    } else if (nc > 0) {
        do {
            double res = 0.0;
            for (std::size_t m = 0; m < nc; ++m) {
                Contact& c = cs[m];
                const std::int32_t i = c.i, j = c.j;
                const double nx = c.nx, ny = c.ny, f = c.fn;
                const double u = ((vx[j] - vx[i]) * nx + (vy[j] - vy[i]) * ny) - c.s;
                const double g = c.A * f - c.B * u;
                res = std::max(res, std::abs(std::min(pstar, std::max(0.0, g)) - f));
                const double fnew = std::min(pstar, std::max(0.0, f + omega * (g - f)));
                const double df = fnew - f;
                c.fn = fnew;
                const double fx = df * nx, fy = df * ny;
                vx[j] += dt_m[j] * fx;
                vy[j] += dt_m[j] * fy;
                vx[i] -= dt_m[i] * fx;
                vy[i] -= dt_m[i] * fy;
            }
            residual_ = res;
            ++sweeps_;
        } while (residual_ > tol_ && sweeps_ < max_sweeps_);
    }

    {  // back to list order
        for (int k = 63; k >= 0; --k) start_[k + 1] = start_[k];
        start_[0] = 0;
        for (std::size_t m = 0; m < nc; ++m) {
            if constexpr (TangentImplicit) tw[m].ft = tsweep_[start_[colour_[m]]].ft;
            c_[m].fn = sweep_[start_[colour_[m]]++].fn;
        }
    }

    // the forces of the solution, added as the explicit pair loop adds them (Contacts.h)
    double* __restrict f4 = a.f4;
    std::int64_t reversals = 0, failing = 0, chatter = 0;
    double sn_xx[8], sn_xy[8], sn_yy[8], st_xx[8], st_xy[8], st_yx[8], st_yy[8];
    for (int l = 0; l < 8; ++l) {
        sn_xx[l] = sums.sn_xx[l]; sn_xy[l] = sums.sn_xy[l]; sn_yy[l] = sums.sn_yy[l];
        st_xx[l] = sums.st_xx[l]; st_xy[l] = sums.st_xy[l];
        st_yx[l] = sums.st_yx[l]; st_yy[l] = sums.st_yy[l];
    }
    for (std::size_t m = 0; m < nc; ++m) {
        const Contact& c = cw[m];
        const std::int64_t k = pair[m];
        const int lane = static_cast<int>(k & 7);
        const std::int32_t i = c.i, j = c.j;
        const double f_n = c.fn, nx = c.nx, ny = c.ny;
        const std::int8_t state = f_n <= 0.0 ? 0 : (f_n >= pstar ? 2 : 1);
        failing += (state == 2);
        chatter += ((state ^ fstate[k]) == 2);  // 0 <-> 2 since the last step
        fstate[k] = state;
        const double tx = -ny, ty = nx;
        double f = 0.0;
        if constexpr (Friction) {
            // eq. (7), against the new normal force, or (a reading) the previous step's
            const double cap =
                a.cap_previous ? mu * std::min(pstar, std::max(0.0, fn[k])) : mu * f_n;
            f = std::min(cap, std::max(-cap, TangentImplicit ? tw[m].ft : ft_trial[m]));
            // past the tangential limit the spring's period-2 mode grows until the Coulomb
            // cap holds it: the force then jumps from one cap to the other every step
            const double f_old = ftang[k], cap_old = mu * fn[k];
            reversals += (cap > 0.0 && cap_old > 0.0 &&
                          ((f_old == cap_old && f == -cap) || (f_old == -cap_old && f == cap)));
            ftang[k] = f;
            f4[4 * i + 2] -= r[i] * f;
            f4[4 * j + 2] -= r[j] * f;
        }
        fn[k] = f_n;
        const double fxk = f_n * nx + f * tx;
        const double fyk = f_n * ny + f * ty;
        f4[4 * j] += fxk;
        f4[4 * j + 1] += fyk;
        f4[4 * i] -= fxk;
        f4[4 * i + 1] -= fyk;

        const double reach = r[i] + r[j];
        const double rfn = reach * f_n;  // eq. (8)
        sn_xx[lane] += rfn * nx * nx;
        sn_xy[lane] += rfn * nx * ny;
        sn_yy[lane] += rfn * ny * ny;
        if constexpr (Friction) {
            const double rft = reach * f;
            st_xx[lane] += rft * nx * tx;
            st_xy[lane] += rft * nx * ty;
            st_yx[lane] += rft * ny * tx;
            st_yy[lane] += rft * ny * ty;
        }
        if (record) {
            const ScalarPlane point =
                contact_point<ScalarLane>(x[i], y[i], r[i], reach, dist[m], nx, ny);
            record->push_back({i, j, point.x, point.y, nx, ny, f_n, f});
        }
    }
    for (int l = 0; l < 8; ++l) {
        sums.sn_xx[l] = sn_xx[l]; sums.sn_xy[l] = sn_xy[l]; sums.sn_yy[l] = sn_yy[l];
        sums.st_xx[l] = st_xx[l]; sums.st_xy[l] = st_xy[l];
        sums.st_yx[l] = st_yx[l]; sums.st_yy[l] = st_yy[l];
    }
    sums.contacts += static_cast<std::int64_t>(nc);
    sums.failing += failing;
    sums.chatter += chatter;

    reversals_ = reversals;
    ++iv_steps_;
    iv_sweeps_ += static_cast<double>(sweeps_);
    iv_sweeps_max_ = std::max(iv_sweeps_max_, sweeps_);
    iv_residual_max_ = std::max(iv_residual_max_, residual_);
    iv_reversals_ += static_cast<double>(reversals);
    ++total_steps_;
    total_sweeps_ += sweeps_;
    total_sweeps_max_ = std::max(total_sweeps_max_, sweeps_);
    total_residual_max_ = std::max(total_residual_max_, residual_);
    return true;
}

// nonsmooth Gauss-Seidel of the tangentially implicit variant (Implicit.h): each contact's
// normal force as in the sweep above, then its tangential force capped against it (or, with
// CapPrevious, against the previous step's, which uncouples the two)
template <bool CapPrevious>
void ImplicitScheme::sweep_tangent(Contact* __restrict cs, TangentRow* __restrict ts,
                                   std::size_t nc, const double* __restrict dt_m) {
    double* __restrict vx = vx_.data();
    double* __restrict vy = vy_.data();
    double* __restrict wz = wz_.data();
    const double omega = omega_, omega_t = omega_t_, pstar = pstar_, mu = mu_;
    do {
        double res = 0.0;
        for (std::size_t m = 0; m < nc; ++m) {
            Contact& c = cs[m];
            TangentRow& t = ts[m];
            const std::int32_t i = c.i, j = c.j;
            const double nx = c.nx, ny = c.ny, f = c.fn, ft = t.ft;
            const double dvx = vx[j] - vx[i], dvy = vy[j] - vy[i];
            const double u = (dvx * nx + dvy * ny) - c.s;
            const double g = c.A * f - c.B * u;
            res = std::max(res, std::abs(std::min(pstar, std::max(0.0, g)) - f));
            const double fnew = std::min(pstar, std::max(0.0, f + omega * (g - f)));
            // the tangential row: U at the same velocities (the normal update leaves it)
            const double ut = (((dvy * nx - dvx * ny) - t.s) - wz[i] * t.ri) - wz[j] * t.rj;
            const double h = (t.At * ft + t.Ct) - t.Bt * ut;
            const double cap = CapPrevious ? t.cap : mu * fnew;
            res = std::max(res, std::abs(std::min(cap, std::max(-cap, h)) - ft));
            const double ftnew = std::min(cap, std::max(-cap, ft + omega_t * (h - ft)));
            const double df = fnew - f, dft = ftnew - ft;
            c.fn = fnew;
            t.ft = ftnew;
            const double fx = df * nx - dft * ny, fy = df * ny + dft * nx;
            vx[j] += dt_m[j] * fx;
            vy[j] += dt_m[j] * fy;
            vx[i] -= dt_m[i] * fx;
            vy[i] -= dt_m[i] * fy;
            wz[i] -= t.qi * dft;
            wz[j] -= t.qj * dft;
        }
        residual_ = res;
        ++sweeps_;
    } while (residual_ > tol_ && sweeps_ < max_sweeps_);
}

bool ImplicitScheme::failed() const { return residual_ > fail_ * tol_; }

std::string ImplicitScheme::failure() const {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "the implicit contact solve ended at a residual of %.3g P* after %lld sweeps, "
                  "more than %.3g times its tolerance of %.3g P* (raise solver_max_sweeps or "
                  "solver_tolerance, or lower the time step)",
                  residual_ / pstar_, static_cast<long long>(sweeps_), fail_, tol_ / pstar_);
    return buf;
}

void ImplicitScheme::end_interval(Intervals& iv, double contacts_sum) {
    const double m = static_cast<double>(iv_steps_);
    iv.solver_sweeps.push_back(m > 0 ? iv_sweeps_ / m : 0.0);
    iv.solver_sweeps_max.push_back(iv_sweeps_max_);
    iv.solver_residual.push_back(iv_residual_max_ / pstar_);
    iv.slip_reversal.push_back(m > 0 ? iv_reversals_ / m : 0.0);
    iv.slip_reversal_fraction.push_back(contacts_sum > 0 ? iv_reversals_ / contacts_sum : 0.0);
    iv_sweeps_ = iv_reversals_ = iv_residual_max_ = 0.0;
    iv_steps_ = iv_sweeps_max_ = 0;
}

void ImplicitScheme::totals(PhaseResult& out) const {
    out.solver_steps = total_steps_;
    out.solver_sweeps = total_sweeps_;
    out.solver_sweeps_max = total_sweeps_max_;
    out.solver_residual_max = total_residual_max_ / pstar_;
    out.solver_residual_last = residual_ / pstar_;
}

}  // namespace floedem
