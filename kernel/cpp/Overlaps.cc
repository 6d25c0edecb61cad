#include "Overlaps.h"

#include <algorithm>
#include <cmath>

#include "Contacts.h"

namespace floedem {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Area of the segment cut from a disk of radius a by a chord at half-angle alpha seen from
// its centre, a^2 (alpha - sin alpha cos alpha), from s = sin(alpha / 2): with
// sin alpha = 2 s sqrt(1 - s^2) and cos alpha = 1 - 2 s^2 it needs one inverse sine only.
double segment(double a, double s) {
    const double sin_alpha = 2.0 * s * std::sqrt(1.0 - s * s);
    return a * a * (2.0 * std::asin(s) - sin_alpha * (1.0 - 2.0 * s * s));
}
}  // namespace

double lens_area(double a, double b, double d) {
    const double h = (a + b) - d;  // the overlap
    if (h <= 0.0) return 0.0;
    if (d <= std::abs(a - b)) {
        const double r = std::min(a, b);
        return kPi * r * r;
    }
    // sin^2(alpha_a / 2) = (1 - cos alpha_a) / 2 = h (b - a + d) / (4 a d), with the overlap h
    // factored out so that shallow overlaps lose no digits
    const double sa = std::min(1.0, std::sqrt(h * ((b - a) + d) / (4.0 * a * d)));
    const double sb = std::min(1.0, std::sqrt(h * ((a - b) + d) / (4.0 * b * d)));
    return segment(a, sa) + segment(b, sb);
}

OverlapCensus overlap_census(const State& s, const Params& p, double ex, double ey) {
    OverlapCensus c;
    const std::size_t np = s.n_pairs();
    for (std::size_t k = 0; k < np; ++k) {
        const std::int32_t i = s.pair_i[k], j = s.pair_j[k];
        // the geometry of the pair loop (ContactGeometry.h, eq. 3), so that the force is the
        // one the next step computes
        const ScalarPlane b = branch<ScalarLane>(s.x[i], s.y[i], s.x[j], s.y[j], s.shift_x[k],
                                                 s.shift_y[k], s.lx, s.ly);
        const ScalarReach g = reach<ScalarLane>(b, s.radius[i], s.radius[j]);
        if (g.d2 >= g.reach * g.reach) continue;
        // coincident centres (d2 = 0) give no normal (NaN), unused: the next step fails anyway
        const ScalarNormal n = normal<ScalarLane>(b, g.d2);
        ++c.overlaps;
        c.overlap_sum += g.reach - n.d;
        c.lens_sum += lens_area(s.radius[i], s.radius[j], n.d);
        if (g.d2 == 0.0) continue;
        const ScalarPlane u =
            relative_velocity<ScalarLane>(s.vx[i], s.vy[i], s.vx[j], s.vy[j], ex, ey, b);
        const double un = along_normal(n, u);  // separating speed (> 0 opens)
        const double fn = (p.law == ForceLaw::ViscousPlastic)
                              ? -p.kv * un
                              : p.kn * (g.reach - n.d) - p.cn * un;
        c.unloaded += (fn <= 0.0);
    }
    return c;
}

}  // namespace floedem
