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
    // explicit scheme. dt_m: dt / mass per disk. Returns false on coincident centres.
    bool forces(const PairArgs& a, double* fn, const double* dt_m, PairSums& sums,
                std::vector<ContactRecord>* record);

    // The last solve ended far above its tolerance (residual > fail_factor * tolerance).
    bool failed() const;
    std::string failure() const;  // what failed, for the phase's report

    // Per-interval solver statistics (means over the interval's steps) onto iv, then reset.
    void end_interval(Intervals& iv, double contacts_sum);
    void totals(PhaseResult& out) const;

private:
    template <bool Friction>
    bool solve(const PairArgs& a, double* fn, const double* dt_m, PairSums& sums,
               std::vector<ContactRecord>* record);

    // what a sweep reads of one contact, in one cache line
    struct Contact {
        std::int32_t i, j;
        double nx, ny;
        double s;     // deformation of space: u = (v_j - v_i) . n - s, s = (ex dx, ey dy) . n
        double A, B;  // g = A F - B u: a / (1 + a) and kv / (1 + a), a = kv dt W_kk
        double fn;    // the iterate
    };

    double kv_, pstar_, mu_, tol_, omega_, fail_;
    std::int64_t max_sweeps_;
    std::vector<Contact> c_;
    std::vector<std::int64_t> pair_;  // listed pair of each contact
    std::vector<double> d_;           // centre distance of each contact (snapshots)
    std::vector<double> ft_trial_;    // explicit spring of each contact, eq. (6), uncapped
    std::vector<double> vx_, vy_;     // the velocities of the iterate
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
