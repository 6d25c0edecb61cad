// Instruction-set paths of the two hot loops: the pair loop (Contacts.h, eq. 3-8) and the disk
// update (Integrator.cc, eq. 1-2). The scalar path is the reference; the AVX2 and AVX-512 paths
// (SimdKernels.h, written once for any vector width and compiled twice: Simd_avx2.cc with
// -mavx2, Simd_avx512.cc with -mavx512f; picked at run time) do the same IEEE operations in
// the same order on every value (no fused multiply-add, no reassociation), so every path
// gives bitwise the same results.
//
// Fixed summation orders, the same on every path:
// - the force and torque on a disk: its pairs' contributions in list order (pairs sorted by
//   (i, j)), each pair adding its force to j and the negated force to i;
// - the stress sums of eq. (8): eight partial sums, pair k into partial k mod 8, combined as
//   ((p0 + p1) + (p2 + p3)) + ((p4 + p5) + (p6 + p7));
// - the kinetic energy: likewise over disks, disk i into partial i mod 8;
// - the energy balance of the elastic law (EnergySums): as the stress sums.
// On T threads (Threaded.h) every sum keeps this order: each thread adds its range's pair
// forces to the disks whose first listed pair lies in the range, and keeps the others
// (PairArgs::deferred) to be added after the earlier ranges' in list order; the pairs of
// threads 1 .. T-1 store their sums' terms (PairArgs::terms), which continue thread 0's
// partial sums pair by pair.
//
// This header is shared by the generic and the SIMD translation units, so it holds plain data
// only: an inline function compiled with -mavx512f could otherwise be picked by the linker for
// every caller.
#pragma once

#include <cstdint>

