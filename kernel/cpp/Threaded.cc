#include "Threaded.h"

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace floedem {

namespace {

// how long a waiting thread spins before it sleeps: about the serial part of a step on an idle
// machine; short, so that a machine with more threads than cores loses little to spinning
constexpr auto kSpin = std::chrono::microseconds(50);

inline void relax() {
#if defined(__x86_64__)
    _mm_pause();
#endif
}

template <class T>
T* align64(std::vector<T>& v, std::size_t n) {  // n elements on a 64-byte boundary
    if (v.size() < n + 64 / sizeof(T)) v.resize(n + 64 / sizeof(T));
    const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(v.data());
    return reinterpret_cast<T*>((p + 63) & ~std::uintptr_t(63));
}

}  // namespace

Workers::Workers(int threads) : size_(threads) {
    if (threads < 1) throw std::invalid_argument("threads must be at least 1");
    const char* serial = std::getenv("FLOEDEM_THREADS_SERIAL");
    serial_ = serial && std::string(serial) == "1";
    if (serial_) return;
    threads_.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) threads_.emplace_back([this, t] { serve(t); });
}

Workers::~Workers() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_.store(true, std::memory_order_relaxed);
        generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
}

void Workers::start(void* obj, void (*call)(void*, int)) {
    if (serial_) {
        for (int t = 0; t < size_; ++t) call(obj, t);
        return;
    }
    obj_ = obj;
    call_ = call;
    pending_.store(size_ - 1, std::memory_order_relaxed);
    {
        std::lock_guard<std::mutex> lock(mutex_);
        generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    call(obj, 0);
    const auto t0 = std::chrono::steady_clock::now();
    for (unsigned i = 0; pending_.load(std::memory_order_acquire) != 0; ++i) {
        if ((i & 63) != 63 || std::chrono::steady_clock::now() - t0 < kSpin) {
            relax();
            continue;
        }
        std::unique_lock<std::mutex> lock(mutex_);
        sleeping_ = true;
        done_.wait(lock, [&] { return pending_.load(std::memory_order_acquire) == 0; });
        sleeping_ = false;
    }
}

void Workers::serve(int t) {
    std::uint64_t seen = 0;
    for (;;) {
        std::uint64_t g;
        auto t0 = std::chrono::steady_clock::now();
        for (unsigned i = 0; (g = generation_.load(std::memory_order_acquire)) == seen; ++i) {
            if ((i & 63) != 63 || std::chrono::steady_clock::now() - t0 < kSpin) {
                relax();
                continue;
            }
            std::unique_lock<std::mutex> lock(mutex_);
            wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
        }
        seen = g;
        if (stop_.load(std::memory_order_relaxed)) return;
        call_(obj_, t);
        if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {  // the last: wake the caller
            std::lock_guard<std::mutex> lock(mutex_);
            if (sleeping_) done_.notify_one();
        }
    }
}

Ranges::Ranges(int threads) : edges(threads + 1, 0), cost(threads, 1.0), seconds(threads, 0.0) {}

void Ranges::split(std::int64_t n) {
    const int nt = static_cast<int>(cost.size());
    double total = 0.0;
    for (int t = 0; t < nt; ++t) total += 1.0 / cost[t];
    double before = 0.0;  // the share of the threads before t
    for (int t = 1; t < nt; ++t) {
        before += 1.0 / cost[t - 1] / total;
        const std::int64_t edge = static_cast<std::int64_t>(before * static_cast<double>(n)) &
                                  ~std::int64_t(7);
        edges[t] = edge < edges[t - 1] ? edges[t - 1] : (edge > n ? n : edge);
    }
    edges[nt] = n;
}

void Ranges::measured() {
    for (std::size_t t = 0; t < cost.size(); ++t) {
        const std::int64_t count = edges[t + 1] - edges[t];
        if (count > 0) cost[t] = 0.8 * cost[t] + 0.2 * seconds[t] / static_cast<double>(count);
    }
}

namespace {

// eq. (8)'s normal (tangential) partial sums continued over pairs begin .. end - 1 from their
// factors f = (r_i + r_j) fn ((r_i + r_j) f) and the unit normal, each term formed as the pair
// loops form it (t = (-n_y, n_x)); eight pairs at a time, each lane's sum in its own register
template <bool Tangential>
std::int64_t continue_stress(double* const* out, const double* f, const double* nx,
                             const double* ny, std::int64_t begin, std::int64_t end) {
    constexpr int C = Tangential ? 4 : 3;
    double p[C][8];
    for (int c = 0; c < C; ++c)
        for (int l = 0; l < 8; ++l) p[c][l] = out[c][l];
    auto add = [&](std::int64_t k, int l) {
        const double a = f[k] * nx[k], b = f[k] * ny[k];
        if constexpr (Tangential) {
            p[0][l] += a * -ny[k];
            p[1][l] += a * nx[k];
            p[2][l] += b * -ny[k];
            p[3][l] += b * nx[k];
        } else {
            p[0][l] += a * nx[k];
            p[1][l] += a * ny[k];
            p[2][l] += b * ny[k];
        }
    };
    std::int64_t k = begin;
    for (; k + 8 <= end; k += 8)
        for (int l = 0; l < 8; ++l) add(k + l, l);
    for (; k < end; ++k) add(k, static_cast<int>(k & 7));
    for (int c = 0; c < C; ++c)
        for (int l = 0; l < 8; ++l) out[c][l] = p[c][l];
    return end;
}

std::int64_t stress_scalar(double* const* out, const double* f, const double* nx,
                           const double* ny, std::int64_t begin, std::int64_t end, bool tangential) {
    return tangential ? continue_stress<true>(out, f, nx, ny, begin, end)
                      : continue_stress<false>(out, f, nx, ny, begin, end);
}

}  // namespace

void continue_sums(double* partial, const double* terms, std::int64_t begin, std::int64_t end) {
    double p[8];
    for (int l = 0; l < 8; ++l) p[l] = partial[l];
    std::int64_t k = begin;
    for (; k < end && (k & 7) != 0; ++k) p[k & 7] += terms[k];
    for (; k + 8 <= end; k += 8)
        for (int l = 0; l < 8; ++l) p[l] += terms[k + l];
    for (; k < end; ++k) p[k & 7] += terms[k];
    for (int l = 0; l < 8; ++l) partial[l] = p[l];
}

ThreadedLoops::ThreadedLoops(int threads, Path path, std::size_t n_disks)
    : workers_(threads),
      stress_(path == Path::Avx512 ? avx512_loops.stress
              : path == Path::Avx2 ? avx2_loops.stress
                                   : stress_scalar),
      pairs_(threads), disks_(threads), pair_sums_(threads), energy_(threads), disk_sums_(threads),
      bad_(threads), ok_(threads), finite_(threads), deferred_rows_(threads),
      deferred_disks_(threads), deferred_(threads, DeferredForces{nullptr, nullptr, 0}) {
    ke_terms_.assign(n_disks, 0.0);
}

void ThreadedLoops::list_changed(const State& s) {
    n_pairs_ = static_cast<std::int64_t>(s.n_pairs());
    if (n_pairs_ >= (std::int64_t(1) << 30))
        throw std::length_error("more than 2^30 listed pairs for the threaded pair loop");
    const std::size_t np = static_cast<std::size_t>(n_pairs_);
    first_pair_.assign(s.n(), static_cast<std::int32_t>(n_pairs_));
    for (std::size_t k = np; k-- > 0;) {
        first_pair_[s.pair_i[k]] = static_cast<std::int32_t>(k);
        first_pair_[s.pair_j[k]] = static_cast<std::int32_t>(k);
    }
    stride_ = (n_pairs_ + 7) & ~std::int64_t(7);
    terms_ = align64(terms_store_, kTermRows * static_cast<std::size_t>(stride_));
    if (deferred_room_ < 2 * np) {
        deferred_room_ = 2 * np;
        for (int t = 1; t < threads(); ++t) {
            deferred_rows_[t].reset(new double[4 * deferred_room_ + 4]);  // + 32-byte alignment
            deferred_disks_[t].reset(new std::int32_t[deferred_room_]);
            const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(deferred_rows_[t].get());
            deferred_[t].rows = reinterpret_cast<double*>((p + 31) & ~std::uintptr_t(31));
            deferred_[t].disks = deferred_disks_[t].get();
        }
    }
}

void ThreadedLoops::continue_job(const Continued& sums, int job) const {
    const std::int64_t begin = pairs_.edges[1], end = n_pairs_;  // a multiple of 8, the last
    const double* row = terms_ + job * stride_;
    if (job >= kSpring) {
        EnergySums& e = *sums.energy;
        double* energy[] = {e.spring, e.dashpot, e.virial_x, e.virial_y, e.tangent2, e.slip};
        continue_sums(energy[job - kSpring], row, begin, end);
        return;
    }
    const double *nx = terms_ + kNx * stride_, *ny = terms_ + kNy * stride_;
    PairSums& s = *sums.ps;
    double* const normal[] = {s.sn_xx, s.sn_xy, s.sn_yy};
    double* const tangential[] = {s.st_xx, s.st_xy, s.st_yx, s.st_yy};
    const bool t = job == kReachF;
    double* const* out = t ? tangential : normal;
    const std::int64_t done = stress_(out, row, nx, ny, begin, end, t);  // then the last pairs
    stress_scalar(out, row, nx, ny, done, end, t);
}

void ThreadedLoops::add_deferred(double* f4, std::int64_t d0, std::int64_t d1) const {
    for (int t = 1; t < threads(); ++t) {
        const DeferredForces& df = deferred_[t];
        for (std::int64_t e = 0; e < df.n; ++e) {
            const std::int32_t d = df.disks[e];
            if (d < d0 || d >= d1) continue;
            for (int c = 0; c < 3; ++c) f4[4 * d + c] += df.rows[4 * e + c];
        }
    }
}

}  // namespace floedem
