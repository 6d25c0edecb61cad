// Cell grid and near-neighbour (Verlet) list in the deforming periodic cell.
#pragma once

#include <cstdint>
#include <vector>

#include "State.h"

namespace floedem {

double max_radius(const State& s);

// Largest pair separation the list keeps: 2 r_max + margin. The minimum image needs both cell
// sides to be at least twice this.
inline double interaction_range(double r_max, double margin) { return 2.0 * r_max + margin; }

// Wraps positions into the cell, rebuilds the pair list (sorted by (i, j)) and carries the
// contact history of pairs that stay listed. Resets the displacement bookkeeping.
class NeighbourList {
public:
    void refresh(State& s, double margin);
    std::int64_t refreshes() const { return refreshes_; }

    // The displacements since the last refresh could have brought an unlisted pair into contact.
    static bool needs_refresh(const State& s, double max_disp2, double margin, double r_max);

    // A list handed in with a state may have been built with another margin. It can be kept
    // only if it holds every pair that was within r_i + r_j + margin at its last refresh (the
    // positions then follow from the bookkeeping: x = growth * x_refresh + disp).
    bool covers(const State& s, double margin);

private:
    void build_grid(const State& s, double margin);
    void build_all_pairs(const State& s, double margin);
    void add_if_near(const State& s, std::int32_t i, std::int32_t j, double margin);

    std::int64_t refreshes_ = 0;
    // scratch, reused between refreshes
    std::vector<std::int32_t> cell_start_, cell_disks_;
    std::vector<std::uint64_t> keys_;
    std::vector<std::int32_t> new_sx_, new_sy_;
    std::vector<std::uint64_t> order_;
};

}  // namespace floedem
