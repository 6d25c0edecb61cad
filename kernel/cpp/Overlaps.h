// The overlapping pairs of a state and the void area they leave: a census of the contact
// network taken once per averaging interval, on the state at the interval's end, by one scalar
// pass over the pair list in list order (so it is bitwise the same on every instruction-set
// path, and the per-step pair loop of Contacts.h stays untouched).
#pragma once

#include <cstdint>

#include "Params.h"
#include "State.h"

namespace floedem {

struct OverlapCensus {
    std::int64_t overlaps = 0;  // listed pairs closer than r_i + r_j (minimum image)
    std::int64_t unloaded = 0;  // of those, the ones to which the law gives no normal force
    double overlap_sum = 0.0;   // sum of r_i + r_j - distance over the overlapping pairs (m)
    double lens_sum = 0.0;      // sum of the lens areas where they overlap (m2)
};

// Area (m2) where two disks of radii a and b with centres d apart overlap: two circular
// segments, 0 for d >= a + b, the smaller disk for d <= |a - b|.
double lens_area(double a, double b, double d);

// The census of s under the phase's law, with (ex, ey) the strain rate of space that the next
// step's forces would use. "Unloaded": the law's normal force (eq. 4 for viscous-plastic; kn *
// overlap - cn * closing speed for elastic) is zero or negative before the no-tension cut at
// the end state, i.e. the force the next step would apply. Needs a list that holds every
// overlapping pair (see NeighbourList::needs_refresh).
OverlapCensus overlap_census(const State& s, const Params& p, double ex, double ey);

}  // namespace floedem
