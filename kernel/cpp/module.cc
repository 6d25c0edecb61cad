// pybind11 bindings: arrays in, arrays out, and the phase parameters as the Params struct
// itself (Params.h, bound field by field; floedem.kernel.kernel_params fills it). The Python
// layer (floedem.kernel) validates every input; here we check only what could corrupt memory
// (shapes and indices).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "Integrator.h"
#include "Neighbours.h"
#include "Paths.h"
#include "kernel_hash.h"

namespace py = pybind11;
using namespace floedem;

namespace {

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

template <class T>
std::vector<T> column(const py::dict& d, const char* key, std::size_t rows, std::size_t cols,
                      std::size_t col) {
    Array<T> a = d[key].cast<Array<T>>();
    const bool ok = (cols == 1) ? (a.ndim() == 1 && static_cast<std::size_t>(a.shape(0)) == rows)
                                : (a.ndim() == 2 && static_cast<std::size_t>(a.shape(0)) == rows &&
                                   static_cast<std::size_t>(a.shape(1)) == cols);
    if (!ok) throw std::invalid_argument(std::string("array '") + key + "' has the wrong shape");
    std::vector<T> out(rows);
    const T* p = a.data();
    for (std::size_t i = 0; i < rows; ++i) out[i] = p[i * cols + col];
    return out;
}

template <class T>
py::array_t<T> stack(const std::vector<T>& a, const std::vector<T>& b) {
    py::array_t<T> out({a.size(), std::size_t(2)});
    auto m = out.template mutable_unchecked<2>();
    for (std::size_t i = 0; i < a.size(); ++i) {
        m(i, 0) = a[i];
        m(i, 1) = b[i];
    }
    return out;
}

template <class T>
py::array_t<T> vec(const std::vector<T>& a) {
    return py::array_t<T>(a.size(), a.data());
}

State state_from_dict(const py::dict& d) {
    State s;
    const std::size_t n = d["radius"].cast<Array<double>>().size();
    s.x = column<double>(d, "x", n, 2, 0);
    s.y = column<double>(d, "x", n, 2, 1);
    s.vx = column<double>(d, "v", n, 2, 0);
    s.vy = column<double>(d, "v", n, 2, 1);
    s.omega = column<double>(d, "omega", n, 1, 0);
    s.radius = column<double>(d, "radius", n, 1, 0);
    s.mass = column<double>(d, "mass", n, 1, 0);
    s.inertia = column<double>(d, "inertia", n, 1, 0);
    auto cell = column<double>(d, "cell", 2, 1, 0);
    s.lx = cell[0];
    s.ly = cell[1];
    s.time = d["time"].cast<double>();
    s.pressure_prev = d["pressure_prev"].cast<double>();
    if (d.contains("pairs") && !d["pairs"].is_none()) {
        const std::size_t np = d["pairs"].cast<Array<std::int32_t>>().shape(0);
        s.pair_i = column<std::int32_t>(d, "pairs", np, 2, 0);
        s.pair_j = column<std::int32_t>(d, "pairs", np, 2, 1);
        s.shift_x = column<std::int32_t>(d, "shifts", np, 2, 0);
        s.shift_y = column<std::int32_t>(d, "shifts", np, 2, 1);
        s.ft = column<double>(d, "ft", np, 1, 0);
        s.fstate = column<std::int8_t>(d, "fstate", np, 1, 0);
        // the implicit scheme's warm start; a state without it starts from zero forces
        s.fn = (d.contains("fn") && !d["fn"].is_none()) ? column<double>(d, "fn", np, 1, 0)
                                                         : std::vector<double>(np, 0.0);
        s.disp_x = column<double>(d, "disp", n, 2, 0);
        s.disp_y = column<double>(d, "disp", n, 2, 1);
        auto g = column<double>(d, "growth", 2, 1, 0);
        s.growth_x = g[0];
        s.growth_y = g[1];
        for (std::size_t k = 0; k < np; ++k) {
            if (s.pair_i[k] < 0 || s.pair_j[k] <= s.pair_i[k] ||
                static_cast<std::size_t>(s.pair_j[k]) >= n)
                throw std::invalid_argument("pair list: indices must satisfy 0 <= i < j < N");
            if (k > 0 && (s.pair_i[k] < s.pair_i[k - 1] ||
                          (s.pair_i[k] == s.pair_i[k - 1] && s.pair_j[k] <= s.pair_j[k - 1])))
                throw std::invalid_argument("pair list: pairs must be sorted and unique");
        }
        s.has_list = true;
    }
    return s;
}

py::dict state_to_dict(const State& s) {
    py::dict d;
    d["x"] = stack(s.x, s.y);
    d["v"] = stack(s.vx, s.vy);
    d["omega"] = vec(s.omega);
    d["radius"] = vec(s.radius);
    d["mass"] = vec(s.mass);
    d["inertia"] = vec(s.inertia);
    d["cell"] = vec(std::vector<double>{s.lx, s.ly});
    d["time"] = s.time;
    d["pressure_prev"] = s.pressure_prev;
    d["pairs"] = stack(s.pair_i, s.pair_j);
    d["shifts"] = stack(s.shift_x, s.shift_y);
    d["ft"] = vec(s.ft);
    d["fstate"] = vec(s.fstate);
    d["fn"] = vec(s.fn);
    d["disp"] = stack(s.disp_x, s.disp_y);
    d["growth"] = vec(std::vector<double>{s.growth_x, s.growth_y});
    return d;
}

py::array_t<double> tensors(const std::vector<double>& flat) {
    py::array_t<double> out({flat.size() / 4, std::size_t(2), std::size_t(2)});
    std::copy(flat.begin(), flat.end(), out.mutable_data());
    return out;
}

py::dict result_to_dict(const PhaseResult& r) {
    static const char* names[] = {"completed", "stopped", "unstable", "interrupted",
                                  "solver_failed"};
    py::dict d;
    d["status"] = names[static_cast<int>(r.status)];
    d["steps"] = r.steps;
    d["refreshes"] = r.refreshes;
    d["bad_step"] = r.bad_step;
    d["bad_time"] = r.bad_time;
    d["bad_disk"] = r.bad_disk;
    d["what"] = r.what;
    d["solver_steps"] = r.solver_steps;
    d["solver_sweeps"] = r.solver_sweeps;
    d["solver_sweeps_max"] = r.solver_sweeps_max;
    d["solver_residual_max"] = r.solver_residual_max;
    d["solver_residual_last"] = r.solver_residual_last;
    const Intervals& iv = r.intervals;
    py::dict v;
    v["time"] = vec(iv.time);
    v["stress"] = tensors(iv.stress);
    v["stress_normal"] = tensors(iv.stress_normal);
    v["stress_tangential"] = tensors(iv.stress_tangential);
    v["contacts"] = vec(iv.contacts);
    v["coordination"] = vec(iv.coordination);
    v["failing_fraction"] = vec(iv.failing_fraction);
    v["chatter"] = vec(iv.chatter);
    v["chatter_fraction"] = vec(iv.chatter_fraction);
    v["kinetic_energy"] = vec(iv.kinetic_energy);
    v["kinetic_energy_end"] = vec(iv.kinetic_energy_end);
    v["speed_max_end"] = vec(iv.speed_max_end);
    v["cell"] = stack(iv.lx, iv.ly);
    v["area_fraction"] = vec(iv.area_fraction);
    v["overlaps"] = vec(iv.overlaps);
    v["unloaded_overlaps"] = vec(iv.unloaded_overlaps);
    v["overlap_mean"] = vec(iv.overlap_mean);
    v["open_area"] = vec(iv.open_area);
    v["open_area_fraction"] = vec(iv.open_area_fraction);
    if (r.solver_steps > 0 || !iv.solver_sweeps.empty()) {  // the implicit scheme
        v["solver_sweeps"] = vec(iv.solver_sweeps);
        v["solver_sweeps_max"] = vec(iv.solver_sweeps_max);
        v["solver_residual"] = vec(iv.solver_residual);
        v["slip_reversal"] = vec(iv.slip_reversal);
        v["slip_reversal_fraction"] = vec(iv.slip_reversal_fraction);
    }
    if (!iv.energy.empty()) {  // the elastic law's energy balance
        const auto col = [&iv](double EnergyInterval::*m) {
            std::vector<double> out;
            for (const EnergyInterval& e : iv.energy) out.push_back(e.*m);
            return vec(out);
        };
        v["work_strain"] = col(&EnergyInterval::work);
        v["dissipated_normal"] = col(&EnergyInterval::dissipated_normal);
        v["dissipated_slip"] = col(&EnergyInterval::dissipated_slip);
        v["dissipated_drag"] = col(&EnergyInterval::dissipated_drag);
        v["elastic_energy_end"] = col(&EnergyInterval::stored);
        v["energy_residual_end"] = col(&EnergyInterval::residual);
        v["energy_residual_max"] = col(&EnergyInterval::residual_max);
    }
    d["intervals"] = v;
    py::list snaps;
    for (const Snapshot& s : r.snapshots) {
        const std::size_t m = s.contacts.size();
        py::array_t<std::int32_t> pairs({m, std::size_t(2)});
        py::array_t<double> point({m, std::size_t(2)}), normal({m, std::size_t(2)});
        py::array_t<double> fn(m), ft(m);
        auto pr = pairs.mutable_unchecked<2>();
        auto pt = point.mutable_unchecked<2>();
        auto nr = normal.mutable_unchecked<2>();
        auto fnr = fn.mutable_unchecked<1>();
        auto ftr = ft.mutable_unchecked<1>();
        for (std::size_t k = 0; k < m; ++k) {
            const ContactRecord& c = s.contacts[k];
            pr(k, 0) = c.i; pr(k, 1) = c.j;
            pt(k, 0) = c.px; pt(k, 1) = c.py;
            nr(k, 0) = c.nx; nr(k, 1) = c.ny;
            fnr(k) = c.fn; ftr(k) = c.ft;
        }
        py::dict sd;
        sd["step"] = s.step;
        sd["time"] = s.time;
        sd["cell"] = vec(std::vector<double>{s.lx, s.ly});
        sd["x"] = stack(s.x, s.y);
        sd["pairs"] = pairs;
        sd["point"] = point;
        sd["normal"] = normal;
        sd["fn"] = fn;
        sd["ft"] = ft;
        snaps.append(sd);
    }
    d["snapshots"] = snaps;
    return d;
}

py::tuple run_phase_py(const py::dict& state, Params p, py::object progress) {
    State s = state_from_dict(state);
    std::optional<py::error_already_set> error;
    Hooks hooks;
    hooks.keep_going = [&error]() {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
            error.emplace();
            return false;
        }
        return true;
    };
    if (!progress.is_none()) {
        hooks.on_interval = [&](const Intervals& iv, std::int64_t step) {
            py::gil_scoped_acquire gil;
            const std::size_t k = iv.size() - 1;
            try {
                py::dict info;
                info["interval"] = k;
                info["step"] = step;
                info["time"] = iv.time[k];
                info["pressure"] = 0.5 * (iv.stress[4 * k] + iv.stress[4 * k + 3]);
                info["coordination"] = iv.coordination[k];
                info["area_fraction"] = iv.area_fraction[k];
                info["kinetic_energy"] = iv.kinetic_energy_end[k];
                progress(info);
            } catch (py::error_already_set& e) {
                error.emplace(std::move(e));
                return false;
            }
            return true;
        };
    }
    PhaseResult r;
    {
        py::gil_scoped_release nogil;
        r = run_phase(s, p, hooks);
    }
    if (error) throw *error;
    return py::make_tuple(state_to_dict(s), result_to_dict(r));
}

