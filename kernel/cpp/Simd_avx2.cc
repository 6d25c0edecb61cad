// The AVX2 path (compiled with -mavx2, without FMA; called only where the CPU has AVX2): the
// pair loop of Contacts.h and the disk update of Integrator.cc, four pairs (disks) at a time,
// with the same IEEE operations in the same order as the scalar reference, so the same bits.
// Each block of eight pairs (disks) runs as two halves, so that the partial sums keep the
// k mod 8 order of Paths.h. Plain pointers in, no inline functions shared with other
// translation units (see Paths.h).
#include "Paths.h"

#if defined(__x86_64__) && defined(__AVX2__)
// GCC 12's gather intrinsics start from an uninitialised register on purpose
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

namespace floedem {
namespace {

using V = __m256d;

inline V neg(V a) { return _mm256_xor_pd(a, _mm256_set1_pd(-0.0)); }  // exact, as unary minus
inline V blend(V mask, V a, V b) { return _mm256_blendv_pd(a, b, mask); }  // mask ? b : a

// rows of four: (a[l], b[l], c[l], d[l]) into out[l], l = 0 .. 3
inline void transpose(V a, V b, V c, V d, V* out) {
    const V ab0 = _mm256_unpacklo_pd(a, b), ab1 = _mm256_unpackhi_pd(a, b);  // a0 b0 a2 b2, a1 b1 a3 b3
    const V cd0 = _mm256_unpacklo_pd(c, d), cd1 = _mm256_unpackhi_pd(c, d);
    out[0] = _mm256_permute2f128_pd(ab0, cd0, 0x20);
    out[1] = _mm256_permute2f128_pd(ab1, cd1, 0x20);
    out[2] = _mm256_permute2f128_pd(ab0, cd0, 0x31);
    out[3] = _mm256_permute2f128_pd(ab1, cd1, 0x31);
}

struct Acc {
    V sn_xx, sn_xy, sn_yy, st_xx, st_xy, st_yx, st_yy;
};

// The pairs run in chunks of kChunk, each in three passes over buffers that stay in L1 (as on
// the AVX-512 path): the gathers and the geometry, the force law, the sums on the disks.
constexpr std::int64_t kChunk = 64;  // pairs, a multiple of 8

struct Chunk {
    // pass 1 -> 2: separation, radii, relative velocity (translation and space), spins
    alignas(32) double dx[kChunk], dy[kChunk], ri[kChunk], rj[kChunk];
    alignas(32) double ux[kChunk], uy[kChunk], wri[kChunk], wrj[kChunk];
    // pass 2 -> 3: per pair, what it adds to f4 of j and of i, (fx, fy, -r_j f, 0) and
    // (-fx, -fy, -r_i f, 0); x - F is x + (-F), bit for bit
    alignas(32) double rowj[4 * kChunk], rowi[4 * kChunk];
};

// pass 1 for pairs k .. k + 3 (chunk slots q .. q + 3)
template <bool Friction>
__attribute__((always_inline)) inline void gather4(const PairArgs& a, std::int64_t k,
                                                   std::int64_t q, Chunk& c) {
    const __m128i vi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a.pi + k));
    const __m128i vj = _mm_loadu_si128(reinterpret_cast<const __m128i*>(a.pj + k));
    const V xi = _mm256_i32gather_pd(a.x, vi, 8), xj = _mm256_i32gather_pd(a.x, vj, 8);
    const V yi = _mm256_i32gather_pd(a.y, vi, 8), yj = _mm256_i32gather_pd(a.y, vj, 8);
    const V sx = _mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a.shx + k)));
    const V sy = _mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a.shy + k)));
    const V dx = _mm256_add_pd(_mm256_sub_pd(xj, xi), _mm256_mul_pd(sx, _mm256_set1_pd(a.lx)));
    const V dy = _mm256_add_pd(_mm256_sub_pd(yj, yi), _mm256_mul_pd(sy, _mm256_set1_pd(a.ly)));
    _mm256_store_pd(c.dx + q, dx);
    _mm256_store_pd(c.dy + q, dy);
    const V ri = _mm256_i32gather_pd(a.r, vi, 8), rj = _mm256_i32gather_pd(a.r, vj, 8);
    _mm256_store_pd(c.ri + q, ri);
    _mm256_store_pd(c.rj + q, rj);
    // eq. (3): relative velocity of j with respect to i, with the deformation of space
    const V vxi = _mm256_i32gather_pd(a.vx, vi, 8), vxj = _mm256_i32gather_pd(a.vx, vj, 8);
    const V vyi = _mm256_i32gather_pd(a.vy, vi, 8), vyj = _mm256_i32gather_pd(a.vy, vj, 8);
    _mm256_store_pd(c.ux + q, _mm256_sub_pd(_mm256_sub_pd(vxj, vxi), _mm256_mul_pd(_mm256_set1_pd(a.ex), dx)));
    _mm256_store_pd(c.uy + q, _mm256_sub_pd(_mm256_sub_pd(vyj, vyi), _mm256_mul_pd(_mm256_set1_pd(a.ey), dy)));
    if constexpr (Friction) {
        const V wi = _mm256_i32gather_pd(a.w, vi, 8), wj = _mm256_i32gather_pd(a.w, vj, 8);
        _mm256_store_pd(c.wri + q, _mm256_mul_pd(wi, ri));
        _mm256_store_pd(c.wrj + q, _mm256_mul_pd(wj, rj));
    }
}

