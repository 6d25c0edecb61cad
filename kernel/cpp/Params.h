// Parameters of one phase (a compaction, a relaxation, an experiment), trusted after the
// Python layer has validated them.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace floedem {

enum class ForceLaw : int {
    ViscousPlastic = 0,  // eq. (4)-(5): kv * closing speed, capped at P*, no tension
    Elastic = 1,         // preparation: kn * overlap (+ cn * closing speed), no tension
};

// The time scheme of the normal force: explicit (eq. 2 with the force of eq. 4 at the old
// velocity) or implicit (the force at the velocity it produces; Implicit.h).
enum class Scheme : int { Explicit = 0, Implicit = 1 };

// How the implicit scheme takes the tangential force (Implicit.h): lagged (the explicit spring
// of eq. 6 at the old velocity, capped by eq. 7 against the new normal force; the step bound
// by that spring) or implicit (the spring at the new velocity too, solved with the normal
// force contact by contact; no stability bound of its own).
enum class Tangential : int { Lagged = 0, Implicit = 1 };

// Settings of the implicit scheme's contact solver (projected Gauss-Seidel, Implicit.h). The
// only place their defaults are written: floedem.core.SolverSettings reads them from here
// (measured: docs/implicit.md).
struct SolverSettings {
    double tolerance = 1e-3;       // residual that ends the sweeps, in units of P*
    std::int64_t max_sweeps = 200; // most sweeps per step
    double relaxation = 1.4;       // over-relaxation factor, in (0, 2)
    // over-relaxation of the tangentially implicit variant's tangential row, in (0, 2); 0:
    // the relaxation's (at mu = 1 an over-relaxed tangential row, capped by the iterate's
    // normal force, cycles: docs/implicit.md)
    double tangential_relaxation = 0.0;
    // weight theta of the new velocity in the implicit tangential spring, in [0.5, 1]: 1,
    // backward Euler (damps the spring); 0.5, the trapezoidal rule (does not)
    double tangential_theta = 1.0;
    double fail_factor = 100.0;    // fail where the residual ends above this many tolerances
    Tangential tangential = Tangential::Lagged;
};

// Eq. (7)'s Coulomb cap: against the normal force of the same step (the model, docs/model.md)
// or against the contact's normal force of the previous step (a reading the paper leaves open;
// the first step of a phase, which has no previous one, caps against its own).
enum class CoulombCap : int { Current = 0, Previous = 1 };

// Readings of the contact model that the paper leaves open (floedem.studies.readings); the
// defaults are the model of docs/model.md, and at them every path gives the bits it gave
// before the readings existed. The only place their defaults are written: floedem.core.Model
// reads them from here.
struct ModelReading {
    // false: the disks do not rotate, their spins held at zero (zeroed at the phase start, the
    // torques discarded: dt / I taken as 0), an exact constraint, not a large I
    bool rotation = true;
    CoulombCap coulomb_cap = CoulombCap::Current;
    // false: U_t of eq. (3) without the strain rate of space, (u_j - u_i) . t - omega_i r_i -
    // omega_j r_j (contradicts eq. (3) as printed; the normal part keeps it)
    bool tangential_space = true;
};

// A phase stops early, at the end of an interval, once every enabled bound holds.
struct StopCriteria {
    bool enabled = false;
    double pressure_min = -std::numeric_limits<double>::infinity();  // interval mean, N/m
    double pressure_max = std::numeric_limits<double>::infinity();
    double coordination_min = 0.0;                                   // interval mean
    double kinetic_energy_max = std::numeric_limits<double>::infinity();  // at interval end, J
    double speed_max = std::numeric_limits<double>::infinity();      // at interval end, m/s
};

struct Params {
    ForceLaw law = ForceLaw::ViscousPlastic;
    double ex = 0.0, ey = 0.0;  // principal strain rates of space, convergence positive (1/s)
    double kv = 0.0;            // viscous coefficient (N s/m)
    double ks = 0.0;            // tangential spring (N/m)
    double pstar = 0.0;         // plastic limit P* (N)
    double mu = 0.0;            // Coulomb friction coefficient
    double kn = 0.0;            // elastic normal stiffness (N/m), preparation only
    double cn = 0.0;            // normal damping (N s/m), preparation only
    double drag = 0.0;          // background drag on peculiar motion (1/s), preparation only
    double dt = 0.0;
    std::int64_t n_intervals = 0;
    std::int64_t interval_steps = 0;
    double margin = 0.0;             // neighbour-list skin (m)
    double max_move_fraction = 0.5;  // instability: displacement per step over radius
    // instability of the elastic law: energy gained beyond the work done, over the energy
    // that has flowed (Energy.h); infinite: no check
    double energy_tolerance = std::numeric_limits<double>::infinity();
    // Pressure servo for compaction: the isotropic rate is ex * clamp(1 - p / p_target, -1, 1),
    // with p the previous step's pressure. Disabled when servo_pressure <= 0.
    double servo_pressure = 0.0;
    StopCriteria stop;
    Scheme scheme = Scheme::Explicit;
    SolverSettings solver;
    ModelReading model;
    std::vector<std::int64_t> snapshot_steps;  // step indices within the phase, sorted
    // Threads of the explicit pair loop and the disk update (Threaded.h): not a result-changing
    // setting, every count gives bitwise the same results.
    int threads = 1;
};

}  // namespace floedem
