// The AVX2 path (compiled with -mavx2, without FMA; called only where the CPU has AVX2): the
// pair loop and the disk update of SimdKernels.h on four doubles a vector, two vectors a block
// of eight pairs (disks), each with its own partial sums (lanes 0-3, 4-7). Its gathers are
// four scalar loads: the same values as vgatherdpd, and measured faster on an AMD EPYC
// (docs/kernel.md, the pair loop's gathers on AVX2).
#include "Paths.h"

#if defined(__x86_64__)  // elsewhere Paths.cc has the entry points
#include "SimdKernels.h"

namespace floedem {
namespace {

struct SimdAvx2Traits {
    static constexpr int W = 4;
    using V = __m256d;
    using M = __m256d;  // a lane all ones (true) or all zeros
    using I = __m128i;  // four int32

    static V set1(double x) { return _mm256_set1_pd(x); }
    static V sqrt(V a) { return _mm256_sqrt_pd(a); }
    static V min(V a, V b) { return _mm256_min_pd(a, b); }  // (a < b) ? a : b
    static V max(V a, V b) { return _mm256_max_pd(a, b); }  // (a > b) ? a : b
    static V abs(V a) {
        return _mm256_and_pd(a, _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_C(0x7fffffffffffffff))));
    }

    static V gather(const double* base, I i) {  // four loads: the same values as vgatherdpd
        const __m128d lo = _mm_loadh_pd(_mm_load_sd(base + _mm_cvtsi128_si32(i)),
                                        base + _mm_extract_epi32(i, 1));
        const __m128d hi = _mm_loadh_pd(_mm_load_sd(base + _mm_extract_epi32(i, 2)),
                                        base + _mm_extract_epi32(i, 3));
        return _mm256_insertf128_pd(_mm256_castpd128_pd256(lo), hi, 1);
    }
    static V to_double(I i) { return _mm256_cvtepi32_pd(i); }
    static void store_offsets(std::int64_t* p, I i) {  // 32 i: bytes in f4
        _mm256_store_si256(reinterpret_cast<__m256i*>(p),
                           _mm256_slli_epi64(_mm256_cvtepi32_epi64(i), 5));
    }

    static M not_ge(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_NGE_UQ); }
    static M not_le(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_NLE_UQ); }
    static M le(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
    static M eq_within(M m, V a, V b) { return _mm256_and_pd(m, _mm256_cmp_pd(a, b, _CMP_EQ_OQ)); }
    static M ge_unless(M m, V a, V b) { return _mm256_andnot_pd(m, _mm256_cmp_pd(a, b, _CMP_GE_OQ)); }
    static M either(M a, M b) { return _mm256_or_pd(a, b); }
    static int bits(M m) { return _mm256_movemask_pd(m); }
    static bool any(M m) { return bits(m) != 0; }
    static V select(M m, V a, V b) { return _mm256_blendv_pd(a, b, m); }  // m ? b : a
    static V keep(M m, V a) { return _mm256_and_pd(m, a); }                // m ? a : 0
    static void store_zero_unless(double* p, M m) {
        const V open = _mm256_xor_pd(m, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
        _mm256_maskstore_pd(p, _mm256_castpd_si256(open), _mm256_setzero_pd());
    }

    // The contact states of four pairs (0 no force, 1 creeping, 2 failing: the scalar code's),
    // and the counts.
    template <bool Plastic>
    static void states(std::int8_t* fstate, M closed, M z, M cap, Counts& n) {
        const __m256i one = _mm256_set1_epi64x(1), two = _mm256_set1_epi64x(2);
        __m256i state = _mm256_andnot_si256(_mm256_castpd_si256(z), one);
        if constexpr (Plastic)
            state = _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(state),
                                                         _mm256_castsi256_pd(two), cap));
        state = _mm256_and_si256(_mm256_castpd_si256(closed), state);
        std::int32_t bytes;
        __builtin_memcpy(&bytes, fstate, 4);
        const __m256i old = _mm256_cvtepi8_epi64(_mm_cvtsi32_si128(bytes));
        const __m256i flip = _mm256_cmpeq_epi64(_mm256_xor_si256(state, old), two);
        // the low bytes of the four 64-bit lanes (values 0 .. 2), as four bytes
        const __m128i s32 = _mm256_castsi256_si128(
            _mm256_permutevar8x32_epi32(state, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
        const __m128i s16 = _mm_packs_epi32(s32, s32);
        bytes = _mm_cvtsi128_si32(_mm_packus_epi16(s16, s16));
        __builtin_memcpy(fstate, &bytes, 4);
        const int mc = bits(closed);
        n.contacts += __builtin_popcount(mc);
        if constexpr (Plastic) n.failing += __builtin_popcount(mc & bits(cap));
        n.chatter += __builtin_popcount(mc & bits(_mm256_castsi256_pd(flip)));
    }

    // rows of four: (a[l], b[l], c[l], d[l]) into out[l], l = 0 .. 3
    static void transpose(V a, V b, V c, V d, V* out) {
        const V ab0 = _mm256_unpacklo_pd(a, b), ab1 = _mm256_unpackhi_pd(a, b);  // a0 b0 a2 b2, a1 b1 a3 b3
        const V cd0 = _mm256_unpacklo_pd(c, d), cd1 = _mm256_unpackhi_pd(c, d);
        out[0] = _mm256_permute2f128_pd(ab0, cd0, 0x20);
        out[1] = _mm256_permute2f128_pd(ab1, cd1, 0x20);
        out[2] = _mm256_permute2f128_pd(ab0, cd0, 0x31);
        out[3] = _mm256_permute2f128_pd(ab1, cd1, 0x31);
    }
    // (a[l], b[l], c[l], 0) at out + 4 l: pair q's row is row q
    static void rows(double* out, V a, V b, V c) {
        V r[4];
        transpose(a, b, c, _mm256_setzero_pd(), r);
        for (int l = 0; l < 4; ++l) _mm256_store_pd(out + 4 * l, r[l]);
    }
    static std::int64_t row(std::int64_t q) { return q; }
    // fx, fy (and the torque) of the four disks at f (f4, Paths.h)
    template <bool Torque>
    static void forces(const double* f, V& fx, V& fy, V& torque) {
        V r[4];
        transpose(_mm256_load_pd(f), _mm256_load_pd(f + 4), _mm256_load_pd(f + 8),
                  _mm256_load_pd(f + 12), r);
        fx = r[0];
        fy = r[1];
        if constexpr (Torque) torque = r[2];
    }
    static double max_lane(V a) {  // of non-NaN values
        a = _mm256_max_pd(a, _mm256_permute2f128_pd(a, a, 1));
        return _mm256_cvtsd_f64(_mm256_max_pd(a, _mm256_permute_pd(a, 5)));
    }
};

}  // namespace

const SimdLoops avx2_loops = {pair_loop<SimdAvx2Traits>, disk_update<SimdAvx2Traits>, stress_sums<SimdAvx2Traits>};

}  // namespace floedem

#endif  // x86-64