namespace floedem {

enum class Path : int { Scalar = 0, Avx2 = 1, Avx512 = 2 };

const char* path_name(Path p);
bool path_available(Path p);  // the CPU (and the OS) support it
// The path a phase runs on: the environment variable FLOEDEM_SIMD (scalar, avx2, avx512) if
// set and not "auto", else the widest available. std::invalid_argument for an unknown or
// unavailable name.
Path selected_path();

// The elastic law's per-contact energy terms of one step (Integrator.cc: the energy balance),
// eight partial sums each, before the constant factors: with delta = r_i + r_j - d the overlap,
// s = kn delta the spring force, un the separating speed, F the force on j and (dx, dy) the
// separation, f the tangential force and f* its value before the Coulomb cap (eq. 6, 7):
struct EnergySums {
    double spring[8];     // s delta (twice the normal spring energy)
    double dashpot[8];    // (s - fn) un: dissipation rate of the dashpot and the no-tension cut
    double virial_x[8];   // F_x dx, F_y dy: with the strain rates, the power of the strain
    double virial_y[8];
    double tangent2[8];   // f^2 (2 ks times the tangential spring energy)
    double slip[8];       // f (f* - f) (ks times the Coulomb slip dissipation of the step)
};

// What pairs of one thread's range give disks whose first listed pair lies in an earlier range
// (Threaded.h), in list order: row e (rows + 4 e, 32-byte aligned: fx, fy, torque, 0, as the
// pair adds it to f4) is disk disks[e]'s; n rows so far.
struct DeferredForces {
    double* rows;
    std::int32_t* disks;
    std::int64_t n;
};

// The pair loop's inputs and outputs (raw pointers into the State and the force array).
// Forces and torques are interleaved, four doubles per disk: f4[4 i ..] = fx, fy, torque, 0,
// so that one pair adds to each of its disks with one 256-bit add.
struct PairArgs {
    const double *x, *y, *vx, *vy, *w, *r;
    const std::int32_t *pi, *pj, *shx, *shy;
    double* ft;
    std::int8_t* fstate;
    double* f4;
    std::int64_t n_pairs;
    double lx, ly, ex, ey;
    double kv, pstar, kn, cn, mu, ks_dt;
    EnergySums* energy;       // the elastic law's energy sums; unused by viscous-plastic
    // Threaded.h: where deferred is set, the pairs are the range of the list that begins at
    // pair range_begin (the per-pair pointers above offset to it), and what a pair gives a
    // disk whose first listed pair lies before the range (first_pair[d] < range_begin) goes
    // to deferred, not into f4; where terms is set, each pair's terms of the sums go to
    // terms[c * term_stride + k] (c: TermRow, 64-byte aligned, term_stride a multiple of 8),
    // not into the partial sums. The SIMD paths take both or neither, as Threaded.h sets them.
    DeferredForces* deferred = nullptr;
    const std::int32_t* first_pair = nullptr;
    std::int64_t range_begin = 0;
    double* terms = nullptr;
    std::int64_t term_stride = 0;
    // the readings of ModelReading (Params.h) the pair loop takes: U_t without the strain rate
    // of space where ut_space is false; where fn_prev is set, each pair's normal force of the
    // step is stored there (zero where open), and with cap_previous eq. (7) caps against the
    // value stored there by the previous step. The SIMD paths leave a phase with either
    // reading to the scalar loop (the same bits on every path by construction).
    bool ut_space = true;
    bool cap_previous = false;
    double* fn_prev = nullptr;
};

// The sums' terms as PairArgs::terms holds them, one row of term_stride each: of eq. (8) the
// factors (r_i + r_j) fn, (r_i + r_j) f and the unit normal, of which each stress term is a
// product (formed again where the sums go on, as the pair loop forms it), and the terms of
// the elastic law's energy sums (EnergySums). Open pairs store zeros or terms that add zero.
enum TermRow : int {
    kReachFn, kReachF, kNx, kNy,                                         // eq. (8)
    kSpring, kDashpot, kVirialX, kVirialY, kTangent2, kSlip, kTermRows,  // EnergySums
};

// eq. (8) before division by the area: eight partial sums per component (see above).
struct PairSums {
    double sn_xx[8], sn_xy[8], sn_yy[8];
    double st_xx[8], st_xy[8], st_yx[8], st_yy[8];
    std::int64_t contacts, failing, chatter;
};

// The disk update's inputs and outputs.
struct DiskArgs {
    double *x, *y, *vx, *vy, *w, *disp_x, *disp_y;
    double* f4;  // forces and torques as in PairArgs: read, then zeroed for the next step
    const double *dt_m, *dt_i, *lim2, *half_m, *half_i;
    std::int64_t n;
    double dt, dex, dey, ax, ay, drag_dt;
    // where set, each disk's kinetic energy term goes to ke_out[i], not into DiskSums::ke
    double* ke_out = nullptr;
};

struct DiskSums {
    double ke[8];         // partial sums of the kinetic energy (see above)
    double disp2, speed2;  // largest squared displacement since the refresh, squared speed
};

// The entry points of a SIMD path. Each handles the leading multiple of 8 pairs (disks) and
// returns how many it did; the scalar code of the generic translation unit finishes the rest.
// The pair loop returns -1 on coincident centres; the disk update stops before the first
// block with a disk that moved too far (the scalar code then finds it).
// law: 0 viscous-plastic, 1 elastic (ForceLaw).
struct SimdLoops {
    std::int64_t (*pairs)(const PairArgs& a, int law, bool friction, PairSums& s);
    std::int64_t (*disks)(const DiskArgs& a, bool friction, bool drag, DiskSums& s);
    // Threaded.h: eq. (8)'s normal (tangential) partial sums out[0 .. 2] (out[0 .. 3]) continued
    // over pairs begin, begin + 1, ... (begin a multiple of 8) from the factors f of TermRow
    // kReachFn (kReachF) and the unit normal, each term formed as the pair loop forms it;
    // returns the end of the whole blocks of eight it did
    std::int64_t (*stress)(double* const* out, const double* f, const double* nx,
                           const double* ny, std::int64_t begin, std::int64_t end,
                           bool tangential);
};
// defined by Simd_avx2.cc and Simd_avx512.cc on x86-64, elsewhere by Paths.cc (never called)
extern const SimdLoops avx2_loops, avx512_loops;

}  // namespace floedem
