// The AVX-512 path (compiled with -mavx512f, called only where the CPU has it): the pair loop
// of Contacts.h and the disk update of Integrator.cc, eight pairs (disks) at a time, with the
// same IEEE operations in the same order as the scalar reference, so the same bits.
// Plain pointers in, no inline functions shared with other translation units (see Paths.h).
#include "Paths.h"

#if defined(__x86_64__) && defined(__AVX512F__)
// GCC 12's gather intrinsics start from an uninitialised register on purpose
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

namespace floedem {
namespace {

using V = __m512d;
using M = __mmask8;

inline V neg(V a) {  // exact negation (sign flip), as unary minus in C++
    return _mm512_castsi512_pd(
        _mm512_xor_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(INT64_C(-9223372036854775807) - 1)));
}

// The pairs run in chunks of kChunk, each in three passes over buffers that stay in L1: the
// gathers and the geometry, the force law, and the sums on the disks. Each pass has short
// dependency chains, so that the out-of-order core overlaps many blocks of eight pairs (one
// pass doing everything is bound by the latency of gather -> sqrt -> divide -> force law).
constexpr std::int64_t kChunk = 64;  // pairs, a multiple of 8

template <int Law, bool Friction>
std::int64_t pairs(const PairArgs& args, PairSums& s) {
    const PairArgs a = args;  // a local copy: the stores below cannot alias it
    const std::int64_t nb = a.n_pairs & ~std::int64_t(7);
    const V zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
    const V lx = _mm512_set1_pd(a.lx), ly = _mm512_set1_pd(a.ly);
    const V ex = _mm512_set1_pd(a.ex), ey = _mm512_set1_pd(a.ey);
    const V mkv = _mm512_set1_pd(-a.kv), pstar = _mm512_set1_pd(a.pstar);
    const V kn = _mm512_set1_pd(a.kn), cn = _mm512_set1_pd(a.cn);
    const V mu = _mm512_set1_pd(a.mu), ks_dt = _mm512_set1_pd(a.ks_dt);
    const __m512i one64 = _mm512_set1_epi64(1), two64 = _mm512_set1_epi64(2);
    const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
    const __m512i hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
    V sn_xx = zero, sn_xy = zero, sn_yy = zero;
    V st_xx = zero, st_xy = zero, st_yx = zero, st_yy = zero;
    std::int64_t contacts = 0, failing = 0, chatter = 0;

    // pass 1 -> 2: separation, radii, relative velocity (translation and space), spins
    alignas(64) double g_dx[kChunk], g_dy[kChunk], g_ri[kChunk], g_rj[kChunk];
    alignas(64) double g_ux[kChunk], g_uy[kChunk], g_wri[kChunk], g_wrj[kChunk];
    // pass 2 -> 3: per pair, what it adds to f4 of j and of i, (fx, fy, -r_j f, 0) and
    // (-fx, -fy, -r_i f, 0), and the byte offsets of the two disks in f4
    alignas(64) double bj4[4 * kChunk], bi4[4 * kChunk];
    alignas(64) std::int64_t oi[kChunk], oj[kChunk];

    for (std::int64_t k0 = 0; k0 < nb; k0 += kChunk) {
        const std::int64_t m = (k0 + kChunk < nb ? k0 + kChunk : nb) - k0;

        for (std::int64_t q = 0; q < m; q += 8) {  // pass 1
            const std::int64_t k = k0 + q;
            const __m256i vi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a.pi + k));
            const __m256i vj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a.pj + k));
            const V xi = _mm512_i32gather_pd(vi, a.x, 8), xj = _mm512_i32gather_pd(vj, a.x, 8);
            const V yi = _mm512_i32gather_pd(vi, a.y, 8), yj = _mm512_i32gather_pd(vj, a.y, 8);
            const V sx = _mm512_cvtepi32_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a.shx + k)));
            const V sy = _mm512_cvtepi32_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a.shy + k)));
            const V dx = _mm512_add_pd(_mm512_sub_pd(xj, xi), _mm512_mul_pd(sx, lx));
            const V dy = _mm512_add_pd(_mm512_sub_pd(yj, yi), _mm512_mul_pd(sy, ly));
            _mm512_store_pd(g_dx + q, dx);
            _mm512_store_pd(g_dy + q, dy);
            const V ri = _mm512_i32gather_pd(vi, a.r, 8), rj = _mm512_i32gather_pd(vj, a.r, 8);
            _mm512_store_pd(g_ri + q, ri);
            _mm512_store_pd(g_rj + q, rj);
            // eq. (3): relative velocity of j with respect to i, with the deformation of space
            const V vxi = _mm512_i32gather_pd(vi, a.vx, 8), vxj = _mm512_i32gather_pd(vj, a.vx, 8);
            const V vyi = _mm512_i32gather_pd(vi, a.vy, 8), vyj = _mm512_i32gather_pd(vj, a.vy, 8);
            _mm512_store_pd(g_ux + q, _mm512_sub_pd(_mm512_sub_pd(vxj, vxi), _mm512_mul_pd(ex, dx)));
            _mm512_store_pd(g_uy + q, _mm512_sub_pd(_mm512_sub_pd(vyj, vyi), _mm512_mul_pd(ey, dy)));
            if constexpr (Friction) {
                const V wi = _mm512_i32gather_pd(vi, a.w, 8), wj = _mm512_i32gather_pd(vj, a.w, 8);
                _mm512_store_pd(g_wri + q, _mm512_mul_pd(wi, ri));
                _mm512_store_pd(g_wrj + q, _mm512_mul_pd(wj, rj));
            }
            _mm512_store_si512(oi + q, _mm512_slli_epi64(_mm512_cvtepi32_epi64(vi), 5));
            _mm512_store_si512(oj + q, _mm512_slli_epi64(_mm512_cvtepi32_epi64(vj), 5));
        }

        for (std::int64_t q = 0; q < m; q += 8) {  // pass 2
            const std::int64_t k = k0 + q;
            const V dx = _mm512_load_pd(g_dx + q), dy = _mm512_load_pd(g_dy + q);
            const V ri = _mm512_load_pd(g_ri + q), rj = _mm512_load_pd(g_rj + q);
            const V reach = _mm512_add_pd(ri, rj);
            const V d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
            // closed = !(d2 >= reach^2), as the scalar test (true for NaN)
            const M closed = _mm512_cmp_pd_mask(d2, _mm512_mul_pd(reach, reach), _CMP_NGE_UQ);
            if (_mm512_mask_cmp_pd_mask(closed, d2, zero, _CMP_EQ_OQ)) return -1;
            const V d = _mm512_sqrt_pd(d2);
            const V inv_d = _mm512_div_pd(one, d);
            const V nx = _mm512_mul_pd(dx, inv_d), ny = _mm512_mul_pd(dy, inv_d);
            const V tx = neg(ny), ty = nx;
            const V ux = _mm512_load_pd(g_ux + q), uy = _mm512_load_pd(g_uy + q);
            const V un = _mm512_add_pd(_mm512_mul_pd(ux, nx), _mm512_mul_pd(uy, ny));
            V fn;
            __m512i state;
            M failing_m = 0;
            if constexpr (Law == 0) {
                fn = _mm512_mul_pd(mkv, un);
                const M m0 = _mm512_cmp_pd_mask(fn, zero, _CMP_LE_OQ);
                const M m2 = _mm512_mask_cmp_pd_mask(static_cast<M>(~m0), fn, pstar, _CMP_GE_OQ);
                fn = _mm512_mask_blend_pd(m0, fn, zero);
                fn = _mm512_mask_blend_pd(m2, fn, pstar);
                state = _mm512_mask_blend_epi64(m2, _mm512_maskz_mov_epi64(static_cast<M>(~m0), one64), two64);
                failing_m = closed & m2;
            } else {
                fn = _mm512_sub_pd(_mm512_mul_pd(kn, _mm512_sub_pd(reach, d)), _mm512_mul_pd(cn, un));
                const M m0 = _mm512_cmp_pd_mask(fn, zero, _CMP_LE_OQ);
                fn = _mm512_mask_blend_pd(m0, fn, zero);
                state = _mm512_maskz_mov_epi64(static_cast<M>(~m0), one64);
            }
            fn = _mm512_maskz_mov_pd(closed, fn);  // open: no force
            state = _mm512_maskz_mov_epi64(closed, state);
            const __m512i old = _mm512_cvtepi8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(a.fstate + k)));
            const M flip = _mm512_mask_cmpeq_epi64_mask(closed, _mm512_xor_si512(state, old), two64);
            _mm_storel_epi64(reinterpret_cast<__m128i*>(a.fstate + k), _mm512_cvtepi64_epi8(state));
            contacts += __builtin_popcount(closed);
            failing += __builtin_popcount(failing_m);
            chatter += __builtin_popcount(flip);

            V f = zero, ti = zero, tj = zero;
            if constexpr (Friction) {
                const V ut = _mm512_sub_pd(
                    _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(ux, tx), _mm512_mul_pd(uy, ty)),
                                  _mm512_load_pd(g_wri + q)),
                    _mm512_load_pd(g_wrj + q));
                f = _mm512_sub_pd(_mm512_loadu_pd(a.ft + k), _mm512_mul_pd(ks_dt, ut));
                const V cap = _mm512_mul_pd(mu, fn);
                f = _mm512_min_pd(cap, f);       // (cap < f) ? cap : f
                f = _mm512_max_pd(neg(cap), f);  // (-cap > f) ? -cap : f
                f = _mm512_maskz_mov_pd(closed, f);  // open: the history is dropped
                _mm512_storeu_pd(a.ft + k, f);
                ti = neg(_mm512_mul_pd(ri, f));
                tj = neg(_mm512_mul_pd(rj, f));
            } else {
                _mm512_mask_storeu_pd(a.ft + k, static_cast<M>(~closed), zero);
            }
            const V fx = _mm512_add_pd(_mm512_mul_pd(fn, nx), _mm512_mul_pd(f, tx));
            const V fy = _mm512_add_pd(_mm512_mul_pd(fn, ny), _mm512_mul_pd(f, ty));
            {  // transpose to one 256-bit row per pair, in the order 0, 2, 4, 6, 1, 3, 5, 7;
               // x - F is x + (-F), bit for bit
                double* const rj4 = bj4 + 4 * q;
                double* const ri4 = bi4 + 4 * q;
                const V a0 = _mm512_unpacklo_pd(fx, fy), a1 = _mm512_unpackhi_pd(fx, fy);
                const V c0 = _mm512_unpacklo_pd(tj, zero), c1 = _mm512_unpackhi_pd(tj, zero);
                _mm512_store_pd(rj4, _mm512_permutex2var_pd(a0, lo, c0));       // pairs 0, 2
                _mm512_store_pd(rj4 + 8, _mm512_permutex2var_pd(a0, hi, c0));   // 4, 6
                _mm512_store_pd(rj4 + 16, _mm512_permutex2var_pd(a1, lo, c1));  // 1, 3
                _mm512_store_pd(rj4 + 24, _mm512_permutex2var_pd(a1, hi, c1));  // 5, 7
                const V nfx = neg(fx), nfy = neg(fy);
                const V b0 = _mm512_unpacklo_pd(nfx, nfy), b1 = _mm512_unpackhi_pd(nfx, nfy);
                const V e0 = _mm512_unpacklo_pd(ti, zero), e1 = _mm512_unpackhi_pd(ti, zero);
                _mm512_store_pd(ri4, _mm512_permutex2var_pd(b0, lo, e0));
                _mm512_store_pd(ri4 + 8, _mm512_permutex2var_pd(b0, hi, e0));
                _mm512_store_pd(ri4 + 16, _mm512_permutex2var_pd(b1, lo, e1));
                _mm512_store_pd(ri4 + 24, _mm512_permutex2var_pd(b1, hi, e1));
            }

            // eq. (8); an open pair adds zeros, which leaves the sums' bits unchanged
            const V rfn = _mm512_mul_pd(reach, fn);
            sn_xx = _mm512_add_pd(sn_xx, _mm512_mul_pd(_mm512_mul_pd(rfn, nx), nx));
            sn_xy = _mm512_add_pd(sn_xy, _mm512_mul_pd(_mm512_mul_pd(rfn, nx), ny));
            sn_yy = _mm512_add_pd(sn_yy, _mm512_mul_pd(_mm512_mul_pd(rfn, ny), ny));
            if constexpr (Friction) {
                const V rft = _mm512_mul_pd(reach, f);
                st_xx = _mm512_add_pd(st_xx, _mm512_mul_pd(_mm512_mul_pd(rft, nx), tx));
                st_xy = _mm512_add_pd(st_xy, _mm512_mul_pd(_mm512_mul_pd(rft, nx), ty));
                st_yx = _mm512_add_pd(st_yx, _mm512_mul_pd(_mm512_mul_pd(rft, ny), tx));
                st_yy = _mm512_add_pd(st_yy, _mm512_mul_pd(_mm512_mul_pd(rft, ny), ty));
            }
        }

        // pass 3: the forces in list order. An open pair adds zeros (a force sum is never -0,
        // so adding +-0 changes no bit). Pair q's row: see the transpose above.
        char* const f4 = reinterpret_cast<char*>(a.f4);
        for (std::int64_t q = 0; q < m; ++q) {
            const std::int64_t row = 4 * ((q & ~std::int64_t(7)) + (q & 1) * 4 + ((q & 7) >> 1));
            double* fj = reinterpret_cast<double*>(f4 + oj[q]);
            double* fi = reinterpret_cast<double*>(f4 + oi[q]);
            _mm256_store_pd(fj, _mm256_add_pd(_mm256_load_pd(fj), _mm256_load_pd(bj4 + row)));
            _mm256_store_pd(fi, _mm256_add_pd(_mm256_load_pd(fi), _mm256_load_pd(bi4 + row)));
        }
    }
    _mm512_storeu_pd(s.sn_xx, sn_xx);
    _mm512_storeu_pd(s.sn_xy, sn_xy);
    _mm512_storeu_pd(s.sn_yy, sn_yy);
    _mm512_storeu_pd(s.st_xx, st_xx);
    _mm512_storeu_pd(s.st_xy, st_xy);
    _mm512_storeu_pd(s.st_yx, st_yx);
    _mm512_storeu_pd(s.st_yy, st_yy);
    s.contacts += contacts;
    s.failing += failing;
    s.chatter += chatter;
    return nb;
}

