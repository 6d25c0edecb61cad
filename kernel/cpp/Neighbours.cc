#include "Neighbours.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace floedem {

double max_radius(const State& s) {
    double r = 0.0;
    for (double ri : s.radius) r = std::max(r, ri);
    return r;
}

static inline double wrap(double x, double l) {
    double w = x - l * std::floor(x / l);
    return (w >= l) ? 0.0 : w;  // floor can round x / l up to the next integer
}

bool NeighbourList::needs_refresh(const State& s, double max_disp2, double margin, double r_max) {
    // An unlisted pair had |s0| > R + margin, R = r_i + r_j <= 2 r_max. After the refresh its
    // separation is G s0 + (d_j - d_i), with G the growth of space (diagonal): its length is at
    // least g (R + margin) - 2 d_max, g = min(G, 1). Contact needs this below R.
    double g = std::min({s.growth_x, s.growth_y, 1.0});
    double slack = g * margin - (1.0 - g) * 2.0 * r_max;
    double d = std::sqrt(max_disp2);
    return 2.0 * d >= slack;
}

void NeighbourList::add_if_near(const State& s, std::int32_t i, std::int32_t j, double margin) {
    if (i > j) std::swap(i, j);
    double dx = s.x[j] - s.x[i];
    double dy = s.y[j] - s.y[i];
    std::int32_t sx = 0, sy = 0;
    if (dx > 0.5 * s.lx) sx = -1; else if (dx < -0.5 * s.lx) sx = 1;
    if (dy > 0.5 * s.ly) sy = -1; else if (dy < -0.5 * s.ly) sy = 1;
    dx += sx * s.lx;
    dy += sy * s.ly;
    const double lim = s.radius[i] + s.radius[j] + margin;
    if (dx * dx + dy * dy < lim * lim) {
        keys_.push_back((static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(j));
        new_sx_.push_back(sx);
        new_sy_.push_back(sy);
    }
}

void NeighbourList::build_all_pairs(const State& s, double margin) {
    const auto n = static_cast<std::int32_t>(s.n());
    for (std::int32_t i = 0; i < n; ++i)
        for (std::int32_t j = i + 1; j < n; ++j) add_if_near(s, i, j, margin);
}

void NeighbourList::build_grid(const State& s, double margin) {
    const double range = interaction_range(max_radius(s), margin);
    const int nbx = static_cast<int>(std::floor(s.lx / range));
    const int nby = static_cast<int>(std::floor(s.ly / range));
    const std::size_t nb = static_cast<std::size_t>(nbx) * nby;
    const auto n = static_cast<std::int32_t>(s.n());
    std::vector<std::int32_t> bin(n);
    cell_start_.assign(nb + 1, 0);
    for (std::int32_t i = 0; i < n; ++i) {
        int bx = std::min(nbx - 1, static_cast<int>(s.x[i] / s.lx * nbx));
        int by = std::min(nby - 1, static_cast<int>(s.y[i] / s.ly * nby));
        bin[i] = by * nbx + bx;
        ++cell_start_[bin[i] + 1];
    }
    std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
    cell_disks_.resize(n);
    std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::int32_t i = 0; i < n; ++i) cell_disks_[fill[bin[i]]++] = i;

    // half stencil: each pair of bins is visited once
    static const int stencil[5][2] = {{0, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (int by = 0; by < nby; ++by) {
        for (int bx = 0; bx < nbx; ++bx) {
            const int b = by * nbx + bx;
            for (const auto& o : stencil) {
                const int cx = (bx + o[0] + nbx) % nbx;
                const int cy = (by + o[1] + nby) % nby;
                const int c = cy * nbx + cx;
                for (int a = cell_start_[b]; a < cell_start_[b + 1]; ++a) {
                    const int first = (c == b) ? a + 1 : cell_start_[c];
                    for (int k = first; k < cell_start_[c + 1]; ++k)
                        add_if_near(s, cell_disks_[a], cell_disks_[k], margin);
                }
            }
        }
    }
}

bool NeighbourList::covers(const State& s, double margin) {
    if (!(s.growth_x > 0.0) || !(s.growth_y > 0.0)) return false;
    State r;  // the disks and the cell as they were at the last refresh
    r.lx = s.lx / s.growth_x;
    r.ly = s.ly / s.growth_y;
    r.radius = s.radius;
    const double range = interaction_range(max_radius(s), margin);
    if (!(r.lx >= 2.0 * range) || !(r.ly >= 2.0 * range)) return false;
    const std::size_t n = s.n();
    r.x.resize(n);
    r.y.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        r.x[i] = wrap((s.x[i] - s.disp_x[i]) / s.growth_x, r.lx);
        r.y[i] = wrap((s.y[i] - s.disp_y[i]) / s.growth_y, r.ly);
    }
    keys_.clear();
    new_sx_.clear();
    new_sy_.clear();
    if (std::floor(r.lx / range) >= 3 && std::floor(r.ly / range) >= 3)
        build_grid(r, margin);
    else
        build_all_pairs(r, margin);
    std::sort(keys_.begin(), keys_.end());
    std::size_t k = 0;
    const std::size_t np = s.n_pairs();
    for (const std::uint64_t key : keys_) {
        auto listed = [&s](std::size_t m) {
            return (static_cast<std::uint64_t>(s.pair_i[m]) << 32) |
                   static_cast<std::uint32_t>(s.pair_j[m]);
        };
        while (k < np && listed(k) < key) ++k;
        if (k == np || listed(k) != key) return false;
    }
    return true;
}

void NeighbourList::refresh(State& s, double margin) {
    const std::size_t n = s.n();
    for (std::size_t i = 0; i < n; ++i) {
        s.x[i] = wrap(s.x[i], s.lx);
        s.y[i] = wrap(s.y[i], s.ly);
    }
    keys_.clear();
    new_sx_.clear();
    new_sy_.clear();
    const double range = interaction_range(max_radius(s), margin);
    // The grid needs three bins per side so that the stencil never meets a bin twice.
    if (std::floor(s.lx / range) >= 3 && std::floor(s.ly / range) >= 3)
        build_grid(s, margin);
    else
        build_all_pairs(s, margin);

    const std::size_t np = keys_.size();
    order_.resize(np);
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(),
              [this](std::uint64_t a, std::uint64_t b) { return keys_[a] < keys_[b]; });

    std::vector<std::int32_t> pi(np), pj(np), sx(np), sy(np);
    std::vector<double> ft(np, 0.0), fn(np, 0.0);
    std::vector<std::int8_t> fs(np, 0);
    const bool has_fn = s.fn.size() == s.n_pairs();
    std::size_t old = 0;
    const std::size_t n_old = s.n_pairs();
    for (std::size_t k = 0; k < np; ++k) {
        const std::uint64_t key = keys_[order_[k]];
        pi[k] = static_cast<std::int32_t>(key >> 32);
        pj[k] = static_cast<std::int32_t>(key & 0xffffffffu);
        sx[k] = new_sx_[order_[k]];
        sy[k] = new_sy_[order_[k]];
        // both lists are sorted: merge to carry the contact history over
        while (old < n_old) {
            const std::uint64_t ok = (static_cast<std::uint64_t>(s.pair_i[old]) << 32) |
                                     static_cast<std::uint32_t>(s.pair_j[old]);
            if (ok < key) { ++old; continue; }
            if (ok == key) {
                ft[k] = s.ft[old];
                fs[k] = s.fstate[old];
                if (has_fn) fn[k] = s.fn[old];
                ++old;
            }
            break;
        }
    }
    s.pair_i.swap(pi);
    s.pair_j.swap(pj);
    s.shift_x.swap(sx);
    s.shift_y.swap(sy);
    s.ft.swap(ft);
    s.fn.swap(fn);
    s.fstate.swap(fs);
    s.disp_x.assign(n, 0.0);
    s.disp_y.assign(n, 0.0);
    s.growth_x = 1.0;
    s.growth_y = 1.0;
    s.has_list = true;
    ++refreshes_;
}

}  // namespace floedem
