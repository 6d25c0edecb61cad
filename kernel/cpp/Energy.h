// The energy balance of the elastic law (the preparation's compaction), step by step: the
// kinetic energy plus the energy stored in the normal and tangential springs against the work
// done on the disks by the deformation of space and the energy dissipated (dashpot and
// no-tension cut, Coulomb slip, background drag).
//
// In continuous time, with U the relative velocity of eq. (3), F the force on j and delta the
// overlap,
//   d/dt (K + V) = sum_c F . (ex dx, ey dy) - sum_c (kn delta - fn) un - D_slip - D_drag,
// since the disks' peculiar velocities see U less the deformation of space: the first sum is
// the work of the strain (the stress power), the second the dashpot (cn un^2) and the
// no-tension cut (kn delta un, while the spring pulls apart faster than fn can follow).
// Over each averaging interval, from its first step n0 to step n, the residual
//   R_n = (K_n + V_n) - (K_n0 + V_n0) - (work done - energy dissipated from n0 to n)
// vanishes in exact arithmetic and continuous time. (Each interval is balanced on its own, so
// that a phase run in two calls gives the same bits, and so that an instability late in a
// long compaction is not diluted by all the energy that flowed before it; the step from one
// interval's last step to the next one's first is in neither.) The leapfrog conserves the
// energy of a linear spring to second order, with K_n the mean of K at n - 1/2 and n + 1/2;
// the dashpot works with the velocity half a step old, which over-counts the dissipation of a
// collision by about cn dt |change of un^2| / 4: at a stable step R stays a few percent of the
// energy turned over, to first order in dt (over the workflow's compactions at most 4.1% at
// the preparation's safety factor 0.2, 5.0% at 0.35, the largest stable one). Past the
// stable step the scheme creates energy: R grows exponentially from the first steps and
// soon matches the whole flow, long before a disk jumps by half its radius.
#pragma once

#include <cstdint>
#include <string>

#include "Params.h"
#include "Paths.h"
#include "State.h"

namespace floedem {

// Energies of one averaging interval (J): flows summed over its steps, levels at its end.
struct EnergyInterval {
    double work = 0.0;               // done on the disks by the strain of space
    double dissipated_normal = 0.0;  // dashpot and no-tension cut
    double dissipated_slip = 0.0;    // Coulomb slip
    double dissipated_drag = 0.0;    // background drag
    double stored = 0.0;             // normal and tangential springs, at the last step
    double residual = 0.0;           // gained beyond the work done, at the last step
    double residual_max = 0.0;       // largest residual over the energy scale in the interval
};

class EnergyBalance {
public:
    // For a phase of p from s (its kinetic energy is that of the half step before the first).
    EnergyBalance(const State& s, const Params& p);

    EnergySums* begin_step();  // zeroed, for the pair loop of the step
    // After the pair loop of step n (positions x^n, the forces of step n), with the strain
    // rate of space of the step.
    void contacts(double ex, double ey);
    // The kinetic energy at n + 1/2 after the disk update; false once the residual exceeds
    // the tolerance (then what() says by how much).
    bool disks(double kinetic);

    EnergyInterval take_interval();  // the interval so far, then starts the next
    std::string what() const;

private:
    struct Step {  // what step n contributes
        double ex = 0.0, ey = 0.0, virial_x = 0.0, virial_y = 0.0;
        double normal = 0.0, slip = 0.0, drag = 0.0;  // dissipated in one step (J)
    };
    double dt_, drag_dt_, inv_ks_, tolerance_;
    EnergySums sums_;
    double kinetic_prev_;  // K at n - 1/2
    double stored_ = 0.0;  // springs at x^n
    Step now_, prev_;
    bool started_ = false;  // the interval's first step is done
    double energy0_ = 0.0;  // K + V at the interval's first step
    double net_ = 0.0;   // work done minus energy dissipated in the interval up to step n
    double flow_ = 0.0;  // work done plus energy dissipated in the interval up to step n
    double kinetic_max_ = 0.0;  // the largest kinetic energy in the interval up to step n
    double residual_ = 0.0, scale_ = 0.0;
    EnergyInterval interval_;
};

}  // namespace floedem
