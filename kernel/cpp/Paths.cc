#include "Paths.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace floedem {

#if !defined(__x86_64__)
// no SIMD translation units here (Simd_avx2.cc and Simd_avx512.cc compile to nothing): never
// selected, as path_available says
const SimdLoops avx2_loops{}, avx512_loops{};
#endif

const char* path_name(Path p) {
    switch (p) {
        case Path::Avx2: return "avx2";
        case Path::Avx512: return "avx512";
        default: return "scalar";
    }
}

bool path_available(Path p) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    switch (p) {
        case Path::Scalar: return true;
        case Path::Avx2: return __builtin_cpu_supports("avx2");
        case Path::Avx512: return __builtin_cpu_supports("avx512f");
    }
    return false;
#else
    return p == Path::Scalar;
#endif
}

Path selected_path() {
    const char* env = std::getenv("FLOEDEM_SIMD");
    const std::string want = env ? env : "";
    if (want.empty() || want == "auto") {
        if (path_available(Path::Avx512)) return Path::Avx512;
        if (path_available(Path::Avx2)) return Path::Avx2;
        return Path::Scalar;
    }
    for (Path p : {Path::Scalar, Path::Avx2, Path::Avx512}) {
        if (want == path_name(p)) {
            if (!path_available(p))
                throw std::invalid_argument("FLOEDEM_SIMD=" + want + ": this CPU does not support it");
            return p;
        }
    }
    throw std::invalid_argument("FLOEDEM_SIMD must be auto, scalar, avx2 or avx512, got '" + want + "'");
}

}  // namespace floedem