// A two-valued enum field of a struct as the string Python spells it (a Literal of
// floedem.core), anything else refused naming the field.
template <class S, class E>
void string_enum(py::class_<S>& c, const char* name, E S::*field, const char* what,
                 std::pair<E, const char*> a, std::pair<E, const char*> b) {
    c.def_property(
        name, [=](const S& s) { return std::string(s.*field == a.first ? a.second : b.second); },
        [=](S& s, const std::string& v) {
            if (v == a.second) s.*field = a.first;
            else if (v == b.second) s.*field = b.first;
            else throw std::invalid_argument(std::string(what) + " must be '" + a.second +
                                             "' or '" + b.second + "', got '" + v + "'");
        });
}

// Params.h as Python classes, one attribute per field (floedem.kernel.KERNEL_FIELDS names
// which Phase field sets each; tests/test_kernel_validation.py checks that every one is there).
void bind_params(py::module_& m) {
    py::enum_<ForceLaw>(m, "ForceLaw")
        .value("viscous_plastic", ForceLaw::ViscousPlastic)
        .value("elastic", ForceLaw::Elastic);
    py::enum_<Scheme>(m, "Scheme")
        .value("explicit", Scheme::Explicit)
        .value("implicit", Scheme::Implicit);
    py::class_<SolverSettings> solver(m, "SolverSettings");
    solver.def(py::init<>())
        .def_readwrite("tolerance", &SolverSettings::tolerance)
        .def_readwrite("max_sweeps", &SolverSettings::max_sweeps)
        .def_readwrite("relaxation", &SolverSettings::relaxation)
        .def_readwrite("tangential_relaxation", &SolverSettings::tangential_relaxation)
        .def_readwrite("tangential_theta", &SolverSettings::tangential_theta)
        .def_readwrite("fail_factor", &SolverSettings::fail_factor);
    // a string, as floedem.core.SolverSettings spells it
    string_enum(solver, "tangential", &SolverSettings::tangential, "solver.tangential",
                {Tangential::Lagged, "lagged"}, {Tangential::Implicit, "implicit"});
    py::class_<ModelReading> model(m, "ModelReading");
    model.def(py::init<>())
        .def_readwrite("rotation", &ModelReading::rotation)
        .def_readwrite("tangential_space", &ModelReading::tangential_space);
    // a string, as floedem.core.Model spells it
    string_enum(model, "coulomb_cap", &ModelReading::coulomb_cap, "model.coulomb_cap",
                {CoulombCap::Current, "current"}, {CoulombCap::Previous, "previous"});
    py::class_<StopCriteria>(m, "StopCriteria")
        .def(py::init<>())
        .def_readwrite("enabled", &StopCriteria::enabled)
        .def_readwrite("pressure_min", &StopCriteria::pressure_min)
        .def_readwrite("pressure_max", &StopCriteria::pressure_max)
        .def_readwrite("coordination_min", &StopCriteria::coordination_min)
        .def_readwrite("kinetic_energy_max", &StopCriteria::kinetic_energy_max)
        .def_readwrite("speed_max", &StopCriteria::speed_max);
    py::class_<Params>(m, "Params")
        .def(py::init<>())
        .def_readwrite("law", &Params::law)
        .def_readwrite("ex", &Params::ex)
        .def_readwrite("ey", &Params::ey)
        .def_readwrite("kv", &Params::kv)
        .def_readwrite("ks", &Params::ks)
        .def_readwrite("pstar", &Params::pstar)
        .def_readwrite("mu", &Params::mu)
        .def_readwrite("kn", &Params::kn)
        .def_readwrite("cn", &Params::cn)
        .def_readwrite("drag", &Params::drag)
        .def_readwrite("dt", &Params::dt)
        .def_readwrite("n_intervals", &Params::n_intervals)
        .def_readwrite("interval_steps", &Params::interval_steps)
        .def_readwrite("margin", &Params::margin)
        .def_readwrite("max_move_fraction", &Params::max_move_fraction)
        .def_readwrite("energy_tolerance", &Params::energy_tolerance)
        .def_readwrite("servo_pressure", &Params::servo_pressure)
        .def_readwrite("stop", &Params::stop)
        .def_readwrite("scheme", &Params::scheme)
        .def_readwrite("solver", &Params::solver)
        .def_readwrite("model", &Params::model)
        .def_readwrite("snapshot_steps", &Params::snapshot_steps)
        .def_readwrite("threads", &Params::threads);
}

}  // namespace