// pass 2 for pairs k .. k + 3 (chunk slots q .. q + 3), into the partial sums of lanes
// (k mod 8) .. + 3. False on coincident centres.
template <int Law, bool Friction>
__attribute__((always_inline)) inline bool law4(const PairArgs& a, std::int64_t k,
                                                std::int64_t q, Chunk& c, Acc& acc,
                                                std::int64_t& contacts, std::int64_t& failing,
                                                std::int64_t& chatter) {
    const V zero = _mm256_setzero_pd();
    const V dx = _mm256_load_pd(c.dx + q), dy = _mm256_load_pd(c.dy + q);
    const V ri = _mm256_load_pd(c.ri + q), rj = _mm256_load_pd(c.rj + q);
    const V reach = _mm256_add_pd(ri, rj);
    const V d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
    // closed = !(d2 >= reach^2), as the scalar test (true for NaN)
    const V closed = _mm256_cmp_pd(d2, _mm256_mul_pd(reach, reach), _CMP_NGE_UQ);
    if (_mm256_movemask_pd(_mm256_and_pd(closed, _mm256_cmp_pd(d2, zero, _CMP_EQ_OQ))))
        return false;  // coincident centres
    const V d = _mm256_sqrt_pd(d2);
    const V inv_d = _mm256_div_pd(_mm256_set1_pd(1.0), d);
    const V nx = _mm256_mul_pd(dx, inv_d), ny = _mm256_mul_pd(dy, inv_d);
    const V tx = neg(ny), ty = nx;
    const V ux = _mm256_load_pd(c.ux + q), uy = _mm256_load_pd(c.uy + q);
    const V un = _mm256_add_pd(_mm256_mul_pd(ux, nx), _mm256_mul_pd(uy, ny));
    V fn;
    int m0, m2 = 0;
    if constexpr (Law == 0) {
        const V pstar = _mm256_set1_pd(a.pstar);
        fn = _mm256_mul_pd(_mm256_set1_pd(-a.kv), un);
        const V z = _mm256_cmp_pd(fn, zero, _CMP_LE_OQ);
        const V cap = _mm256_andnot_pd(z, _mm256_cmp_pd(fn, pstar, _CMP_GE_OQ));
        fn = blend(z, fn, zero);
        fn = blend(cap, fn, pstar);
        m0 = _mm256_movemask_pd(z);
        m2 = _mm256_movemask_pd(cap);
    } else {
        fn = _mm256_sub_pd(_mm256_mul_pd(_mm256_set1_pd(a.kn), _mm256_sub_pd(reach, d)),
                           _mm256_mul_pd(_mm256_set1_pd(a.cn), un));
        const V z = _mm256_cmp_pd(fn, zero, _CMP_LE_OQ);
        fn = blend(z, fn, zero);
        m0 = _mm256_movemask_pd(z);
    }
    fn = _mm256_and_pd(closed, fn);  // open: no force
    const int mc = _mm256_movemask_pd(closed);
    for (int l = 0; l < 4; ++l) {
        const int cl = (mc >> l) & 1, z = (m0 >> l) & 1, t = (m2 >> l) & 1;
        const std::int8_t state = static_cast<std::int8_t>(cl * (t ? 2 : 1 - z));
        chatter += cl & ((state ^ a.fstate[k + l]) == 2);
        a.fstate[k + l] = state;
    }
    contacts += __builtin_popcount(mc);
    failing += __builtin_popcount(mc & m2);

    V f = zero, ti = zero, tj = zero;
    if constexpr (Friction) {
        const V ut = _mm256_sub_pd(
            _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(ux, tx), _mm256_mul_pd(uy, ty)),
                          _mm256_load_pd(c.wri + q)),
            _mm256_load_pd(c.wrj + q));
        f = _mm256_sub_pd(_mm256_loadu_pd(a.ft + k), _mm256_mul_pd(_mm256_set1_pd(a.ks_dt), ut));
        const V cap = _mm256_mul_pd(_mm256_set1_pd(a.mu), fn);
        f = _mm256_min_pd(cap, f);       // (cap < f) ? cap : f
        f = _mm256_max_pd(neg(cap), f);  // (-cap > f) ? -cap : f
        f = _mm256_and_pd(closed, f);    // open: the history is dropped
        _mm256_storeu_pd(a.ft + k, f);
        ti = neg(_mm256_mul_pd(ri, f));
        tj = neg(_mm256_mul_pd(rj, f));
    } else {
        _mm256_maskstore_pd(a.ft + k, _mm256_castpd_si256(_mm256_xor_pd(closed, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))), zero);
    }
    const V fx = _mm256_add_pd(_mm256_mul_pd(fn, nx), _mm256_mul_pd(f, tx));
    const V fy = _mm256_add_pd(_mm256_mul_pd(fn, ny), _mm256_mul_pd(f, ty));
    V rj4[4], ri4[4];
    transpose(fx, fy, tj, zero, rj4);
    transpose(neg(fx), neg(fy), ti, zero, ri4);
    for (int l = 0; l < 4; ++l) {
        _mm256_store_pd(c.rowj + 4 * (q + l), rj4[l]);
        _mm256_store_pd(c.rowi + 4 * (q + l), ri4[l]);
    }

    // eq. (8); an open pair adds zeros, which leaves the sums' bits unchanged
    const V rfn = _mm256_mul_pd(reach, fn);
    acc.sn_xx = _mm256_add_pd(acc.sn_xx, _mm256_mul_pd(_mm256_mul_pd(rfn, nx), nx));
    acc.sn_xy = _mm256_add_pd(acc.sn_xy, _mm256_mul_pd(_mm256_mul_pd(rfn, nx), ny));
    acc.sn_yy = _mm256_add_pd(acc.sn_yy, _mm256_mul_pd(_mm256_mul_pd(rfn, ny), ny));
    if constexpr (Friction) {
        const V rft = _mm256_mul_pd(reach, f);
        acc.st_xx = _mm256_add_pd(acc.st_xx, _mm256_mul_pd(_mm256_mul_pd(rft, nx), tx));
        acc.st_xy = _mm256_add_pd(acc.st_xy, _mm256_mul_pd(_mm256_mul_pd(rft, nx), ty));
        acc.st_yx = _mm256_add_pd(acc.st_yx, _mm256_mul_pd(_mm256_mul_pd(rft, ny), tx));
        acc.st_yy = _mm256_add_pd(acc.st_yy, _mm256_mul_pd(_mm256_mul_pd(rft, ny), ty));
    }
    return true;
}

