// The SIMD paths' arithmetic, written once for any vector width: the pair loop of Contacts.h
// (eq. 3-8; its contact geometry is the scalar paths' own, ContactGeometry.h, over T) and the
// disk update of Integrator.cc (eq. 1-2), T::W pairs (disks) a vector, with the same IEEE
// operations in the same order on every lane as the scalar reference (no fused
// multiply-add: the build has -ffp-contract=off), so the same bits. A block of eight pairs
// (disks) is 8 / T::W vectors, each with partial sums of its own, so that every sum keeps the
// k mod 8 order of Paths.h.
//
// T is a vector-traits type (SimdAvx2Traits in Simd_avx2.cc, SimdAvx512Traits in
// Simd_avx512.cc). T::V is a GCC/Clang vector type of T::W doubles, so + - * / and unary minus
// are the plain IEEE lane operations, and whole-vector loads and stores plain memory accesses
// (as the intrinsics themselves are defined); T gives what differs with the instruction set:
// broadcast, sqrt, min, max and abs, gathers by T::I (T::W int32), compares to masks (T::M),
// selects under a mask, the contact states and counts, the transposes between per-pair rows
// and lanes, and the largest lane.
//
// Included only by the SIMD translation units, and everything here is in an unnamed
// namespace: each unit gets its own copy, compiled with its own target flags (-mavx2,
// -mavx512f). Code with external linkage (a template, an inline function) would be emitted
// by both units as one weak symbol, of which the linker keeps one for every caller, maybe the
// AVX-512 one for the AVX2 path. For the same reason nothing here calls the standard library.
#pragma once

#if !defined(__AVX2__)
#error "SimdKernels.h is for the SIMD translation units only (-mavx2 or wider: kernel/CMakeLists.txt)"
#endif

// GCC 12's gather intrinsics start from an uninitialised register on purpose (to the end of
// the translation unit, which instantiates the templates below)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <cstdint>
#include <immintrin.h>

#include "ContactGeometry.h"
#include "Paths.h"

#define FLOEDEM_SIMD_INLINE __attribute__((always_inline)) inline

