// The simulation state: plain arrays, structure of arrays, everything needed to continue a run
// bitwise (including the contact history and the neighbour-list bookkeeping).
#pragma once

#include <cstdint>
#include <vector>

namespace floedem {

struct State {
    // disks
    std::vector<double> x, y;      // positions (m); may lie outside the cell until the next refresh
    std::vector<double> vx, vy;    // peculiar velocities at the half step (m/s)
    std::vector<double> omega;     // angular velocity at the half step (rad/s)
    std::vector<double> radius, mass, inertia;
    double lx = 0.0, ly = 0.0;     // cell side lengths (m)
    double time = 0.0;             // s
    double pressure_prev = 0.0;    // last step's mean pressure (servo input), N/m

    // near-neighbour list: pairs i < j, sorted by (i, j); image shift so that
    // the separation is x[j] - x[i] + shift_x * lx
    std::vector<std::int32_t> pair_i, pair_j, shift_x, shift_y;
    std::vector<double> ft;              // tangential force history (on j along t), N
    std::vector<std::int8_t> fstate;     // 0: no normal force, 1: creeping, 2: failing
    std::vector<double> fn;              // normal force of the last implicit step (N): the
                                         // solver's warm start; explicit phases carry it
    // peculiar displacement since the last refresh, and the growth of space since then
    std::vector<double> disp_x, disp_y;
    double growth_x = 1.0, growth_y = 1.0;
    bool has_list = false;

    std::size_t n() const { return x.size(); }
    std::size_t n_pairs() const { return pair_i.size(); }
};

}  // namespace floedem
