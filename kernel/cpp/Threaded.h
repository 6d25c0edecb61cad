// One phase on T threads with the bits of one thread (Params::threads): every floating-point
// sum keeps the order of Paths.h, so the state, the stresses and every other output are
// bitwise the same for any T.
//
// A step of the explicit scheme on T threads:
// 1. the pairs in T contiguous ranges (boundaries on blocks of eight, so a pair keeps its
//    lane k mod 8). A disk's force sum belongs to the range of its first listed pair: the
//    thread of that range adds its pairs' forces to the disk directly, in list order, as one
//    thread does, and no other thread writes there; a later range keeps what its pairs give
//    the disk (PairArgs::deferred), in list order. Thread 0 adds its pairs' terms of the
//    stress sums (and of the elastic law's energy sums) to the eight partial sums as one
//    thread does, the other threads store theirs per pair (PairArgs::terms: of the stress
//    sums the terms' factors, TermRow);
// 2. after a barrier: the partial sums continued over the stored terms pair by pair in list
//    order, one sum (of the stress, one part) a thread, by threads 1 .. T - 1, whose caches
//    hold them; over T contiguous ranges of disks, the kept forces added to their disks range
//    by range (so each disk's sum goes on in list order), then each range's disk update
//    (eq. 1-2); thread 0's disks add their kinetic energy to its partial sums, the others
//    store theirs per disk, which then continue the sums in disk order. The largest
//    displacement and speed are maxima (exact in any order).
// The ranges of pairs and of disks follow each thread's measured time per item (Ranges), so
// that the threads meet at once: a thread that stores its terms, or continues sums before its
// disks, gets fewer. No sum's order depends on where the boundaries lie.
// The implicit scheme's contact solve (Implicit.h) and the steps with a snapshot of the
// contacts run on one thread, and their disk update on T (step 2 without the kept forces).
//
// After an instability the phase reports the same step, disk and message for any T; the
// state it stopped in is not a result (the Python layer raises InstabilityError) and may
// differ past the bad pair or disk.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "Paths.h"
#include "State.h"

namespace floedem {

// T - 1 threads that wait for work, and the caller as thread 0: run(f) calls f(0) .. f(T - 1),
// one a thread, and returns once every call has. Waiting threads spin for a while (the steps
// come every few hundred microseconds), then sleep. With the environment variable
// FLOEDEM_THREADS_SERIAL=1 the caller makes the T calls one after the other (a measurement
// aid: the work of T threads on one core, free of the machine's other load; the same bits).
class Workers {
public:
    explicit Workers(int threads);
    ~Workers();
    Workers(const Workers&) = delete;
    Workers& operator=(const Workers&) = delete;
    int size() const { return size_; }

    template <class F>
    void run(F& f) {
        start(&f, [](void* obj, int t) { (*static_cast<F*>(obj))(t); });
    }

private:
    void start(void* obj, void (*call)(void*, int));
    void serve(int t);

    int size_;
    bool serial_ = false;
    void* obj_ = nullptr;
    void (*call_)(void*, int) = nullptr;
    std::atomic<std::uint64_t> generation_{0};
    std::atomic<int> pending_{0};
    std::atomic<bool> stop_{false};
    std::mutex mutex_;
    std::condition_variable wake_, done_;
    bool sleeping_ = false;  // the caller waits on done_ (under mutex_)
    std::vector<std::thread> threads_;
};

// The threads a phase of n disks runs on, of the `threads` asked for: at least
// kDisksPerThread disks a thread, as a step of fewer takes about as long as the threads take
// to meet (a few microseconds).
constexpr std::size_t kDisksPerThread = 256;
inline int threads_for(int threads, std::size_t n) {
    const std::size_t most = n / kDisksPerThread;
    return most < 2 ? 1 : (static_cast<std::size_t>(threads) < most ? threads : static_cast<int>(most));
}

// Contiguous ranges of items (pairs, disks), one a thread, their boundaries multiples of 8,
// sized by each thread's measured time per item (smoothed over steps: a preempted step weighs
// little), so that the threads finish together: a thread that does more per item, or has a
// fixed task besides, gets fewer. No sum's order depends on where the boundaries lie.
struct Ranges {
    explicit Ranges(int threads);
    void split(std::int64_t n);  // the boundaries for n items, from the costs
    void measured();            // the costs, from seconds (thread t's time on its range)
    std::vector<std::int64_t> edges;  // thread t's items: [edges[t], edges[t + 1])
    std::vector<double> cost, seconds;
};

// partial[k mod 8] += terms[k] for k = begin .. end - 1 in order, begin a multiple of 8
void continue_sums(double* partial, const double* terms, std::int64_t begin, std::int64_t end);

// The threads of one phase and their scratch.
class ThreadedLoops {
public:
    ThreadedLoops(int threads, Path path, std::size_t n_disks);
    int threads() const { return workers_.size(); }

