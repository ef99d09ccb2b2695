#pragma once
/// \file Stress.hpp
/// Bulk stress of the fiber suspension in units of eta gamma_dot (docs/design.md section 4, points
/// 3 and 4; docs/rheology.md):
///   Sigma^h_ij = -(Re (pi/4) r_p^2 / V) sum_fibers sum_points F_i (X_j - X_c,j) w_p ds
///   Sigma^p_ij = -(Re (pi/4) r_p^2 / V) sum_pairs F_ab,i (X_c,a - X_c,b)_j
/// with F the force of the fiber on the fluid per unit length (FiberSet::coupling_force, the
/// fiber equation's unit rho (pi d^2/4) gamma_dot^2 L), w_p the trapezoidal weight (1/2 at the
/// ends) and F_ab the total force of fiber b on fiber a of one pair record (fiber force unit
/// times L), split into its contact and lubrication parts. The first line is the seed paper's
/// stresslet (its eq. for Sigma^f, with the (pi/4) the spreading uses); the second is the virial
/// of the net forces that fibers in contact exert on each other, which the moment about each
/// fiber's own centre misses. Their sum is the moment of the coupling forces about a fixed
/// origin, which the channel's momentum balance ties to the wall shear stress. With the
/// rotational coupling (fibers.rotational_coupling) each point also gives the fluid a torque N
/// (FiberSet::coupling_torque) as the rotlet (1/2) curl(N delta), whose first moment adds
///   -(Re / V) (-(1/2) eps_ijl N_l)
/// to Sigma^h: antisymmetric, and for a fiber free of net torque it cancels the antisymmetric
/// part of the force moment, so Sigma^h stays symmetric on average.
///
/// The pair part is a template on the pair record so that any record with the fields
/// `contact_force`, `lubrication_force` (Vec3) and `branch` (Vec3, X_c,a - X_c,b, minimum
/// image) works: interactions/PairForce.hpp provides the real one.

#include "core/Vec3.hpp"
#include "fibers/FiberSet.hpp"

#include <array>
#include <cstddef>

namespace fibershear {

/// A full (not necessarily symmetric) 3 x 3 tensor, c[i][j], in eta gamma_dot.
struct Tensor3 {
    std::array<std::array<double, 3>, 3> c{};

    double operator()(int i, int j) const { return c[i][j]; }
    double& operator()(int i, int j) { return c[i][j]; }
    Tensor3& operator+=(const Tensor3& o) {
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                c[i][j] += o.c[i][j];
            }
        }
        return *this;
    }
    double first_normal_difference() const { return c[0][0] - c[1][1]; }  ///< N1 = xx - yy
    double second_normal_difference() const { return c[1][1] - c[2][2]; } ///< N2 = yy - zz
};

inline Tensor3 operator+(Tensor3 a, const Tensor3& b) {
    return a += b;
}

/// Outer-product kernel: t_ij += w a_i b_j.
inline void add_outer(Tensor3& t, const Vec3& a, const Vec3& b, double w) {
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            t.c[i][j] += w * a[i] * b[j];
        }
    }
}

/// What converts force moments into bulk stress.
struct StressScales {
    double reynolds = 0.1; ///< Re = rho gamma_dot L^2 / eta
    double section = 0.0;  ///< (pi/4) r_p^2 (FiberParams::section())
    double volume = 1.0;   ///< V = Lx Ly Lz in L^3
    double box_x = 0.0;    ///< Lx, periodic: fiber points are unwrapped by minimum image; 0 = off
    double box_z = 0.0;    ///< Lz, periodic; 0 = off

    /// Prefactor Re (pi/4) r_p^2 / V that turns a force moment (fiber force unit times L^2)
    /// into stress in eta gamma_dot (docs/rheology.md derives it).
    double prefactor() const { return reynolds * section / volume; }
};

/// The parts of the fiber stress Sigma^f = hydrodynamic_moment + contact + lubrication.
struct BulkStress {
    Tensor3 hydrodynamic_moment; ///< Sigma^h: moment of the coupling forces about each centre
    Tensor3 contact;             ///< contact part of the pair virial
    Tensor3 lubrication;         ///< lubrication part of the pair virial

    Tensor3 fiber_total() const { return hydrodynamic_moment + contact + lubrication; }
};

/// The reported rheology of one output step (timeseries.csv columns), eta gamma_dot units.
struct StressSummary {
    double eta_r = 1.0;       ///< 1 + Sigma^f_xy
    double eta_hydro = 1.0;   ///< eta_r - eta_contact (solvent 1 + stresslet + lubrication)
    double eta_contact = 0.0; ///< Sigma^contact_xy
    double N1 = 0.0;          ///< Sigma^f_xx - Sigma^f_yy
    double N2 = 0.0;          ///< Sigma^f_yy - Sigma^f_zz
    double N1_contact = 0.0;
    double N2_contact = 0.0;
    double reynolds_stress = 0.0; ///< -Re <u'v'>, passed through from the fluid
};

/// Unwrapped position of point p of fiber f: point 0 as stored, later points by the minimum
/// image of each segment (segments are much shorter than the box).
Vec3 unwrapped_point(const FiberSet& fibers, int fiber, int point, const StressScales& scales);

/// Centre X_c of fiber f (trapezoidal mean of the unwrapped points, as FiberSet::center).
Vec3 unwrapped_center(const FiberSet& fibers, int fiber, const StressScales& scales);

/// Sigma^h_ij = -(Re (pi/4) r_p^2 / V) sum_f sum_p F_i (X_j - X_c,j) w_p ds from
/// fibers.coupling_force and fibers.position (seed paper, stresslet of Sigma^f; docs/design.md
/// section 4 point 3).
Tensor3 hydrodynamic_moment_stress(const FiberSet& fibers, const StressScales& scales);

/// Adds -(Re (pi/4) r_p^2 / V) F_ab (x) branch of every record to `stress.contact` and
/// `stress.lubrication` (docs/design.md section 4 point 3). Each record is one contact, counted
/// once.
template <class PairRange>
void add_pair_virial(BulkStress& stress, const PairRange& pairs, const StressScales& scales) {
    // Serial on purpose: 18 multiply-adds per record on output steps only, far below the cost
    // of the pair loop that produced the records, and the sum order stays fixed.
    const double w = -scales.prefactor();
    for (const auto& pair : pairs) {
        add_outer(stress.contact, pair.contact_force, pair.branch, w);
        add_outer(stress.lubrication, pair.lubrication_force, pair.branch, w);
    }
}

/// The whole fiber stress: hydrodynamic moment plus the pair virial.
template <class PairRange>
BulkStress bulk_stress(const FiberSet& fibers, const PairRange& pairs, const StressScales& scales) {
    BulkStress stress;
    stress.hydrodynamic_moment = hydrodynamic_moment_stress(fibers, scales);
    add_pair_virial(stress, pairs, scales);
    return stress;
}

/// eta_r, its parts and the normal stress differences (docs/design.md section 4 point 4).
/// `reynolds_stress` is -Re <u'v'> from the fluid, reported in its own column and not added to
/// eta_r.
StressSummary summarize_stress(const BulkStress& stress, double reynolds_stress);

} // namespace fibershear
