// The implicit viscous-plastic scheme (docs/implicit.md): the normal force of eq. (4)-(5) taken at the
// velocity it produces (backward Euler in velocity), so that the viscous force no longer
// bounds the time step. The tangential spring (eq. 6), its Coulomb cap (eq. 7, against the new
// normal force) and the rotation stay explicit; the disk update (eq. 1-2) is the explicit one.
//
// In one step, with v* = v^{n-1/2} + dt M^-1 J_t^T F_t the velocity without the normal forces
// and W = J_n M^-1 J_n^T (1/kg; J_n the normal rows, one per contact), the normal forces F (N,
// compressive positive) solve
//
//     F_k = clamp(kv c_k(v), 0, P*),   v = v* + dt M^-1 J_n^T F,
//
// with c_k = -u_k the closing speed of eq. (3) (u_k: separating speed, with the deformation
// of space) at the new velocity: u(v) = u* + dt W F. Written as the box-constrained linear
// complementarity problem
//
//     0 <= F <= P*  for  w = A F + q,  A = W + I / (kv dt),  q = u* / dt,
//     F_k = 0 => w_k >= 0,  0 < F_k < P* => w_k = 0,  F_k = P* => w_k <= 0,
//
// A is symmetric positive definite for finite kv (W is positive semi-definite): one solution,
// and the normal direction is unconditionally stable. kv = infinity (A = W, singular for a
// network with more contacts than degrees of freedom) is a limit, not a run.
//
// The tangential force in v* is the explicit spring (eq. 6) capped (eq. 7) against the last
// step's normal force; the step's own tangential force, the one applied and reported, is the
// same spring capped against the new normal force. Capping inside the solve against the
// iterate would couple F_t to F through the cap (a non-symmetric, non-smooth problem):
// measured on a 1000-disk sample at kv = 2000, projected Gauss-Seidel then stalls at
// residuals of 0.1 to 0.5 P* for mu = 1 even without over-relaxation, and for mu = 0.5 from
// omega = 1.5. The lagged cap keeps the problem the symmetric one above; the splitting error
// is the change of the cap within one step.
//
// Solver: projected Gauss-Seidel over the contacts in a fixed order (a colouring of the list
// order, Implicit.cc), warm started from the last step's normal forces (State::fn), with
// over-relaxation omega: at contact k, with the current velocities,
//
//     g = (a_k F_k + kv c_k) / (1 + a_k),  a_k = kv dt W_kk,  F_k <- clamp(F_k + omega (g - F_k)),
//
// g being the exact solution of contact k's scalar problem with the others held. The residual
// of a sweep is the largest |clamp(g) - F_k| it met (N; the diagonally scaled natural
// residual of the problem above); sweeps stop once it is at most tolerance * P*, or after
// max_sweeps. One thread, fixed order: bitwise reproducible.
//
// The tangentially implicit variant (SolverSettings::tangential = implicit; docs/implicit.md,
// "The tangentially implicit variant"): the tangential spring of eq. (6) taken at the new
// velocity too, backward Euler in both directions,
//
//     F_k = clamp(kv c_k(v), 0, P*),   T_k = clamp(T_k^{n-1} - ks dt U_k(v), -mu F_k, mu F_k),
//     v = v^{n-1/2} + dt M^-1 J^T (F, T),  omega = omega^{n-1/2} - dt I^-1 (r_i T, r_j T),
//
// U_k the tangential relative speed at the contact point (rotation included), T^{n-1} the
// contact's last tangential force. Solved by nonsmooth Gauss-Seidel over the contacts (as in
// Moreau-Jean contact dynamics), each contact's 2-D problem exactly with the others held: the
// two-disk block of W is diagonal (the normal and tangential rows are orthogonal in
// translation and the rotation enters the tangential row only), so F_k is today's scalar
// solution g above and T_k, with b_k = ks dt (dt/m_i + dt/m_j + r_i^2 dt/I_i + r_j^2 dt/I_j),
//
//     h = (b_k T_k + T_k^{n-1} - ks dt U_k) / (1 + b_k),  T_k <- clamp(T_k + omega_t (h - T_k), +-mu F_k),
//
// the exact solution of the scalar problem T = clamp(T^{n-1} - ks dt U(T), +-mu F_k) (the
// unconstrained root, projected: the map is a contraction composed with a projection). The
// two couple only through the cap. Warm start: the last step's F and T; the residual also
// takes |clamp(h) - T_k|. The spring's period-2 mode is gone (backward Euler damps it), so no
// stability bound remains: what bounds the step is the accuracy (docs/implicit.md). The
// problem is not symmetric (the cap follows F): at omega = 1.4 the sweeps can stall at
// residuals of 0.4 P* (measured, docs/implicit.md); at omega = 1 or with a fixed number of
// sweeps they do not hold the run up. omega_t (SolverSettings::tangential_relaxation, the
// relaxation unless given) over-relaxes the tangential row alone: the normal row at omega =
// 1.4 and the tangential at 1 keep the normal row's speed-up without the cycling of the cap
// (measured at kv = 100, docs/implicit.md). theta (SolverSettings::tangential_theta) weighs
// the new velocity in the spring, T = clamp(T^{n-1} - ks dt ((1 - theta) U^{n-1/2} + theta
// U(v))): b_k, ks dt and the constant then read theta b_k, theta ks dt and T^{n-1} - (1 -
// theta) ks dt U^{n-1/2}; 1 is backward Euler (the default, its bits unchanged), 0.5 the
// trapezoidal rule, which does not damp the spring.
//
// The readings of ModelReading (Params.h) enter as in the explicit pair loop: without
// rotation dt / I is 0 (the spins stay zero); U_t without the strain rate of space drops its
// term from the tangential row (and from the lagged spring); with the cap on the previous
// step's normal force, eq. (7) caps against the warm start's F_k^{n-1} in the sweep and in the
// force applied, which uncouples T_k from the iterate F_k.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "Contacts.h"
#include "Integrator.h"
#include "Params.h"
#include "Paths.h"

