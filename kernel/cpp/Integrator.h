// The leapfrog time loop of one phase (eq. 1-2) and the time step (eq. 10).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "Contacts.h"
#include "Energy.h"
#include "Params.h"
#include "State.h"

namespace floedem {

// eq. (10): stable step of the explicit damped oscillator m x'' + c x' + k x = 0,
// (2 / w) (sqrt(1 + z^2) - z), written as (2 / w) / (sqrt(1 + z^2) + z) to avoid cancellation.
double oscillator_dt(double k, double c, double m);

enum class Status : int {
    Completed = 0, Stopped = 1, Unstable = 2, Interrupted = 3,
    SolverFailed = 4,  // the implicit scheme's contact solve ended far above its tolerance
};

// Per-interval averages (over every step of the interval) and end-of-interval values.
struct Intervals {
    std::vector<double> time;                 // end of interval (s)
    std::vector<double> stress, stress_normal, stress_tangential;  // 4 per interval: xx xy yx yy
    std::vector<double> contacts, coordination, failing_fraction, chatter, chatter_fraction;
    std::vector<double> kinetic_energy, kinetic_energy_end, speed_max_end;
    std::vector<double> lx, ly, area_fraction;
    // the overlapping pairs at the interval end (Overlaps.h): their number, those the law
    // gives no normal force, their mean overlap over the mean diameter, and the void area
    // (cell minus disks plus lenses, m2) with its fraction of the cell
    std::vector<std::int64_t> overlaps, unloaded_overlaps;
    std::vector<double> overlap_mean, open_area, open_area_fraction;
    // the implicit scheme only (Implicit.h): sweeps per step (mean, most), the largest final
    // residual (units of P*), and the tangential forces that jumped from one Coulomb cap to
    // the other in one step (mean per step, and over the contacts)
    std::vector<double> solver_sweeps;
    std::vector<std::int64_t> solver_sweeps_max;
    std::vector<double> solver_residual, slip_reversal, slip_reversal_fraction;
    std::vector<EnergyInterval> energy;  // the elastic law's energy balance (Energy.h)
    std::size_t size() const { return time.size(); }
};

struct Snapshot {
    std::int64_t step;
    double time;
    double lx, ly;
    std::vector<ContactRecord> contacts;
    std::vector<double> x, y;  // disk positions at the snapshot
};

struct PhaseResult {
    Status status = Status::Completed;
    std::int64_t steps = 0;
    std::int64_t refreshes = 0;
    // instability report
    std::int64_t bad_step = -1;
    double bad_time = 0.0;
    std::int64_t bad_disk = -1;
    std::string what;
    // the implicit scheme's solves: steps, sweeps (sum and most in one step), the largest
    // final residual (units of P*)
    std::int64_t solver_steps = 0, solver_sweeps = 0, solver_sweeps_max = 0;
    double solver_residual_max = 0.0, solver_residual_last = 0.0;
    Intervals intervals;
    std::vector<Snapshot> snapshots;
};

struct Hooks {
    // after each interval; false stops the phase
    std::function<bool(const Intervals&, std::int64_t step)> on_interval;
    std::function<bool()> keep_going;  // polled about every 0.1 s; false stops the phase
};

PhaseResult run_phase(State& s, const Params& p, const Hooks& hooks);

}  // namespace floedem