    // After every refresh of the list (and before the first step).
    void list_changed(const State& s);

    // Step 1 and 2 of the explicit scheme (above). pair_range(a, sums) runs the pair loop over
    // a's pairs (false on coincident centres); disk_range(a, sums, finite) the disk update
    // over a's disks (the index in a of the first disk that moved too far, or -1). Fills ps
    // (thread 0's partial sums continued, every thread's counts) and ds, and bad (the first
    // bad disk, or -1, with its `finite`); false on coincident centres (then no disk moves).
    template <class PairRange, class DiskRange>
    bool step(const PairArgs& pa, PairSums& ps, const DiskArgs& da, DiskSums& ds,
              std::int64_t& bad, bool& finite, bool friction, bool elastic,
              PairRange& pair_range, DiskRange& disk_range);

    // Step 2 without the sums and the kept forces, for forces already in f4.
    template <class DiskRange>
    void disks(const DiskArgs& da, DiskSums& ds, std::int64_t& bad, bool& finite,
               DiskRange& disk_range) {
        run_disks(da, ds, bad, finite, disk_range, nullptr);
    }

private:
    // the sums of step 2 to continue over the stored terms: jobs (TermRow, continue_job)
    struct Continued {
        PairSums* ps;
        EnergySums* energy;
        const int* jobs;
        int n_jobs;
    };

    // step 2; with sums, the sums continued and the kept forces added first
    template <class DiskRange>
    void run_disks(const DiskArgs& da, DiskSums& ds, std::int64_t& bad, bool& finite,
                   DiskRange& disk_range, const Continued* sums);

    // the partial sums continued over the terms stored by ranges 1 .. T - 1, in list order:
    // job kReachFn the normal stress sums, kReachF the tangential ones, job c >= kSpring the
    // energy sum of row c
    void continue_job(const Continued& sums, int job) const;

    // the forces that ranges 1 .. T - 1 kept (PairArgs::deferred), added to disks d0 .. d1 - 1
    // range by range
    void add_deferred(double* f4, std::int64_t d0, std::int64_t d1) const;

