// The FFT-tridiagonal solver against the discrete operator it inverts: for random right-hand
// sides on a grid that is neither a cube nor a power of two, (a I - b Lap) phi - rhs must vanish
// to round-off. The solve is direct (exact eigenvalues of the 7-point operator), so the only
// error is round-off in the transforms and the Thomas sweeps: a few 1e-15 times the condition
// number of the y systems (dx^2-scaled, at most ~ (ny/pi)^2 ~ 50 here), far below 1e-10.

#include "fluid/Operators.hpp"
#include "fluid/SpectralSolver.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace fibershear;

namespace {

template <Location Loc> void fill_random(Field<Loc>& f, BoundaryKind kind, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    const int j0 = first_unknown(kind);
    const int j1 = kind == BoundaryKind::DirichletFace ? f.nj() - 1 : f.nj();
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = j0; j < j1; ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                f(i, j, k) = uniform(rng);
            }
        }
    }
}

/// max |(a - b Lap) phi - rhs| / max |rhs| over the unknowns.
template <Location Loc>
double relative_residual(BoundaryKind kind, double a, double b, double dx, const Field<Loc>& phi,
                         const Field<Loc>& rhs, Field<Loc>& work) {
    work.fill(0.0);
    apply_helmholtz(kind, a, b, dx, phi, work);
    const int j0 = first_unknown(kind);
    const int j1 = kind == BoundaryKind::DirichletFace ? phi.nj() - 1 : phi.nj();
    double residual = 0.0;
    double scale = 0.0;
    for (int k = 0; k < phi.nk(); ++k) {
        for (int j = j0; j < j1; ++j) {
            for (int i = 0; i < phi.ni(); ++i) {
                residual = std::max(residual, std::abs(work(i, j, k) - rhs(i, j, k)));
                scale = std::max(scale, std::abs(rhs(i, j, k)));
            }
        }
    }
    return residual / scale;
}

const StaggeredGrid grid(12, 20, 10, 0.1);
constexpr double helmholtz_b = 0.3 * 0.1 * 0.1; // dt/(2 Re) of order dx^2: stiff diffusion

} // namespace

TEST(SpectralSolver, ModifiedWavenumbersAreTheDiscreteEigenvalues) {
    SpectralSolver solver(grid);
    // n = 12: m = 6 is the Nyquist mode, -4/dx^2; m and n - m share sin^2.
    EXPECT_NEAR(solver.eigenvalues_x()[6], -400.0, 1e-10);
    EXPECT_NEAR(solver.eigenvalues_x()[3], solver.eigenvalues_x()[9], 1e-10);
    EXPECT_EQ(solver.eigenvalues_x()[0], 0.0);
}

TEST(SpectralSolver, PoissonNeumannResidual) {
    SpectralSolver solver(grid);
    CenterField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::NeumannCenter, 1);
    // The Neumann problem needs a zero-mean rhs: remove it.
    double mean = 0.0;
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 20; ++j)
            for (int i = 0; i < 12; ++i)
                mean += rhs(i, j, k);
    mean /= 12.0 * 20.0 * 10.0;
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 20; ++j)
            for (int i = 0; i < 12; ++i)
                rhs(i, j, k) -= mean;
    solver.solve(BoundaryKind::NeumannCenter, 0.0, -1.0, rhs, phi);
    EXPECT_LT(relative_residual(BoundaryKind::NeumannCenter, 0.0, -1.0, grid.dx(), phi, rhs, work),
              1e-10);
}

TEST(SpectralSolver, HelmholtzNeumannResidual) {
    SpectralSolver solver(grid);
    CenterField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::NeumannCenter, 2);
    solver.solve(BoundaryKind::NeumannCenter, 1.0, helmholtz_b, rhs, phi);
    EXPECT_LT(
        relative_residual(BoundaryKind::NeumannCenter, 1.0, helmholtz_b, grid.dx(), phi, rhs, work),
        1e-10);
}

