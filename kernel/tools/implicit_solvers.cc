// Eigen's sparse solvers against projected Gauss-Seidel on one implicit step's problem
// (docs/implicit.md): built and run by implicit_solvers.py, which writes the problem
// (A.mtx, q.txt, warm.txt) into the working directory.
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <Eigen/IterativeLinearSolvers>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <algorithm>
#include <cmath>
using SpMat = Eigen::SparseMatrix<double>;
using Vec = Eigen::VectorXd;
static double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
int main() {
    std::ifstream f("A.mtx"); std::string line; bool sym = false;
    std::getline(f, line); sym = line.find("symmetric") != std::string::npos;
    while (f.peek() == '%') std::getline(f, line);
    int n, m, nnz; f >> n >> m >> nnz;
    std::vector<Eigen::Triplet<double>> t;
    for (int k = 0; k < nnz; ++k) { int i, j; double v; f >> i >> j >> v; t.emplace_back(i-1, j-1, v); if (sym && i != j) t.emplace_back(j-1, i-1, v); }
    SpMat A(n, n); A.setFromTriplets(t.begin(), t.end());
    Vec q(n), w0(n);
    { std::ifstream g("q.txt"); for (int i = 0; i < n; ++i) g >> q[i]; }
    { std::ifstream g("warm.txt"); for (int i = 0; i < n; ++i) g >> w0[i]; }
    const double P = 0.00625, tol = 1e-3 * P;
    Vec diag = A.diagonal();
    SpMat Ar = A;  // CSC: column k = row k (symmetric)
    auto pgs = [&](Vec& F, double omega, int max_sweeps) {
        int s = 0; double res;
        do {
            res = 0;
            for (int k = 0; k < n; ++k) {
                double wk = q[k];
                for (SpMat::InnerIterator it(Ar, k); it; ++it) wk += it.value() * F[it.row()];
                const double g = F[k] - wk / diag[k];
                const double gp = std::min(P, std::max(0.0, g));
                res = std::max(res, std::abs(gp - F[k]));
                F[k] = std::min(P, std::max(0.0, F[k] + omega * (g - F[k])));
            }
            ++s;
        } while (res > tol && s < max_sweeps);
        return s;
    };
    // converged solution
    Vec Fx = w0; pgs(Fx, 1.4, 100000);
    { Vec F = w0; double t0 = now(); int s = 0; for (int r = 0; r < 50; ++r) { F = w0; s = pgs(F, 1.4, 1000); } double t1 = now();
      std::printf("PGS on assembled A (warm, omega 1.4, tol 1e-3 P*): %d sweeps, %.1f us per solve, %.2f us per sweep\n", s, (t1-t0)/50*1e6, (t1-t0)/50/s*1e6); }
    // active set of the solution: interior contacts
    std::vector<int> I; for (int k = 0; k < n; ++k) if (Fx[k] > 0 && Fx[k] < P) I.push_back(k);
    const int ni = I.size();
    std::vector<int> pos(n, -1); for (int a = 0; a < ni; ++a) pos[I[a]] = a;
    std::vector<Eigen::Triplet<double>> ti; Vec b(ni);
    for (int a = 0; a < ni; ++a) b[a] = -q[I[a]];
    for (int k = 0; k < A.outerSize(); ++k) for (SpMat::InnerIterator it(A, k); it; ++it) {
        int r = it.row(), c = it.col();
        if (pos[r] >= 0 && pos[c] >= 0) ti.emplace_back(pos[r], pos[c], it.value());
        else if (pos[r] >= 0 && Fx[c] >= P) b[pos[r]] -= it.value() * P;
    }
    SpMat AI(ni, ni); AI.setFromTriplets(ti.begin(), ti.end());
    std::printf("contacts %d, interior %d, at P* %d, zero %d\n", n, ni, (int)(Fx.array() >= P).count(), (int)(Fx.array() <= 0).count());
    {
        double t0 = now(); Eigen::SimplicialLDLT<SpMat> ldlt;
        for (int r = 0; r < 20; ++r) { ldlt.compute(AI); }
        double t1 = now(); Vec x; for (int r = 0; r < 20; ++r) x = ldlt.solve(b); double t2 = now();
        double err = 0; for (int a = 0; a < ni; ++a) err = std::max(err, std::abs(x[a] - Fx[I[a]]));
        std::printf("SimplicialLDLT of A_II (AMD): factor %.1f us, solve %.1f us; |F - F_pgs| %.2g P*\n", (t1-t0)/20*1e6, (t2-t1)/20*1e6, err / P);
        double t3 = now(); for (int r = 0; r < 20; ++r) { ldlt.analyzePattern(AI); } double t4 = now();
        for (int r = 0; r < 20; ++r) { ldlt.factorize(AI); } double t5 = now();
        std::printf("  of which analyzePattern %.1f us, factorize %.1f us\n", (t4-t3)/20*1e6, (t5-t4)/20*1e6);
    }
    {
        Eigen::SimplicialLDLT<SpMat> ldlt; double t0 = now(); for (int r = 0; r < 20; ++r) ldlt.compute(A); double t1 = now();
        std::printf("SimplicialLDLT of the whole A: %.1f us\n", (t1-t0)/20*1e6);
    }
    for (double rt : {1e-3, 1e-6}) {
        Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
        cg.setTolerance(rt); cg.compute(AI);
        Vec x0(ni); for (int a = 0; a < ni; ++a) x0[a] = w0[I[a]];
        double t0 = now(); Vec x; for (int r = 0; r < 20; ++r) x = cg.solveWithGuess(b, x0); double t1 = now();
        double err = 0; for (int a = 0; a < ni; ++a) err = std::max(err, std::abs(x[a] - Fx[I[a]]));
        std::printf("CG (Jacobi) on A_II, warm, rel tol %.0e: %ld iterations, %.1f us; |F - F_pgs| %.2g P*\n", rt, (long)cg.iterations(), (t1-t0)/20*1e6, err / P);
    }
}