namespace floedem {
namespace {

// The pairs run in chunks of kChunk, each in three passes over buffers that stay in L1: the
// gathers and the geometry, the force law, and the sums on the disks. Each pass has short
// dependency chains, so that the out-of-order core overlaps many vectors of pairs (one pass
// doing everything is bound by the latency of gather -> sqrt -> divide -> force law).
constexpr std::int64_t kChunk = 64;  // pairs, a multiple of 8

struct PairChunk {
    // pass 1 -> 2: separation, radii, relative velocity (translation and space), spins
    alignas(64) double dx[kChunk], dy[kChunk], ri[kChunk], rj[kChunk];
    alignas(64) double ux[kChunk], uy[kChunk], wri[kChunk], wrj[kChunk];
    // pass 1 -> 3: the byte offsets of the two disks in f4
    alignas(64) std::int64_t oi[kChunk], oj[kChunk];
    // pass 2 -> 3: per pair, what it adds to f4 of j and of i, (fx, fy, -r_j f, 0) and
    // (-fx, -fy, -r_i f, 0), pair q's at T::row(q); x - F is x + (-F), bit for bit
    alignas(64) double rowj[4 * kChunk], rowi[4 * kChunk];
};

// The parameters of the pair loop, in every lane.
template <class T>
struct PairConsts {
    typename T::V lx, ly, ex, ey, mkv, pstar, kn, cn, mu, ks_dt;
};

// eq. (8) partial sums of one vector's lanes.
template <class T>
struct StressAcc {
    typename T::V sn_xx, sn_xy, sn_yy, st_xx, st_xy, st_yx, st_yy;
};

// the elastic law's energy sums (EnergySums, Paths.h) of one vector's lanes
template <class T>
struct EnergyAcc {
    typename T::V spring, dashpot, virial_x, virial_y, tangent2, slip;
};

// Where a pair's force and sums' terms go (PairArgs::deferred, terms): into f4 and the partial
// sums (one thread, and thread 0 of several), into f4 or deferred, and into terms (the other
// threads' ranges).
enum PairOut : int { kScatter = 0, kDeferTerms = 1 };

// vectors a block of eight pairs (disks), the unit of the partial sums (Paths.h)
template <class T>
constexpr int kVectors = 8 / T::W;

constexpr std::int64_t whole_blocks(std::int64_t n) { return n & ~std::int64_t(7); }

struct Counts {
    std::int64_t contacts = 0, failing = 0, chatter = 0;
};

// Whole vectors to and from memory, the same for every width.
template <class T>
FLOEDEM_SIMD_INLINE typename T::V load(const double* p) {  // p on a vector's boundary
    return *reinterpret_cast<const typename T::V*>(p);
}
template <class T>
FLOEDEM_SIMD_INLINE void store(double* p, typename T::V v) {  // p on a vector's boundary
    *reinterpret_cast<typename T::V*>(p) = v;
}
// at any address, as the intrinsics' own unaligned types (__m256d_u, ...)
template <class T>
struct __attribute__((packed, may_alias)) UnalignedV {
    typename T::V x;
};
template <class T>
struct __attribute__((packed, may_alias)) UnalignedI {
    typename T::I x;
};
template <class T>
FLOEDEM_SIMD_INLINE typename T::V loadu(const double* p) {
    return reinterpret_cast<const UnalignedV<T>*>(p)->x;
}
template <class T>
FLOEDEM_SIMD_INLINE void storeu(double* p, typename T::V v) {
    reinterpret_cast<UnalignedV<T>*>(p)->x = v;
}
template <class T>
FLOEDEM_SIMD_INLINE typename T::I index(const std::int32_t* p) {  // T::W int32
    return reinterpret_cast<const UnalignedI<T>*>(p)->x;
}

// a sum's term of one vector of pairs: added to its lanes' partial sums, or stored
template <class T, int Out>
FLOEDEM_SIMD_INLINE void add_term(typename T::V& acc, const PairArgs& a, int c, std::int64_t k,
                                  typename T::V x) {
    if constexpr (Out == kDeferTerms) store<T>(a.terms + c * a.term_stride + k, x);
    else acc = acc + x;
}

// pass 1 for pairs k .. k + W - 1 (chunk slots q ..)
template <class T, bool Friction>
FLOEDEM_SIMD_INLINE void geometry(const PairArgs& a, const PairConsts<T>& p,
                                  std::int64_t k, std::int64_t q, PairChunk& c) {
    using V = typename T::V;
    const typename T::I vi = index<T>(a.pi + k), vj = index<T>(a.pj + k);
    const V xi = T::gather(a.x, vi), xj = T::gather(a.x, vj);
    const V yi = T::gather(a.y, vi), yj = T::gather(a.y, vj);
    const V sx = T::to_double(index<T>(a.shx + k)), sy = T::to_double(index<T>(a.shy + k));
    const Plane<T> b = branch<T>(xi, yi, xj, yj, sx, sy, p.lx, p.ly);
    store<T>(c.dx + q, b.x);
    store<T>(c.dy + q, b.y);
    const V ri = T::gather(a.r, vi), rj = T::gather(a.r, vj);
    store<T>(c.ri + q, ri);
    store<T>(c.rj + q, rj);
    // eq. (3): relative velocity of j with respect to i, with the deformation of space
    const V vxi = T::gather(a.vx, vi), vxj = T::gather(a.vx, vj);
    const V vyi = T::gather(a.vy, vi), vyj = T::gather(a.vy, vj);
    const Plane<T> u = relative_velocity<T>(vxi, vyi, vxj, vyj, p.ex, p.ey, b);
    store<T>(c.ux + q, u.x);
    store<T>(c.uy + q, u.y);
    if constexpr (Friction) {
        const V wi = T::gather(a.w, vi), wj = T::gather(a.w, vj);
        store<T>(c.wri + q, wi * ri);
        store<T>(c.wrj + q, wj * rj);
    }
    T::store_offsets(c.oi + q, vi);
    T::store_offsets(c.oj + q, vj);
}

// pass 2 for pairs k .. k + W - 1 (chunk slots q ..), into the partial sums of their lanes.
// False on coincident centres.
template <class T, int Law, bool Friction, int Out>
FLOEDEM_SIMD_INLINE bool force_law(const PairArgs& a, const PairConsts<T>& p,
                                   std::int64_t k, std::int64_t q, PairChunk& c,
                                   StressAcc<T>& acc, EnergyAcc<T>& en, Counts& count) {
    using V = typename T::V;
    using M = typename T::M;
    const V zero = V{};
    const Plane<T> b{load<T>(c.dx + q), load<T>(c.dy + q)};
    const V ri = load<T>(c.ri + q), rj = load<T>(c.rj + q);
    const Reach<T> g = reach<T>(b, ri, rj);
    const M closed = T::not_ge(g.d2, g.reach * g.reach);  // as the scalar test (true for NaN)
    if (T::any(T::eq_within(closed, g.d2, zero))) return false;  // coincident centres
    const Normal<T> n = normal<T>(b, g.d2);
    const V nx = n.nx, ny = n.ny, tx = n.tx, ty = n.ty;
    const Plane<T> u{load<T>(c.ux + q), load<T>(c.uy + q)};
    const V un = along_normal(n, u);
    V fn, delta = zero, spring = zero;
    M z, cap{};  // cap: the plastic limit (eq. 5), viscous-plastic only
    if constexpr (Law == 0) {  // eq. (4), (5)
        fn = p.mkv * un;
        z = T::le(fn, zero);
        cap = T::ge_unless(z, fn, p.pstar);
        fn = T::select(z, fn, zero);
        fn = T::select(cap, fn, p.pstar);
    } else {
        delta = g.reach - n.d;
        spring = p.kn * delta;
        fn = spring - p.cn * un;
        z = T::le(fn, zero);
        fn = T::select(z, fn, zero);
    }
    fn = T::keep(closed, fn);  // open: no force
    T::template states<Law == 0>(a.fstate + k, closed, z, cap, count);

    V f = zero, f_trial = zero, ti = zero, tj = zero;
    if constexpr (Friction) {  // eq. (6), (7)
        const V ut = along_tangent(n, u, load<T>(c.wri + q), load<T>(c.wrj + q));
        f = loadu<T>(a.ft + k) - p.ks_dt * ut;
        f_trial = f;
        const V cap_f = p.mu * fn;
        f = T::min(cap_f, f);   // (cap < f) ? cap : f
        f = T::max(-cap_f, f);  // (-cap > f) ? -cap : f
        f = T::keep(closed, f);  // open: the history is dropped
        storeu<T>(a.ft + k, f);
        ti = -(ri * f);
        tj = -(rj * f);
    } else {
        T::store_zero_unless(a.ft + k, closed);
    }
    const V fx = fn * nx + f * tx;
    const V fy = fn * ny + f * ty;
    T::rows(c.rowj + 4 * q, fx, fy, tj);
    T::rows(c.rowi + 4 * q, -fx, -fy, ti);

    // eq. (8); an open pair adds zeros, which leaves the sums' bits unchanged
    const V rfn = g.reach * fn;
    const V rft = Friction ? g.reach * f : zero;
    if constexpr (Out == kDeferTerms) {  // the factors (Paths.h, TermRow)
        store<T>(a.terms + kReachFn * a.term_stride + k, rfn);
        store<T>(a.terms + kNx * a.term_stride + k, nx);
        store<T>(a.terms + kNy * a.term_stride + k, ny);
        if constexpr (Friction) store<T>(a.terms + kReachF * a.term_stride + k, rft);
    } else {
        acc.sn_xx = acc.sn_xx + (rfn * nx) * nx;
        acc.sn_xy = acc.sn_xy + (rfn * nx) * ny;
        acc.sn_yy = acc.sn_yy + (rfn * ny) * ny;
        if constexpr (Friction) {
            acc.st_xx = acc.st_xx + (rft * nx) * tx;
            acc.st_xy = acc.st_xy + (rft * nx) * ty;
            acc.st_yx = acc.st_yx + (rft * ny) * tx;
            acc.st_yy = acc.st_yy + (rft * ny) * ty;
        }
    }
    if constexpr (Law == 1) {  // the energy balance; an open pair adds zeros (as above)
        add_term<T, Out>(en.spring, a, kSpring, k, T::keep(closed, spring * delta));
        add_term<T, Out>(en.dashpot, a, kDashpot, k, T::keep(closed, (spring - fn) * un));
        add_term<T, Out>(en.virial_x, a, kVirialX, k, fx * b.x);
        add_term<T, Out>(en.virial_y, a, kVirialY, k, fy * b.y);
        if constexpr (Friction) {
            add_term<T, Out>(en.tangent2, a, kTangent2, k, f * f);
            add_term<T, Out>(en.slip, a, kSlip, k, T::keep(closed, f * (f_trial - f)));
        }
    }
    return true;
}

// pass 3 for one disk of a pair: its row (fx, fy, torque, 0) added to the disk's forces at
// byte offset `offset` in f4, or kept as deferred row `deferred` where the disk's first listed
// pair precedes the range (PairArgs::deferred)
template <int Out>
FLOEDEM_SIMD_INLINE void add_row(const PairArgs& a, char* f4, std::int64_t offset,
                                 const double* row, std::int64_t& deferred) {
    if constexpr (Out == kDeferTerms) {
        const std::int32_t d = static_cast<std::int32_t>(offset >> 5);
        if (a.first_pair[d] < a.range_begin) {
            _mm256_store_pd(a.deferred->rows + 4 * deferred, _mm256_load_pd(row));
            a.deferred->disks[deferred++] = d;
            return;
        }
    }
    double* out = reinterpret_cast<double*>(f4 + offset);
    _mm256_store_pd(out, _mm256_add_pd(_mm256_load_pd(out), _mm256_load_pd(row)));
}

// The leading multiple of 8 pairs (Paths.h); -1 on coincident centres.
template <class T, int Law, bool Friction, int Out>
std::int64_t pairs(const PairArgs& args, PairSums& s) {
    using V = typename T::V;
    constexpr int W = T::W;
    const PairArgs a = args;  // a local copy: the stores below cannot alias it
    const PairConsts<T> p{T::set1(a.lx),  T::set1(a.ly),    T::set1(a.ex), T::set1(a.ey),
                          T::set1(-a.kv), T::set1(a.pstar), T::set1(a.kn), T::set1(a.cn),
                          T::set1(a.mu),  T::set1(a.ks_dt)};
    StressAcc<T> acc[kVectors<T>];
    for (StressAcc<T>& t : acc) t = {V{}, V{}, V{}, V{}, V{}, V{}, V{}};
    EnergyAcc<T> en[kVectors<T>];
    for (EnergyAcc<T>& t : en) t = {V{}, V{}, V{}, V{}, V{}, V{}};
    Counts n;
    PairChunk c;
    std::int64_t deferred = Out == kDeferTerms ? a.deferred->n : 0;  // rows kept so far
    const std::int64_t nb = whole_blocks(a.n_pairs);
    for (std::int64_t k0 = 0; k0 < nb; k0 += kChunk) {
        const std::int64_t m = (k0 + kChunk < nb ? k0 + kChunk : nb) - k0;
        for (std::int64_t q = 0; q < m; q += W) geometry<T, Friction>(a, p, k0 + q, q, c);
        for (std::int64_t q = 0; q < m; q += 8) {
#pragma GCC unroll 8  // the partial sums stay in registers
            for (int h = 0; h < kVectors<T>; ++h)
                if (!force_law<T, Law, Friction, Out>(a, p, k0 + q + W * h, q + W * h, c,
                                                      acc[h], en[h], n))
                    return -1;
        }
        // pass 3: the forces in list order. An open pair adds zeros (a force sum is never -0,
        // so adding +-0 changes no bit).
        char* const f4 = reinterpret_cast<char*>(a.f4);
        for (std::int64_t q = 0; q < m; ++q) {
            const std::int64_t row = 4 * T::row(q);
            add_row<Out>(a, f4, c.oj[q], c.rowj + row, deferred);
            add_row<Out>(a, f4, c.oi[q], c.rowi + row, deferred);
        }
    }
    if constexpr (Out == kDeferTerms) a.deferred->n = deferred;
    for (int h = 0; h < kVectors<T>; ++h) {
        storeu<T>(s.sn_xx + W * h, acc[h].sn_xx);
        storeu<T>(s.sn_xy + W * h, acc[h].sn_xy);
        storeu<T>(s.sn_yy + W * h, acc[h].sn_yy);
        storeu<T>(s.st_xx + W * h, acc[h].st_xx);
        storeu<T>(s.st_xy + W * h, acc[h].st_xy);
        storeu<T>(s.st_yx + W * h, acc[h].st_yx);
        storeu<T>(s.st_yy + W * h, acc[h].st_yy);
        if constexpr (Law == 1) {
            EnergySums& e = *a.energy;
            storeu<T>(e.spring + W * h, en[h].spring);
            storeu<T>(e.dashpot + W * h, en[h].dashpot);
            storeu<T>(e.virial_x + W * h, en[h].virial_x);
            storeu<T>(e.virial_y + W * h, en[h].virial_y);
            storeu<T>(e.tangent2 + W * h, en[h].tangent2);
            storeu<T>(e.slip + W * h, en[h].slip);
        }
    }
    s.contacts += n.contacts;
    s.failing += n.failing;
    s.chatter += n.chatter;
    return nb;
}

// The leading multiple of 8 disks, up to the first block with a disk that moved too far.
template <class T, bool Friction, bool Drag>
std::int64_t disks(const DiskArgs& args, DiskSums& s) {
    using V = typename T::V;
    constexpr int W = T::W, H = kVectors<T>;
    const DiskArgs a = args;  // a local copy: the stores below cannot alias it
    const std::int64_t nb = whole_blocks(a.n);
    const V zero = V{}, one = T::set1(1.0);
    const V dt = T::set1(a.dt), dex = T::set1(a.dex), dey = T::set1(a.dey);
    const V ax = T::set1(a.ax), ay = T::set1(a.ay);
    const V drag_dt = T::set1(a.drag_dt);
    V ke[H];
    for (V& e : ke) e = zero;
    V disp2 = zero, speed2 = zero;
    std::int64_t i = 0;
    for (; i < nb; i += 8) {
        // eq. (2) for the whole block, checked before anything is written
        V vxn[H], vyn[H], wn[H], mxs[H], mys[H];
        int bad = 0;
#pragma GCC unroll 8
        for (int h = 0; h < H; ++h) {
            const std::int64_t b = i + W * h;
            V fx, fy, torque = zero;
            T::template forces<Friction>(a.f4 + 4 * b, fx, fy, torque);
            const V vx = loadu<T>(a.vx + b), vy = loadu<T>(a.vy + b);
            const V w = loadu<T>(a.w + b);
            const V dt_m = loadu<T>(a.dt_m + b);
            V vxi = vx + fx * dt_m;
            V vyi = vy + fy * dt_m;
            V wi = w;
            if constexpr (Friction) wi = w + torque * loadu<T>(a.dt_i + b);
            if constexpr (Drag) {
                vxi = vxi - drag_dt * vx;
                vyi = vyi - drag_dt * vy;
                wi = wi - drag_dt * w;
            }
            const V mx = dt * vxi, my = dt * vyi;
            const V move2 = mx * mx + my * my;
            bad |= T::bits(T::either(T::not_le(move2, loadu<T>(a.lim2 + b)),
                                     T::not_le(T::abs(wi) * dt, one)));
            vxn[h] = vxi; vyn[h] = vyi; wn[h] = wi; mxs[h] = mx; mys[h] = my;
        }
        if (bad) break;  // the scalar code finds the disk and reports it
#pragma GCC unroll 8
        for (int h = 0; h < H; ++h) {  // eq. (1)
            const std::int64_t b = i + W * h;
            const V vxi = vxn[h], vyi = vyn[h], wi = wn[h], mx = mxs[h], my = mys[h];
            storeu<T>(a.vx + b, vxi);
            storeu<T>(a.vy + b, vyi);
            storeu<T>(a.w + b, wi);
            const V x = loadu<T>(a.x + b), y = loadu<T>(a.y + b);
            storeu<T>(a.x + b, (x + mx) - dex * x);
            storeu<T>(a.y + b, (y + my) - dey * y);
            const V dxi = ax * loadu<T>(a.disp_x + b) + mx;
            const V dyi = ay * loadu<T>(a.disp_y + b) + my;
            storeu<T>(a.disp_x + b, dxi);
            storeu<T>(a.disp_y + b, dyi);
            disp2 = T::max(dxi * dxi + dyi * dyi, disp2);
            const V v2 = vxi * vxi + vyi * vyi;
            speed2 = T::max(v2, speed2);
            const V ke_b = loadu<T>(a.half_m + b) * v2 + (loadu<T>(a.half_i + b) * wi) * wi;
            if (a.ke_out) storeu<T>(a.ke_out + b, ke_b);
            else ke[h] = ke[h] + ke_b;
            double* f = a.f4 + 4 * b;  // zeroed for the next step
            for (int r = 0; r < 4; ++r) store<T>(f + W * r, zero);
        }
    }
    for (int h = 0; h < H; ++h) storeu<T>(s.ke + W * h, ke[h]);
    s.disp2 = T::max_lane(disp2);
    s.speed2 = T::max_lane(speed2);
    return i;
}

// The entry points (SimdLoops, Paths.h): dispatch on the force law, friction and drag.
template <class T, int Out>
std::int64_t pair_loop_to(const PairArgs& a, int law, bool friction, PairSums& s) {
    if (law == 0) return friction ? pairs<T, 0, true, Out>(a, s) : pairs<T, 0, false, Out>(a, s);
    return friction ? pairs<T, 1, true, Out>(a, s) : pairs<T, 1, false, Out>(a, s);
}

template <class T>
std::int64_t pair_loop(const PairArgs& a, int law, bool friction, PairSums& s) {
    if (!a.deferred) return pair_loop_to<T, kScatter>(a, law, friction, s);
    return pair_loop_to<T, kDeferTerms>(a, law, friction, s);
}

// SimdLoops::stress: the partial sums of eq. (8) continued over stored factors (Paths.h)
template <class T, bool Tangential>
std::int64_t continue_stress(double* const* out, const double* f, const double* nx,
                             const double* ny, std::int64_t begin, std::int64_t end) {
    using V = typename T::V;
    constexpr int W = T::W, H = kVectors<T>, C = Tangential ? 4 : 3;
    V p[C][H];
    for (int c = 0; c < C; ++c)
        for (int h = 0; h < H; ++h) p[c][h] = loadu<T>(out[c] + W * h);
    const std::int64_t stop = begin + whole_blocks(end - begin);
    for (std::int64_t k = begin; k < stop; k += 8) {
#pragma GCC unroll 8
        for (int h = 0; h < H; ++h) {
            const std::int64_t b = k + W * h;
            const V vnx = load<T>(nx + b), vny = load<T>(ny + b), vf = load<T>(f + b);
            const V a = vf * vnx, c = vf * vny;
            if constexpr (Tangential) {  // t = (-n_y, n_x)
                const V tx = -vny;
                p[0][h] = p[0][h] + a * tx;
                p[1][h] = p[1][h] + a * vnx;
                p[2][h] = p[2][h] + c * tx;
                p[3][h] = p[3][h] + c * vnx;
            } else {
                p[0][h] = p[0][h] + a * vnx;
                p[1][h] = p[1][h] + a * vny;
                p[2][h] = p[2][h] + c * vny;
            }
        }
    }
    for (int c = 0; c < C; ++c)
        for (int h = 0; h < H; ++h) storeu<T>(out[c] + W * h, p[c][h]);
    return stop;
}

template <class T>
std::int64_t stress_sums(double* const* out, const double* f, const double* nx,
                         const double* ny, std::int64_t begin, std::int64_t end, bool tangential) {
    return tangential ? continue_stress<T, true>(out, f, nx, ny, begin, end)
                      : continue_stress<T, false>(out, f, nx, ny, begin, end);
}

template <class T>
std::int64_t disk_update(const DiskArgs& a, bool friction, bool drag, DiskSums& s) {
    if (friction) return drag ? disks<T, true, true>(a, s) : disks<T, true, false>(a, s);
    return drag ? disks<T, false, true>(a, s) : disks<T, false, false>(a, s);
}

}  // namespace
}  // namespace floedem