inline void store(double* lanes8, int half, V v) { _mm256_storeu_pd(lanes8 + 4 * half, v); }

template <int Law, bool Friction>
std::int64_t pairs(const PairArgs& args, PairSums& s) {
    const PairArgs a = args;  // a local copy: the stores below cannot alias it
    const std::int64_t nb = a.n_pairs & ~std::int64_t(7);
    const V zero = _mm256_setzero_pd();
    Acc acc[2];
    for (Acc& c : acc) c = {zero, zero, zero, zero, zero, zero, zero};
    std::int64_t contacts = 0, failing = 0, chatter = 0;
    Chunk c;
    for (std::int64_t k0 = 0; k0 < nb; k0 += kChunk) {
        const std::int64_t m = (k0 + kChunk < nb ? k0 + kChunk : nb) - k0;
        for (std::int64_t q = 0; q < m; q += 4) gather4<Friction>(a, k0 + q, q, c);
        for (std::int64_t q = 0; q < m; q += 8) {  // halves of a block: lanes 0-3, 4-7
            if (!law4<Law, Friction>(a, k0 + q, q, c, acc[0], contacts, failing, chatter)) return -1;
            if (!law4<Law, Friction>(a, k0 + q + 4, q + 4, c, acc[1], contacts, failing, chatter)) return -1;
        }
        // pass 3: the forces in list order. An open pair adds zeros (a force sum is never
        // -0, so adding +-0 changes no bit).
        for (std::int64_t q = 0; q < m; ++q) {
            double* fj = a.f4 + 4 * static_cast<std::int64_t>(a.pj[k0 + q]);
            double* fi = a.f4 + 4 * static_cast<std::int64_t>(a.pi[k0 + q]);
            _mm256_store_pd(fj, _mm256_add_pd(_mm256_load_pd(fj), _mm256_load_pd(c.rowj + 4 * q)));
            _mm256_store_pd(fi, _mm256_add_pd(_mm256_load_pd(fi), _mm256_load_pd(c.rowi + 4 * q)));
        }
    }
    for (int h = 0; h < 2; ++h) {
        store(s.sn_xx, h, acc[h].sn_xx);
        store(s.sn_xy, h, acc[h].sn_xy);
        store(s.sn_yy, h, acc[h].sn_yy);
        store(s.st_xx, h, acc[h].st_xx);
        store(s.st_xy, h, acc[h].st_xy);
        store(s.st_yx, h, acc[h].st_yx);
        store(s.st_yy, h, acc[h].st_yy);
    }
    s.contacts += contacts;
    s.failing += failing;
    s.chatter += chatter;
    return nb;
}

