// The AVX-512 path (compiled with -mavx512f, called only where the CPU has it): the pair loop
// and the disk update of SimdKernels.h on eight doubles a vector, one vector a block of eight
// pairs (disks), with mask registers.
#include "Paths.h"

#if defined(__x86_64__)  // elsewhere Paths.cc has the entry points
#if !defined(__AVX512F__)
#error "Simd_avx512.cc is compiled with -mavx512f (kernel/CMakeLists.txt)"
#endif
#include "SimdKernels.h"

namespace floedem {
namespace {

struct SimdAvx512Traits {
    static constexpr int W = 8;
    using V = __m512d;
    using M = __mmask8;  // a bit a lane
    using I = __m256i;   // eight int32

    static V set1(double x) { return _mm512_set1_pd(x); }
    static V sqrt(V a) { return _mm512_sqrt_pd(a); }
    static V min(V a, V b) { return _mm512_min_pd(a, b); }  // (a < b) ? a : b
    static V max(V a, V b) { return _mm512_max_pd(a, b); }  // (a > b) ? a : b
    static V abs(V a) { return _mm512_abs_pd(a); }

    static V gather(const double* base, I i) { return _mm512_i32gather_pd(i, base, 8); }
    static V to_double(I i) { return _mm512_cvtepi32_pd(i); }
    static void store_offsets(std::int64_t* p, I i) {  // 32 i: bytes in f4
        _mm512_store_si512(p, _mm512_slli_epi64(_mm512_cvtepi32_epi64(i), 5));
    }

    static M not_ge(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_NGE_UQ); }
    static M not_le(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_NLE_UQ); }
    static M le(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_LE_OQ); }
    static M eq_within(M m, V a, V b) { return _mm512_mask_cmp_pd_mask(m, a, b, _CMP_EQ_OQ); }
    static M ge_unless(M m, V a, V b) {
        return _mm512_mask_cmp_pd_mask(static_cast<M>(~m), a, b, _CMP_GE_OQ);
    }
    static M either(M a, M b) { return a | b; }
    static int bits(M m) { return m; }
    static bool any(M m) { return m != 0; }
    static V select(M m, V a, V b) { return _mm512_mask_blend_pd(m, a, b); }  // m ? b : a
    static V keep(M m, V a) { return _mm512_maskz_mov_pd(m, a); }            // m ? a : 0
    static void store_zero_unless(double* p, M m) {
        _mm512_mask_storeu_pd(p, static_cast<M>(~m), _mm512_setzero_pd());
    }

    // The contact states of eight pairs (0 no force, 1 creeping, 2 failing: the scalar
    // code's), and the counts.
    template <bool Plastic>
    static void states(std::int8_t* fstate, M closed, M z, M cap, Counts& n) {
        const __m512i one = _mm512_set1_epi64(1), two = _mm512_set1_epi64(2);
        __m512i state = _mm512_maskz_mov_epi64(static_cast<M>(~z), one);
        if constexpr (Plastic) state = _mm512_mask_blend_epi64(cap, state, two);
        state = _mm512_maskz_mov_epi64(closed, state);
        const __m512i old = _mm512_cvtepi8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(fstate)));
        const M flip = _mm512_mask_cmpeq_epi64_mask(closed, _mm512_xor_si512(state, old), two);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(fstate), _mm512_cvtepi64_epi8(state));
        n.contacts += __builtin_popcount(closed);
        if constexpr (Plastic) n.failing += __builtin_popcount(closed & cap);
        n.chatter += __builtin_popcount(flip);
    }

    // (a[l], b[l], c[l], 0) as 256-bit rows at out, in the order of the pairs 0, 2, 4, 6, 1,
    // 3, 5, 7: row(q) is pair q's
    static void rows(double* out, V a, V b, V c) {
        const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
        const __m512i hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
        const V ab0 = _mm512_unpacklo_pd(a, b), ab1 = _mm512_unpackhi_pd(a, b);
        const V zero = _mm512_setzero_pd();
        const V c0 = _mm512_unpacklo_pd(c, zero), c1 = _mm512_unpackhi_pd(c, zero);
        _mm512_store_pd(out, _mm512_permutex2var_pd(ab0, lo, c0));       // pairs 0, 2
        _mm512_store_pd(out + 8, _mm512_permutex2var_pd(ab0, hi, c0));   // 4, 6
        _mm512_store_pd(out + 16, _mm512_permutex2var_pd(ab1, lo, c1));  // 1, 3
        _mm512_store_pd(out + 24, _mm512_permutex2var_pd(ab1, hi, c1));  // 5, 7
    }
    static std::int64_t row(std::int64_t q) {
        return (q & ~std::int64_t(7)) + (q & 1) * 4 + ((q & 7) >> 1);
    }
    // fx, fy (and the torque) of the eight disks at f (f4, Paths.h)
    template <bool Torque>
    static void forces(const double* f, V& fx, V& fy, V& torque) {
        const __m512i pick_xy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);  // fx, fy of 4
        const __m512i pick_t = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);  // torque, 0
        const V r0 = _mm512_load_pd(f), r1 = _mm512_load_pd(f + 8);
        const V r2 = _mm512_load_pd(f + 16), r3 = _mm512_load_pd(f + 24);
        const V xy0 = _mm512_permutex2var_pd(r0, pick_xy, r1);
        const V xy1 = _mm512_permutex2var_pd(r2, pick_xy, r3);
        fx = _mm512_shuffle_f64x2(xy0, xy1, 0x44);
        fy = _mm512_shuffle_f64x2(xy0, xy1, 0xee);
        if constexpr (Torque) {
            const V t0 = _mm512_permutex2var_pd(r0, pick_t, r1);
            const V t1 = _mm512_permutex2var_pd(r2, pick_t, r3);
            torque = _mm512_shuffle_f64x2(t0, t1, 0x44);
        }
    }
    static double max_lane(V a) { return _mm512_reduce_max_pd(a); }
};

}  // namespace

const SimdLoops avx512_loops = {pair_loop<SimdAvx512Traits>, disk_update<SimdAvx512Traits>, stress_sums<SimdAvx512Traits>};

}  // namespace floedem

#endif  // x86-64