TEST(SpectralSolver, HelmholtzDirichletGhostResidualWithMovingWalls) {
    SpectralSolver solver(grid);
    FaceXField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::DirichletGhost, 3);
    solver.solve(BoundaryKind::DirichletGhost, 1.0, helmholtz_b, rhs, phi, -1.0, 1.0);
    EXPECT_LT(relative_residual(BoundaryKind::DirichletGhost, 1.0, helmholtz_b, grid.dx(), phi, rhs,
                                work),
              1e-10);
    // The ghost really carries the wall value: the mean of ghost and first value is g.
    EXPECT_NEAR(0.5 * (phi(4, -1, 3) + phi(4, 0, 3)), -1.0, 1e-14);
    EXPECT_NEAR(0.5 * (phi(4, 20, 3) + phi(4, 19, 3)), 1.0, 1e-14);
}

TEST(SpectralSolver, PoissonDirichletGhostResidual) {
    SpectralSolver solver(grid);
    FaceZField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::DirichletGhost, 4);
    solver.solve(BoundaryKind::DirichletGhost, 0.0, -1.0, rhs, phi, 0.5, -0.25);
    EXPECT_LT(relative_residual(BoundaryKind::DirichletGhost, 0.0, -1.0, grid.dx(), phi, rhs, work),
              1e-10);
}

TEST(SpectralSolver, HelmholtzDirichletFaceResidual) {
    SpectralSolver solver(grid);
    FaceYField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::DirichletFace, 5);
    solver.solve(BoundaryKind::DirichletFace, 1.0, helmholtz_b, rhs, phi, 0.0, 0.0);
    EXPECT_LT(
        relative_residual(BoundaryKind::DirichletFace, 1.0, helmholtz_b, grid.dx(), phi, rhs, work),
        1e-10);
    EXPECT_EQ(phi(3, 0, 2), 0.0);
    EXPECT_EQ(phi(3, 20, 2), 0.0);
}

TEST(SpectralSolver, PoissonDirichletFaceResidualWithWallValues) {
    SpectralSolver solver(grid);
    FaceYField rhs(grid), phi(grid), work(grid);
    fill_random(rhs, BoundaryKind::DirichletFace, 6);
    solver.solve(BoundaryKind::DirichletFace, 0.0, -1.0, rhs, phi, 2.0, -3.0);
    EXPECT_LT(relative_residual(BoundaryKind::DirichletFace, 0.0, -1.0, grid.dx(), phi, rhs, work),
              1e-10);
}

TEST(SpectralSolver, ResidualIsRoundOffOnAnOddGrid) {
    // Odd counts exercise the halfcomplex layout without a Nyquist mode.
    const StaggeredGrid odd(9, 7, 15, 0.2);
    SpectralSolver solver(odd);
    FaceXField rhs(odd), phi(odd), work(odd);
    fill_random(rhs, BoundaryKind::DirichletGhost, 7);
    solver.solve(BoundaryKind::DirichletGhost, 1.0, 0.01, rhs, phi, 0.3, 0.7);
    EXPECT_LT(relative_residual(BoundaryKind::DirichletGhost, 1.0, 0.01, odd.dx(), phi, rhs, work),
              1e-10);
}

TEST(Operators, LaplacianOfAQuadraticIsExact) {
    // The 7-point Laplacian is exact for quadratics: Lap (x^2 + 2 y^2 - z^2) = 4, away from
    // the wall ghosts (interior j) and the periodic seams (interior i, k).
    FaceXField phi(grid), out(grid);
    for (int k = -1; k <= 10; ++k)
        for (int j = -1; j <= 20; ++j)
            for (int i = -1; i <= 12; ++i) {
                const double x = i * 0.1, y = (j + 0.5) * 0.1, z = (k + 0.5) * 0.1;
                phi(i, j, k) = x * x + 2.0 * y * y - z * z;
            }
    apply_laplacian(BoundaryKind::DirichletGhost, grid.dx(), phi, out);
    for (int k = 1; k < 9; ++k)
        for (int j = 1; j < 19; ++j)
            for (int i = 1; i < 11; ++i)
                EXPECT_NEAR(out(i, j, k), 4.0, 1e-10);
}