inline V max_lanes(V a) {  // the largest of four non-NaN values, in every lane
    a = _mm256_max_pd(a, _mm256_permute2f128_pd(a, a, 1));
    return _mm256_max_pd(a, _mm256_permute_pd(a, 5));
}

template <bool Friction, bool Drag>
std::int64_t disks(const DiskArgs& args, DiskSums& s) {
    const DiskArgs a = args;  // a local copy: the stores below cannot alias it
    const std::int64_t nb = a.n & ~std::int64_t(7);
    const V zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
    const V dt = _mm256_set1_pd(a.dt), dex = _mm256_set1_pd(a.dex), dey = _mm256_set1_pd(a.dey);
    const V ax = _mm256_set1_pd(a.ax), ay = _mm256_set1_pd(a.ay);
    const V drag_dt = _mm256_set1_pd(a.drag_dt);
    const V abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_C(0x7fffffffffffffff)));
    V ke[2] = {zero, zero};
    V disp2 = zero, speed2 = zero;
    std::int64_t i = 0;
    for (; i < nb; i += 8) {
        // check both halves before writing anything
        V vxn[2], vyn[2], wn[2], mxs[2], mys[2];
        int bad = 0;
        for (int h = 0; h < 2; ++h) {
            const std::int64_t b = i + 4 * h;
            const double* f = a.f4 + 4 * b;
            V ft[4];  // fx, fy, torque, 0 of the four disks
            transpose(_mm256_load_pd(f), _mm256_load_pd(f + 4), _mm256_load_pd(f + 8),
                      _mm256_load_pd(f + 12), ft);
            const V vx = _mm256_loadu_pd(a.vx + b), vy = _mm256_loadu_pd(a.vy + b);
            const V w = _mm256_loadu_pd(a.w + b);
            V vxi = _mm256_add_pd(vx, _mm256_mul_pd(ft[0], _mm256_loadu_pd(a.dt_m + b)));
            V vyi = _mm256_add_pd(vy, _mm256_mul_pd(ft[1], _mm256_loadu_pd(a.dt_m + b)));
            V wi = w;
            if constexpr (Friction)
                wi = _mm256_add_pd(w, _mm256_mul_pd(ft[2], _mm256_loadu_pd(a.dt_i + b)));
            if constexpr (Drag) {
                vxi = _mm256_sub_pd(vxi, _mm256_mul_pd(drag_dt, vx));
                vyi = _mm256_sub_pd(vyi, _mm256_mul_pd(drag_dt, vy));
                wi = _mm256_sub_pd(wi, _mm256_mul_pd(drag_dt, w));
            }
            const V mx = _mm256_mul_pd(dt, vxi), my = _mm256_mul_pd(dt, vyi);
            const V move2 = _mm256_add_pd(_mm256_mul_pd(mx, mx), _mm256_mul_pd(my, my));
            const V b1 = _mm256_cmp_pd(move2, _mm256_loadu_pd(a.lim2 + b), _CMP_NLE_UQ);
            const V b2 = _mm256_cmp_pd(_mm256_mul_pd(_mm256_and_pd(wi, abs_mask), dt), one, _CMP_NLE_UQ);
            bad |= _mm256_movemask_pd(_mm256_or_pd(b1, b2));
            vxn[h] = vxi; vyn[h] = vyi; wn[h] = wi; mxs[h] = mx; mys[h] = my;
        }
        if (bad) break;  // the scalar code finds the disk and reports it
        for (int h = 0; h < 2; ++h) {
            const std::int64_t b = i + 4 * h;
            const V vxi = vxn[h], vyi = vyn[h], wi = wn[h], mx = mxs[h], my = mys[h];
            _mm256_storeu_pd(a.vx + b, vxi);
            _mm256_storeu_pd(a.vy + b, vyi);
            _mm256_storeu_pd(a.w + b, wi);
            const V x = _mm256_loadu_pd(a.x + b), y = _mm256_loadu_pd(a.y + b);
            _mm256_storeu_pd(a.x + b, _mm256_sub_pd(_mm256_add_pd(x, mx), _mm256_mul_pd(dex, x)));
            _mm256_storeu_pd(a.y + b, _mm256_sub_pd(_mm256_add_pd(y, my), _mm256_mul_pd(dey, y)));
            const V dxi = _mm256_add_pd(_mm256_mul_pd(ax, _mm256_loadu_pd(a.disp_x + b)), mx);
            const V dyi = _mm256_add_pd(_mm256_mul_pd(ay, _mm256_loadu_pd(a.disp_y + b)), my);
            _mm256_storeu_pd(a.disp_x + b, dxi);
            _mm256_storeu_pd(a.disp_y + b, dyi);
            disp2 = _mm256_max_pd(_mm256_add_pd(_mm256_mul_pd(dxi, dxi), _mm256_mul_pd(dyi, dyi)), disp2);
            const V v2 = _mm256_add_pd(_mm256_mul_pd(vxi, vxi), _mm256_mul_pd(vyi, vyi));
            speed2 = _mm256_max_pd(v2, speed2);
            const V e = _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(a.half_m + b), v2),
                                      _mm256_mul_pd(_mm256_mul_pd(_mm256_loadu_pd(a.half_i + b), wi), wi));
            ke[h] = _mm256_add_pd(ke[h], e);
            double* f = a.f4 + 4 * b;
            for (int q = 0; q < 4; ++q) _mm256_store_pd(f + 4 * q, zero);
        }
    }
    store(s.ke, 0, ke[0]);
    store(s.ke, 1, ke[1]);
    s.disp2 = _mm256_cvtsd_f64(max_lanes(disp2));
    s.speed2 = _mm256_cvtsd_f64(max_lanes(speed2));
    return i;
}

}  // namespace

std::int64_t pairs_avx2(const PairArgs& a, int law, bool friction, PairSums& s) {
    if (law == 0) return friction ? pairs<0, true>(a, s) : pairs<0, false>(a, s);
    return friction ? pairs<1, true>(a, s) : pairs<1, false>(a, s);
}

std::int64_t disks_avx2(const DiskArgs& a, bool friction, bool drag, DiskSums& s) {
    if (friction) return drag ? disks<true, true>(a, s) : disks<true, false>(a, s);
    return drag ? disks<false, true>(a, s) : disks<false, false>(a, s);
}

}  // namespace floedem

#else  // no AVX2 compiler support: never selected (path_available is false)

namespace floedem {
std::int64_t pairs_avx2(const PairArgs&, int, bool, PairSums&) { return 0; }
std::int64_t disks_avx2(const DiskArgs&, bool, bool, DiskSums&) { return 0; }
}  // namespace floedem

#endif
