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

std::int64_t split(std::int64_t n, int parts, int t) {
    if (t >= parts) return n;
    return (n / parts * t + n % parts * t / parts) & ~std::int64_t(7);
}

void DiskPairs::build(const State& s, std::int32_t zero_row) {
    const std::size_t n = s.n(), np = s.n_pairs();
    // the rows of pair k: 2 k (what j gets) and 2 k + 1 (what i gets), PairArgs::fk
    std::vector<std::int32_t> count(n, 0);
    slots.assign(kGatherSlots * n, zero_row);
    more_start.assign(n + 1, 0);
    for (std::size_t k = 0; k < np; ++k)  // pass 1: the slots, and how many more
        for (int side = 0; side < 2; ++side) {
            const std::int32_t d = side ? s.pair_i[k] : s.pair_j[k];
            if (count[d] < kGatherSlots) slots[kGatherSlots * d + count[d]] = 2 * k + side;
            else ++more_start[d + 1];
            ++count[d];
        }
    for (std::size_t d = 0; d < n; ++d) more_start[d + 1] += more_start[d];
    more.resize(more_start[n]);
    if (more.empty()) return;
    std::vector<std::int64_t> fill(more_start.begin(), more_start.end() - 1);
    count.assign(n, 0);
    for (std::size_t k = 0; k < np; ++k)  // pass 2: the rest, in list order
        for (int side = 0; side < 2; ++side) {
            const std::int32_t d = side ? s.pair_i[k] : s.pair_j[k];
            if (count[d]++ >= kGatherSlots) more[fill[d]++] = 2 * k + side;
        }
}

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

void gather_forces_scalar(const GatherArgs& a) {
    for (std::int64_t d = a.begin; d < a.end; ++d) {
        const double r = a.r[d];
        double fx = 0.0, fy = 0.0, torque = 0.0;
        auto add = [&](std::int32_t row) {  // + row times (1, 1, -r), bit for bit
            const double* f = a.fk + 4 * std::int64_t(row);
            fx += f[0];
            fy += f[1];
            torque -= r * f[2];
        };
        for (int s = 0; s < kGatherSlots; ++s) add(a.slots[kGatherSlots * d + s]);
        for (std::int64_t e = a.more_start[d]; e < a.more_start[d + 1]; ++e) add(a.more[e]);
        double* out = a.f4 + 4 * d;
        out[0] = fx;
        out[1] = fy;
        out[2] = torque;
        out[3] = 0.0;
    }
}

ThreadedLoops::ThreadedLoops(int threads, Path path, std::size_t n_disks)
    : workers_(threads),
      gather_(path == Path::Avx512 ? avx512_loops.gather
              : path == Path::Avx2 ? avx2_loops.gather
                                   : gather_forces_scalar),
      pair_edges_(threads + 1, 0), pair_cost_(threads, 1.0), pair_seconds_(threads, 0.0),
      pair_sums_(threads), energy_(threads), disk_sums_(threads), bad_(threads), ok_(threads),
      finite_(threads) {
    ke_terms_.assign(n_disks, 0.0);
}

void ThreadedLoops::balance_pairs(std::int64_t n_pairs) {
    const int nt = threads();
    double total = 0.0;
    for (int t = 0; t < nt; ++t) total += 1.0 / pair_cost_[t];
    double before = 0.0;  // the share of the threads before t
    pair_edges_[0] = 0;
    for (int t = 1; t < nt; ++t) {
        before += 1.0 / pair_cost_[t - 1] / total;
        const std::int64_t edge = static_cast<std::int64_t>(before * static_cast<double>(n_pairs)) &
                                  ~std::int64_t(7);
        pair_edges_[t] = edge < pair_edges_[t - 1] ? pair_edges_[t - 1] : (edge > n_pairs ? n_pairs : edge);
    }
    pair_edges_[nt] = n_pairs;
}

void ThreadedLoops::list_changed(const State& s) {
    n_pairs_ = static_cast<std::int64_t>(s.n_pairs());
    if (n_pairs_ >= (std::int64_t(1) << 30))
        throw std::length_error("more than 2^30 listed pairs for the threaded pair loop");
    adj_.build(s, static_cast<std::int32_t>(2 * n_pairs_));  // the row after the last pair's
    r_ = s.radius.data();
    stride_ = (n_pairs_ + 7) & ~std::int64_t(7);
    fk_ = align64(fk_store_, 8 * static_cast<std::size_t>(n_pairs_) + 4);
    for (int c = 0; c < 4; ++c) fk_[8 * n_pairs_ + c] = 0.0;  // the row of zeros
    terms_ = align64(terms_store_, kSumTerms * static_cast<std::size_t>(stride_));
}

}  // namespace floedem
