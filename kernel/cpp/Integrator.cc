#include "Integrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "Implicit.h"
#include "Neighbours.h"
#include "Overlaps.h"
#include "Threaded.h"

namespace floedem {

double oscillator_dt(double k, double c, double m) {
    const double w = std::sqrt(k / m);
    const double z = c / (2.0 * std::sqrt(k * m));
    return (2.0 / w) / (std::sqrt(1.0 + z * z) + z);
}

namespace {

struct IntervalSums {
    double s[12] = {0};  // normal xx xy yx yy, tangential xx xy yx yy, (unused)
    double contacts = 0, failing = 0, chatter = 0, ke = 0;
    std::int64_t steps = 0;
    void reset() { *this = IntervalSums(); }
};

constexpr double kPi = 3.14159265358979323846;

std::int64_t simd_pairs(Path path, const PairArgs& a, ForceLaw law, bool friction, PairSums& s) {
    if (!a.ut_space || a.fn_prev) return 0;  // readings of the scalar loop only (Paths.h)
    switch (path) {
        case Path::Avx512: return avx512_loops.pairs(a, static_cast<int>(law), friction, s);
        case Path::Avx2: return avx2_loops.pairs(a, static_cast<int>(law), friction, s);
        default: return 0;
    }
}

std::int64_t simd_disks(Path path, const DiskArgs& a, bool friction, bool drag, DiskSums& s) {
    switch (path) {
        case Path::Avx512: return avx512_loops.disks(a, friction, drag, s);
        case Path::Avx2: return avx2_loops.disks(a, friction, drag, s);
        default: return 0;
    }
}

// The strain rate of space for a step: the phase's rate, scaled by the compaction's pressure
// servo (from the previous step's pressure) when that is on.
void space_rate(const Params& p, double pressure_prev, double& ex, double& ey) {
    ex = p.ex;
    ey = p.ey;
    if (p.servo_pressure > 0.0) {
        double g = 1.0 - pressure_prev / p.servo_pressure;
        g = std::min(1.0, std::max(-1.0, g));
        ex = p.ex * g;
        ey = p.ey * g;
    }
}

// The census of the state at an interval end, under the rate the next step would use. The
// list may lack a pair that the last step brought into contact (it is refreshed after the
// interval is recorded): then the census is taken on a refreshed copy.
OverlapCensus census_at_end(const State& s, const Params& p, double disp2, double r_max) {
    double ex, ey;
    space_rate(p, s.pressure_prev, ex, ey);
    if (!NeighbourList::needs_refresh(s, disp2, p.margin, r_max))
        return overlap_census(s, p, ex, ey);
    State copy = s;
    NeighbourList list;
    list.refresh(copy, p.margin);
    return overlap_census(copy, p, ex, ey);
}

template <class T>
T* align64(std::vector<T>& v) {  // v holds 64 bytes more than needed
    const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(v.data());
    return reinterpret_cast<T*>((p + 63) & ~std::uintptr_t(63));
}

// eq. (2) then eq. (1) for disks begin, begin + 1, ...: velocities to n + 1/2, positions to
// n + 1, and the forces zeroed for the next step: the scalar reference of the disk update
// (SimdKernels.h repeats it operation for operation). Returns the first disk
// that moved more than the allowed fraction of its radius (or turned more than 1 rad), or -1.
template <bool Friction>
std::int64_t advance_disks(const DiskArgs& a, std::int64_t begin, DiskSums& out,
                           bool& finite) {
    double disp2 = out.disp2, speed2 = out.speed2;
    for (std::int64_t i = begin; i < a.n; ++i) {
        double* fi = a.f4 + 4 * i;
        double vxi = a.vx[i] + fi[0] * a.dt_m[i];
        double vyi = a.vy[i] + fi[1] * a.dt_m[i];
        double wi = a.w[i];
        if constexpr (Friction) wi += fi[2] * a.dt_i[i];
        if (a.drag_dt > 0.0) {  // preparation only: background drag
            vxi -= a.drag_dt * a.vx[i];
            vyi -= a.drag_dt * a.vy[i];
            wi -= a.drag_dt * a.w[i];
        }
        const double mx = a.dt * vxi, my = a.dt * vyi;
        const double move2 = mx * mx + my * my;
        if (!(move2 <= a.lim2[i]) || !(std::abs(wi) * a.dt <= 1.0)) {
            finite = std::isfinite(move2) && std::isfinite(wi);
            return i;
        }
        a.vx[i] = vxi;
        a.vy[i] = vyi;
        a.w[i] = wi;
        a.x[i] = (a.x[i] + mx) - a.dex * a.x[i];
        a.y[i] = (a.y[i] + my) - a.dey * a.y[i];
        const double dxi = a.ax * a.disp_x[i] + mx;
        const double dyi = a.ay * a.disp_y[i] + my;
        a.disp_x[i] = dxi;
        a.disp_y[i] = dyi;
        disp2 = std::max(disp2, dxi * dxi + dyi * dyi);
        const double v2 = vxi * vxi + vyi * vyi;
        speed2 = std::max(speed2, v2);
        const double ke = a.half_m[i] * v2 + a.half_i[i] * wi * wi;
        if (a.ke_out) a.ke_out[i] = ke;
        else out.ke[i & 7] += ke;
        fi[0] = 0.0;
        fi[1] = 0.0;
        fi[2] = 0.0;
    }
    out.disp2 = disp2;
    out.speed2 = speed2;
    return -1;
}

template <ForceLaw Law, bool Friction>
void time_loop(State& s, const Params& p, const Hooks& hooks, Path path, PhaseResult& out) {
    const std::size_t n = s.n();
    const double dt = p.dt;
    const double r_max = max_radius(s);
    NeighbourList list;
    if (!s.has_list || !list.covers(s, p.margin)) list.refresh(s, p.margin);

    // forces and torques, four doubles per disk (Paths.h), on 64-byte boundaries
    std::vector<double> f4_store(4 * n + 8), dt_m(n), dt_i(n), lim2(n), half_m(n), half_i(n);
    double* const f4 = align64(f4_store);
    double disk_area = 0.0, diameter_sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        dt_m[i] = dt / s.mass[i];
        dt_i[i] = p.model.rotation ? dt / s.inertia[i] : 0.0;  // no rotation: torques discarded
        half_m[i] = 0.5 * s.mass[i];
        half_i[i] = 0.5 * s.inertia[i];
        const double l = p.max_move_fraction * s.radius[i];
        lim2[i] = l * l;
        disk_area += kPi * s.radius[i] * s.radius[i];
        diameter_sum += 2.0 * s.radius[i];
    }
    const double mean_diameter = diameter_sum / static_cast<double>(n);
    if (!p.model.rotation) std::fill(s.omega.begin(), s.omega.end(), 0.0);
    const bool cap_previous = p.model.coulomb_cap == CoulombCap::Previous;
    if (cap_previous && s.fn.size() != s.n_pairs()) s.fn.assign(s.n_pairs(), 0.0);
    const double t0 = s.time;
    const double drag_dt = p.drag * dt;
    std::optional<EnergyBalance> balance;  // the elastic law's (Energy.h)
    if constexpr (Law == ForceLaw::Elastic) balance.emplace(s, p);
    const std::int64_t n_steps = p.n_intervals * p.interval_steps;
    std::size_t next_snapshot = 0;
    IntervalSums acc;
    Intervals& iv = out.intervals;
    auto last_poll = std::chrono::steady_clock::now();
    const bool implicit = p.scheme == Scheme::Implicit;
    ImplicitScheme scheme(p, implicit ? n : 0);
    std::optional<ThreadedLoops> par;  // Threaded.h; none on one thread
    const int threads = threads_for(p.threads, n);
    if (threads > 1) {
        par.emplace(threads, path, n);
        par->list_changed(s);
    }
    // the pair loop over a's pairs, and the disk update over a's disks (eq. 2 then eq. 1)
    auto pair_range = [path](const PairArgs& a, PairSums& sums) {
        const std::int64_t done = simd_pairs(path, a, Law, Friction, sums);
        return done >= 0 && contact_forces<Law, Friction, false>(a, done, sums, nullptr);
    };
    auto disk_range = [path, drag_dt](const DiskArgs& a, DiskSums& sums, bool& finite) {
        return advance_disks<Friction>(a, simd_disks(path, a, Friction, drag_dt > 0.0, sums),
                                       sums, finite);
    };