template <bool Friction, bool Drag>
std::int64_t disks(const DiskArgs& args, DiskSums& s) {
    const DiskArgs a = args;  // a local copy: the stores below cannot alias it
    const std::int64_t nb = a.n & ~std::int64_t(7);
    const V zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
    const V dt = _mm512_set1_pd(a.dt), dex = _mm512_set1_pd(a.dex), dey = _mm512_set1_pd(a.dey);
    const V ax = _mm512_set1_pd(a.ax), ay = _mm512_set1_pd(a.ay);
    const V drag_dt = _mm512_set1_pd(a.drag_dt);
    V ke = zero, disp2 = zero, speed2 = zero;
    const __m512i pick_x = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);   // fx, fy of 4 disks
    const __m512i pick_t = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);  // torque, 0
    std::int64_t i = 0;
    for (; i < nb; i += 8) {
        double* f = a.f4 + 4 * i;
        const V r0 = _mm512_load_pd(f), r1 = _mm512_load_pd(f + 8);
        const V r2 = _mm512_load_pd(f + 16), r3 = _mm512_load_pd(f + 24);
        const V xy0 = _mm512_permutex2var_pd(r0, pick_x, r1), xy1 = _mm512_permutex2var_pd(r2, pick_x, r3);
        const V fx = _mm512_shuffle_f64x2(xy0, xy1, 0x44), fy = _mm512_shuffle_f64x2(xy0, xy1, 0xee);
        const V vx = _mm512_loadu_pd(a.vx + i), vy = _mm512_loadu_pd(a.vy + i);
        const V w = _mm512_loadu_pd(a.w + i);
        const V dt_m = _mm512_loadu_pd(a.dt_m + i);
        V vxi = _mm512_add_pd(vx, _mm512_mul_pd(fx, dt_m));
        V vyi = _mm512_add_pd(vy, _mm512_mul_pd(fy, dt_m));
        V wi = w;
        if constexpr (Friction) {
            const V t0 = _mm512_permutex2var_pd(r0, pick_t, r1), t1 = _mm512_permutex2var_pd(r2, pick_t, r3);
            wi = _mm512_add_pd(w, _mm512_mul_pd(_mm512_shuffle_f64x2(t0, t1, 0x44), _mm512_loadu_pd(a.dt_i + i)));
        }
        if constexpr (Drag) {
            vxi = _mm512_sub_pd(vxi, _mm512_mul_pd(drag_dt, vx));
            vyi = _mm512_sub_pd(vyi, _mm512_mul_pd(drag_dt, vy));
            wi = _mm512_sub_pd(wi, _mm512_mul_pd(drag_dt, w));
        }
        const V mx = _mm512_mul_pd(dt, vxi), my = _mm512_mul_pd(dt, vyi);
        const V move2 = _mm512_add_pd(_mm512_mul_pd(mx, mx), _mm512_mul_pd(my, my));
        const M bad = _mm512_cmp_pd_mask(move2, _mm512_loadu_pd(a.lim2 + i), _CMP_NLE_UQ) |
                      _mm512_cmp_pd_mask(_mm512_mul_pd(_mm512_abs_pd(wi), dt), one, _CMP_NLE_UQ);
        if (bad) break;  // the scalar code finds the disk and reports it
        _mm512_storeu_pd(a.vx + i, vxi);
        _mm512_storeu_pd(a.vy + i, vyi);
        _mm512_storeu_pd(a.w + i, wi);
        const V x = _mm512_loadu_pd(a.x + i), y = _mm512_loadu_pd(a.y + i);
        _mm512_storeu_pd(a.x + i, _mm512_sub_pd(_mm512_add_pd(x, mx), _mm512_mul_pd(dex, x)));
        _mm512_storeu_pd(a.y + i, _mm512_sub_pd(_mm512_add_pd(y, my), _mm512_mul_pd(dey, y)));
        const V dxi = _mm512_add_pd(_mm512_mul_pd(ax, _mm512_loadu_pd(a.disp_x + i)), mx);
        const V dyi = _mm512_add_pd(_mm512_mul_pd(ay, _mm512_loadu_pd(a.disp_y + i)), my);
        _mm512_storeu_pd(a.disp_x + i, dxi);
        _mm512_storeu_pd(a.disp_y + i, dyi);
        disp2 = _mm512_max_pd(_mm512_add_pd(_mm512_mul_pd(dxi, dxi), _mm512_mul_pd(dyi, dyi)), disp2);
        const V v2 = _mm512_add_pd(_mm512_mul_pd(vxi, vxi), _mm512_mul_pd(vyi, vyi));
        speed2 = _mm512_max_pd(v2, speed2);
        const V e = _mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(a.half_m + i), v2),
                                  _mm512_mul_pd(_mm512_mul_pd(_mm512_loadu_pd(a.half_i + i), wi), wi));
        ke = _mm512_add_pd(ke, e);
        _mm512_store_pd(f, zero);
        _mm512_store_pd(f + 8, zero);
        _mm512_store_pd(f + 16, zero);
        _mm512_store_pd(f + 24, zero);
    }
    _mm512_storeu_pd(s.ke, ke);
    s.disp2 = _mm512_reduce_max_pd(disp2);
    s.speed2 = _mm512_reduce_max_pd(speed2);
    return i;
}

}  // namespace

std::int64_t pairs_avx512(const PairArgs& a, int law, bool friction, PairSums& s) {
    if (law == 0) return friction ? pairs<0, true>(a, s) : pairs<0, false>(a, s);
    return friction ? pairs<1, true>(a, s) : pairs<1, false>(a, s);
}

std::int64_t disks_avx512(const DiskArgs& a, bool friction, bool drag, DiskSums& s) {
    if (friction) return drag ? disks<true, true>(a, s) : disks<true, false>(a, s);
    return drag ? disks<false, true>(a, s) : disks<false, false>(a, s);
}

}  // namespace floedem

#else  // no AVX-512 compiler support: never selected (path_available is false)

namespace floedem {
std::int64_t pairs_avx512(const PairArgs&, int, bool, PairSums&) { return 0; }
std::int64_t disks_avx512(const DiskArgs&, bool, bool, DiskSums&) { return 0; }
}  // namespace floedem

#endif
