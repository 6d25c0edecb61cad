#include "Energy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace floedem {

namespace {

// The stored energy is a sum over differences of positions (overlaps r_i + r_j - d): its last
// bits are noise of about 1e-13 of its value, which a sample at rest (nothing flowing, no
// kinetic energy) must not read as a gain.
constexpr double kRoundOff = 1e-8;

double sum8(const double* a) {
    return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

}  // namespace

EnergyBalance::EnergyBalance(const State& s, const Params& p)
    : dt_(p.dt), drag_dt_(p.drag * p.dt), inv_ks_(p.mu > 0.0 ? 1.0 / p.ks : 0.0),
      tolerance_(p.energy_tolerance), sums_() {
    // as the disk update sums it (Integrator.cc), so that a phase run in two calls starts
    // its second from the same bits
    double ke[8] = {0};
    for (std::size_t i = 0; i < s.n(); ++i) {
        const double v2 = s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i];
        ke[i & 7] += (0.5 * s.mass[i]) * v2 + ((0.5 * s.inertia[i]) * s.omega[i]) * s.omega[i];
    }
    kinetic_prev_ = sum8(ke);
}

EnergySums* EnergyBalance::begin_step() {
    sums_ = EnergySums();
    return &sums_;
}

void EnergyBalance::contacts(double ex, double ey) {
    const EnergySums& s = sums_;
    // springs at x^n: kn delta^2 / 2 and, with friction, f^2 / (2 ks) (eq. 6)
    stored_ = 0.5 * sum8(s.spring) + (0.5 * inv_ks_) * sum8(s.tangent2);
    now_.ex = ex;
    now_.ey = ey;
    now_.virial_x = sum8(s.virial_x);
    now_.virial_y = sum8(s.virial_y);
    // the dashpot's rate cn un^2, or kn delta un where the no-tension cut drops the spring,
    // at the closing speed of the step (from the velocities at n - 1/2)
    now_.normal = dt_ * sum8(s.dashpot);
    // the cap of eq. (7) slides the spring by (f* - f) / ks against the force f
    now_.slip = inv_ks_ * sum8(s.slip);
}

bool EnergyBalance::disks(double kinetic) {
    // The leapfrog's kinetic energy at step n is the mean of its half steps (with it, the
    // energy of a linear spring is conserved to second order); drag removes
    // drag dt m u^{n-1/2} . (u^{n-1/2} + u^{n+1/2}) / 2, close to drag dt (K^{n-1/2} + K^{n+1/2}).
    const double k_mean = 0.5 * (kinetic_prev_ + kinetic);
    now_.drag = drag_dt_ * (kinetic_prev_ + kinetic);
    const double energy = k_mean + stored_;
    if (!started_) {
        energy0_ = energy;
        started_ = true;
    } else {
        // From step n - 1 to n, each flow at the middle of the interval: eq. (1) moved the
        // separations by the strain of step n - 1, against the mean of the forces at both ends;
        // the closing speeds of step n are those of n - 1/2, and its Coulomb cap takes energy
        // from the springs between n - 1 and n; the drag of a step acts on both half steps
        // of its kinetic energy.
        const double work = dt_ * (prev_.ex * (0.5 * (prev_.virial_x + now_.virial_x)) +
                                   prev_.ey * (0.5 * (prev_.virial_y + now_.virial_y)));
        const double normal = now_.normal;
        const double slip = now_.slip;
        const double drag = 0.5 * (prev_.drag + now_.drag);
        net_ += ((work - normal) - slip) - drag;
        flow_ += ((std::abs(work) + normal) + slip) + drag;
        interval_.work += work;
        interval_.dissipated_normal += normal;
        interval_.dissipated_slip += slip;
        interval_.dissipated_drag += drag;
    }
    prev_ = now_;
    kinetic_prev_ = kinetic;
    residual_ = (energy - energy0_) - net_;
    // the energy turned over: what flowed in and out, and the kinetic energy (its largest in
    // the interval, since two disks at the turn of a collision hold all theirs in the spring)
    kinetic_max_ = std::max(kinetic_max_, k_mean);
    scale_ = (flow_ + kinetic_max_) + kRoundOff * std::abs(stored_);
    interval_.stored = stored_;
    interval_.residual = residual_;
    if (scale_ > 0.0) interval_.residual_max = std::max(interval_.residual_max, residual_ / scale_);
    return !(residual_ > tolerance_ * scale_);
}

EnergyInterval EnergyBalance::take_interval() {
    const EnergyInterval out = interval_;
    interval_ = EnergyInterval();
    started_ = false;  // the next interval's balance starts from its first step
    net_ = flow_ = kinetic_max_ = 0.0;
    return out;
}

std::string EnergyBalance::what() const {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "energy balance: the disks gained %.3g J beyond the work done on them in "
                  "this averaging interval, %.3g%% of the energy turned over (work done, energy "
                  "dissipated and the largest kinetic energy; energy_tolerance %.3g%%): the "
                  "time step is too long for the elastic contacts",
                  residual_, 100.0 * residual_ / scale_, 100.0 * tolerance_);
    return buf;
}

}  // namespace floedem