    auto fail = [&](std::int64_t step, std::int64_t disk, const std::string& what) {
        out.status = Status::Unstable;
        out.bad_step = step;
        out.bad_time = t0 + step * dt;
        out.bad_disk = disk;
        out.what = what;
        out.refreshes = list.refreshes();
    };

    for (std::int64_t step = 0; step < n_steps; ++step) {
        double ex, ey;
        space_rate(p, s.pressure_prev, ex, ey);
        // f4 is zero here: so allocated, then zeroed by each disk update
        EnergySums* energy = nullptr;
        if constexpr (Law == ForceLaw::Elastic) energy = balance->begin_step();
        PairArgs pa = pair_args(s, p, ex, ey, f4, energy);
        pa.cap_previous = cap_previous && step > 0;  // the first step has no previous one
        PairSums ps{};
        const double dex = dt * ex, dey = dt * ey;
        const double ax = 1.0 - dex, ay = 1.0 - dey;
        const DiskArgs da{s.x.data(), s.y.data(), s.vx.data(), s.vy.data(), s.omega.data(),
                          s.disp_x.data(), s.disp_y.data(), f4,
                          dt_m.data(), dt_i.data(), lim2.data(), half_m.data(), half_i.data(),
                          static_cast<std::int64_t>(n), dt, dex, dey, ax, ay, drag_dt};
        DiskSums ds{};
        bool finite = true, moved = false;
        std::int64_t bad = -1;
        const bool snap = next_snapshot < p.snapshot_steps.size() &&
                          p.snapshot_steps[next_snapshot] == step;
        bool ok;
        if (snap) {
            out.snapshots.push_back({step, s.time, s.lx, s.ly, {}, s.x, s.y});
            std::vector<ContactRecord>* rec = &out.snapshots.back().contacts;
            ok = implicit ? scheme.forces(pa, s.fn.data(), dt_m.data(), dt_i.data(), ps, rec)
                          : contact_forces<Law, Friction, true>(pa, 0, ps, rec);
            ++next_snapshot;
        } else if (implicit) {
            ok = scheme.forces(pa, s.fn.data(), dt_m.data(), dt_i.data(), ps, nullptr);
        } else if (par) {  // the pairs and the disks together (Threaded.h)
            ok = par->step(pa, ps, da, ds, bad, finite, Friction, Law == ForceLaw::Elastic,
                           pair_range, disk_range);
            moved = true;
        } else {
            ok = pair_range(pa, ps);
        }
        if (!ok) return fail(step, -1, "two disks with coincident centres");
        if (implicit && scheme.failed()) {
            fail(step, -1, scheme.failure());
            out.status = Status::SolverFailed;
            scheme.totals(out);
            return;
        }
        const StepSums sums = reduce(ps);
        if constexpr (Law == ForceLaw::Elastic) balance->contacts(ex, ey);

        const double area = s.lx * s.ly;
        const double sn[4] = {sums.sn_xx, sums.sn_xy, sums.sn_xy, sums.sn_yy};
        const double st[4] = {sums.st_xx, sums.st_xy, sums.st_yx, sums.st_yy};
        for (int c = 0; c < 4; ++c) {
            acc.s[c] += sn[c] / area;
            acc.s[4 + c] += st[c] / area;
        }
        acc.contacts += static_cast<double>(sums.contacts);
        acc.failing += static_cast<double>(sums.failing);
        acc.chatter += static_cast<double>(sums.chatter);
        s.pressure_prev = 0.5 * (sn[0] + sn[3] + st[0] + st[3]) / area;

        // eq. (2) then eq. (1): velocities to n + 1/2, positions to n + 1
        if (!moved) {
            if (par) par->disks(da, ds, bad, finite, disk_range);
            else bad = disk_range(da, ds, finite);
        }
        if (bad >= 0)
            return fail(step, bad,
                        finite ? "a disk moved more than the allowed fraction of its "
                                 "radius (or turned more than 1 rad) in one step"
                               : "non-finite velocity");
        const double ke = sum8(ds.ke), disp2 = ds.disp2, speed2 = ds.speed2;
        if constexpr (Law == ForceLaw::Elastic)
            if (!balance->disks(ke)) return fail(step, -1, balance->what());
        s.lx = s.lx - dex * s.lx;
        s.ly = s.ly - dey * s.ly;
        s.growth_x *= ax;
        s.growth_y *= ay;
        // The clock advances like the rest of the state, one step at a time, so that a run
        // split in two through the State reports bitwise the same times as one run.
        s.time = s.time + dt;
        acc.ke += ke;
        ++acc.steps;
        out.steps = step + 1;

        if (acc.steps == p.interval_steps) {
            const double m = static_cast<double>(acc.steps);
            iv.time.push_back(s.time);
            for (int c = 0; c < 4; ++c) {
                const double a = acc.s[c] / m, b = acc.s[4 + c] / m;
                iv.stress_normal.push_back(a);
                iv.stress_tangential.push_back(b);
                iv.stress.push_back(a + b);
            }
            const double contacts = acc.contacts / m;
            iv.contacts.push_back(contacts);
            iv.coordination.push_back(2.0 * contacts / static_cast<double>(n));
            iv.failing_fraction.push_back(acc.contacts > 0 ? acc.failing / acc.contacts : 0.0);
            iv.chatter.push_back(acc.chatter / m);
            iv.chatter_fraction.push_back(acc.contacts > 0 ? acc.chatter / acc.contacts : 0.0);
            iv.kinetic_energy.push_back(acc.ke / m);
            iv.kinetic_energy_end.push_back(ke);
            iv.speed_max_end.push_back(std::sqrt(speed2));
            iv.lx.push_back(s.lx);
            iv.ly.push_back(s.ly);
            iv.area_fraction.push_back(disk_area / (s.lx * s.ly));
            const OverlapCensus oc = census_at_end(s, p, disp2, r_max);
            iv.overlaps.push_back(oc.overlaps);
            iv.unloaded_overlaps.push_back(oc.unloaded);
            iv.overlap_mean.push_back(
                oc.overlaps > 0 ? oc.overlap_sum / static_cast<double>(oc.overlaps) / mean_diameter
                                : 0.0);
            // inclusion-exclusion to the pairs: exact while no point lies in three disks
            const double cell_area = s.lx * s.ly;
            const double open = (cell_area - disk_area) + oc.lens_sum;
            iv.open_area.push_back(open);
            iv.open_area_fraction.push_back(open / cell_area);
            if (implicit) scheme.end_interval(iv, acc.contacts);
            if constexpr (Law == ForceLaw::Elastic) iv.energy.push_back(balance->take_interval());
            acc.reset();
            if (hooks.on_interval && !hooks.on_interval(iv, step + 1)) {
                out.status = Status::Interrupted;
                break;
            }
            const std::size_t k = iv.size() - 1;
            const StopCriteria& c = p.stop;
            const double pressure = 0.5 * (iv.stress[4 * k] + iv.stress[4 * k + 3]);
            if (c.enabled && pressure >= c.pressure_min && pressure <= c.pressure_max &&
                iv.coordination[k] >= c.coordination_min && ke <= c.kinetic_energy_max &&
                iv.speed_max_end[k] <= c.speed_max) {
                out.status = Status::Stopped;
                break;
            }
        }

        if (NeighbourList::needs_refresh(s, disp2, p.margin, r_max)) {
            const double range = interaction_range(r_max, p.margin);
            if (s.lx < 2.0 * range || s.ly < 2.0 * range)
                return fail(step, -1, "the cell has shrunk below twice the interaction range");
            list.refresh(s, p.margin);
            if (par) par->list_changed(s);
        }
        if ((step & 255) == 255 && hooks.keep_going) {
            const auto now = std::chrono::steady_clock::now();
            if (now - last_poll > std::chrono::milliseconds(100)) {
                last_poll = now;
                if (!hooks.keep_going()) {
                    out.status = Status::Interrupted;
                    break;
                }
            }
        }
    }
    out.refreshes = list.refreshes();
    if (implicit) scheme.totals(out);
}

}  // namespace

PhaseResult run_phase(State& s, const Params& p, const Hooks& hooks) {
    PhaseResult out;
    const bool friction = p.mu > 0.0;
    const Path path = selected_path();
    if (p.scheme == Scheme::Implicit && p.law != ForceLaw::ViscousPlastic)
        throw std::invalid_argument("the implicit scheme is for the viscous-plastic law only");
    if (p.law == ForceLaw::ViscousPlastic) {
        if (friction) time_loop<ForceLaw::ViscousPlastic, true>(s, p, hooks, path, out);
        else time_loop<ForceLaw::ViscousPlastic, false>(s, p, hooks, path, out);
    } else {
        if (friction) time_loop<ForceLaw::Elastic, true>(s, p, hooks, path, out);
        else time_loop<ForceLaw::Elastic, false>(s, p, hooks, path, out);
    }
    return out;
}

}  // namespace floedem