PYBIND11_MODULE(_kernel, m) {
    m.doc() = "floedem C++ kernel: one phase of a granular viscous-plastic disk simulation";
    m.attr("KERNEL_HASH") = FLOEDEM_KERNEL_HASH;
    m.attr("BUILD_FLAGS") = FLOEDEM_BUILD_FLAGS;
    bind_params(m);
    m.def("run_phase", &run_phase_py, py::arg("state"), py::arg("params"),
          py::arg("progress") = py::none(),
          "Run one phase (validated inputs: a Params) and return (state, result) as dicts of "
          "arrays.");
    m.def(
        "simd_path", []() { return std::string(path_name(selected_path())); },
        "The instruction-set path a phase runs on now: FLOEDEM_SIMD (auto, scalar, avx2, "
        "avx512) or the widest the CPU has. Every path gives bitwise the same results.");
    m.def(
        "simd_paths",
        []() {
            std::vector<std::string> names;
            for (Path p : {Path::Scalar, Path::Avx2, Path::Avx512})
                if (path_available(p)) names.emplace_back(path_name(p));
            return names;
        },
        "The instruction-set paths this CPU can run.");
    m.def("oscillator_dt", &oscillator_dt, py::arg("k"), py::arg("c"), py::arg("m"),
          "eq. (10): stable step of the explicit damped oscillator.");
    m.def(
        "refresh_neighbours",
        [](const py::dict& state, double margin) {
            State s = state_from_dict(state);
            NeighbourList list;
            list.refresh(s, margin);
            return state_to_dict(s);
        },
        py::arg("state"), py::arg("margin"),
        "Wrap positions and rebuild the near-neighbour list (for tests and inspection).");
}