namespace floedem {

class ImplicitScheme {
public:
    ImplicitScheme(const Params& p, std::size_t n_disks);

    // The contact forces of one step from the positions x^n and velocities v^{n-1/2} of a:
    // forces and torques into a.f4, stress sums and counts into sums, the contact history
    // (a.ft, a.fstate, fn: one per listed pair) updated, as contact_forces does for the
    // explicit scheme. dt_m, dt_i: dt / mass and dt / moment of inertia per disk. Returns
    // false on coincident centres.
    bool forces(const PairArgs& a, double* fn, const double* dt_m, const double* dt_i,
                PairSums& sums, std::vector<ContactRecord>* record);

    // The last solve ended far above its tolerance (residual > fail_factor * tolerance).
    bool failed() const;
    std::string failure() const;  // what failed, for the phase's report

    // Per-interval solver statistics (means over the interval's steps) onto iv, then reset.
    void end_interval(Intervals& iv, double contacts_sum);
    void totals(PhaseResult& out) const;

private:
    template <bool Friction, bool TangentImplicit>
    bool solve(const PairArgs& a, double* fn, const double* dt_m, const double* dt_i,
               PairSums& sums, std::vector<ContactRecord>* record);

    struct Contact;
    struct TangentRow;
    template <bool CapPrevious>
    void sweep_tangent(Contact* cs, TangentRow* ts, std::size_t nc, const double* dt_m);

    // what a sweep reads of one contact, in one cache line
    struct Contact {
        std::int32_t i, j;
        double nx, ny;
        double s;     // deformation of space: u = (v_j - v_i) . n - s, s = (ex dx, ey dy) . n
        double A, B;  // g = A F - B u: a / (1 + a) and kv / (1 + a), a = kv dt W_kk
        double fn;    // the iterate
    };
    // what the tangentially implicit variant reads besides (h = At T + Ct - Bt U)
    struct TangentRow {
        double s;       // deformation of space along the tangent: (ex dx, ey dy) . t
        double At, Bt, Ct;  // b / (1 + b), ks dt / (1 + b), T^{n-1} / (1 + b)
        double ri, rj;  // lever arms
        double qi, qj;  // r dt / I of each disk: the spin change per unit tangential force
        double ft;      // the iterate
        double cap;     // mu times the previous step's normal force (CoulombCap::Previous)
    };

    double kv_, pstar_, mu_, tol_, omega_, omega_t_, theta_, fail_;
    bool tangent_;  // the tangentially implicit variant
    std::int64_t max_sweeps_;
    std::vector<Contact> c_;
    std::vector<std::int64_t> pair_;  // listed pair of each contact
    std::vector<double> d_;           // centre distance of each contact (snapshots)
    std::vector<double> ft_trial_;    // explicit spring of each contact, eq. (6), uncapped
    std::vector<double> vx_, vy_;     // the velocities of the iterate
    std::vector<double> wz_;          // its spins (the tangentially implicit variant)
    std::vector<TangentRow> t_, tsweep_; // its tangential data, list and sweep order
    std::vector<Contact> sweep_;      // the contacts in sweep order
    std::vector<std::uint64_t> mask_; // colours used by each disk's contacts
    std::vector<std::int32_t> colour_, start_;

    // last step
    std::int64_t sweeps_ = 0;
    double residual_ = 0.0;  // N
    // interval and phase sums
    double iv_sweeps_ = 0.0, iv_reversals_ = 0.0, iv_residual_max_ = 0.0;
    std::int64_t iv_steps_ = 0, iv_sweeps_max_ = 0;
    std::int64_t total_sweeps_ = 0, total_steps_ = 0, total_sweeps_max_ = 0;
    double total_residual_max_ = 0.0;
    std::int64_t reversals_ = 0;  // last step
};

}  // namespace floedem