    Workers workers_;
    decltype(SimdLoops::stress) stress_;  // the path's (continue_job)
    Ranges pairs_, disks_;
    std::vector<std::int32_t> first_pair_;  // disk d's first listed pair (n_pairs_ if none)
    std::int64_t n_pairs_ = 0, stride_ = 0;
    std::vector<double> terms_store_, ke_terms_;
    double* terms_ = nullptr;
    std::vector<PairSums> pair_sums_;
    std::vector<EnergySums> energy_;
    std::vector<DiskSums> disk_sums_;
    std::vector<std::int64_t> bad_;
    std::vector<char> ok_, finite_;
    // thread t's DeferredForces: room for both disks of every pair, left uninitialised, so
    // that only the pages of the rows kept are ever touched
    std::vector<std::unique_ptr<double[]>> deferred_rows_;
    std::vector<std::unique_ptr<std::int32_t[]>> deferred_disks_;
    std::size_t deferred_room_ = 0;
    std::vector<DeferredForces> deferred_;
};

template <class PairRange, class DiskRange>
bool ThreadedLoops::step(const PairArgs& pa, PairSums& ps, const DiskArgs& da, DiskSums& ds,
                         std::int64_t& bad, bool& finite, bool friction, bool elastic,
                         PairRange& pair_range, DiskRange& disk_range) {
    const int nt = threads();
    const std::int64_t np = pa.n_pairs;
    pairs_.split(np);
    auto pairs = [&](int t) {
        const auto start = std::chrono::steady_clock::now();
        const std::int64_t k0 = pairs_.edges[t], k1 = pairs_.edges[t + 1];
        PairArgs a = pa;
        a.pi += k0; a.pj += k0; a.shx += k0; a.shy += k0; a.ft += k0; a.fstate += k0;
        if (a.fn_prev) a.fn_prev += k0;  // the cap on the previous normal force (Paths.h)
        a.n_pairs = k1 - k0;
        PairSums& s = t == 0 ? ps : pair_sums_[t];
        if (t > 0) {
            s = PairSums{};
            a.terms = terms_ + k0;
            a.term_stride = stride_;
            a.energy = &energy_[t];
            deferred_[t].n = 0;
            a.deferred = &deferred_[t];
            a.first_pair = first_pair_.data();
            a.range_begin = k0;
        }
        ok_[t] = pair_range(a, s);
        pairs_.seconds[t] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    workers_.run(pairs);
    pairs_.measured();
    for (int t = 0; t < nt; ++t)
        if (!ok_[t]) return false;
    for (int t = 1; t < nt; ++t) {
        ps.contacts += pair_sums_[t].contacts;
        ps.failing += pair_sums_[t].failing;
        ps.chatter += pair_sums_[t].chatter;
    }
    // the sums to continue, one job a thread (continue_job)
    int jobs[kTermRows], n_jobs = 0;
    jobs[n_jobs++] = kReachFn;
    if (friction) jobs[n_jobs++] = kReachF;
    for (int c = kSpring; elastic && c < kTermRows; ++c)
        if (friction || (c != kTangent2 && c != kSlip)) jobs[n_jobs++] = c;
    const Continued sums{&ps, pa.energy, jobs, n_jobs};
    run_disks(da, ds, bad, finite, disk_range, &sums);
    return true;
}

template <class DiskRange>
void ThreadedLoops::run_disks(const DiskArgs& da, DiskSums& ds, std::int64_t& bad,
                              bool& finite, DiskRange& disk_range, const Continued* sums) {
    const int nt = threads();
    const std::int64_t n = da.n;
    disks_.split(n);
    auto disks = [&](int t) {
        const auto start = std::chrono::steady_clock::now();
        const std::int64_t d0 = disks_.edges[t], d1 = disks_.edges[t + 1];
        if (sums) {  // the threads that stored the terms continue them, thread 0 has more disks
            for (int m = t - 1; t > 0 && m < sums->n_jobs; m += nt - 1)
                continue_job(*sums, sums->jobs[m]);
            add_deferred(da.f4, d0, d1);
        }
        DiskArgs a = da;
        a.x += d0; a.y += d0; a.vx += d0; a.vy += d0; a.w += d0;
        a.disp_x += d0; a.disp_y += d0; a.f4 += 4 * d0;
        a.dt_m += d0; a.dt_i += d0; a.lim2 += d0; a.half_m += d0; a.half_i += d0;
        a.n = d1 - d0;
        DiskSums& s = t == 0 ? ds : disk_sums_[t];
        if (t > 0) {
            s = DiskSums{};
            a.ke_out = ke_terms_.data() + d0;
        }
        bool fin = true;
        const std::int64_t b = disk_range(a, s, fin);
        bad_[t] = b < 0 ? -1 : d0 + b;
        finite_[t] = fin;
        disks_.seconds[t] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    workers_.run(disks);
    disks_.measured();
    bad = -1;
    for (int t = 0; t < nt; ++t) {
        if (bad_[t] >= 0) {
            bad = bad_[t];
            finite = finite_[t];
            return;
        }
    }
    continue_sums(ds.ke, ke_terms_.data(), disks_.edges[1], n);
    for (int t = 1; t < nt; ++t) {
        ds.disp2 = ds.disp2 < disk_sums_[t].disp2 ? disk_sums_[t].disp2 : ds.disp2;
        ds.speed2 = ds.speed2 < disk_sums_[t].speed2 ? disk_sums_[t].speed2 : ds.speed2;
    }
}

}  // namespace floedem
