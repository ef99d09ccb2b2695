#include "rheology/Stress.hpp"

#include "core/Periodic.hpp"

#include <cmath>

namespace fibershear {

Vec3 unwrapped_point(const FiberSet& fibers, int fiber, int point, const StressScales& scales) {
    Vec3 x = fibers.position.get(fibers.index(fiber, 0));
    for (int p = 1; p <= point; ++p) {
        Vec3 d = fibers.position.get(fibers.index(fiber, p)) -
                 fibers.position.get(fibers.index(fiber, p - 1));
        d.x = minimum_image(d.x, scales.box_x);
        d.z = minimum_image(d.z, scales.box_z);
        x += d;
    }
    return x;
}

Vec3 unwrapped_center(const FiberSet& fibers, int fiber, const StressScales& scales) {
    const int np = fibers.points_per_fiber();
    Vec3 x = fibers.position.get(fibers.index(fiber, 0));
    Vec3 sum = 0.5 * x;
    for (int p = 1; p < np; ++p) {
        Vec3 d = fibers.position.get(fibers.index(fiber, p)) -
                 fibers.position.get(fibers.index(fiber, p - 1));
        d.x = minimum_image(d.x, scales.box_x);
        d.z = minimum_image(d.z, scales.box_z);
        x += d;
        sum += (p == np - 1 ? 0.5 : 1.0) * x;
    }
    return sum * fibers.segment_length();
}

Tensor3 hydrodynamic_moment_stress(const FiberSet& fibers, const StressScales& scales) {
    const int nf = fibers.count();
    const int np = fibers.points_per_fiber();
    const double ds = fibers.segment_length();
    // Nine scalars reduced over fibers (an array section reduction keeps this one loop).
    double acc[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const double inv_section = scales.section > 0.0 ? 1.0 / scales.section : 0.0;
#pragma omp parallel for reduction(+ : acc[:9]) schedule(static)
    for (int f = 0; f < nf; ++f) {
        const Vec3 center = unwrapped_center(fibers, f, scales);
        Tensor3 moment;
        Vec3 x = fibers.position.get(fibers.index(f, 0));
        for (int p = 0; p < np; ++p) {
            if (p > 0) {
                Vec3 d = fibers.position.get(fibers.index(f, p)) -
                         fibers.position.get(fibers.index(f, p - 1));
                d.x = minimum_image(d.x, scales.box_x);
                d.z = minimum_image(d.z, scales.box_z);
                x += d;
            }
            // Trapezoidal quadrature of the line integral over s: ds/2 at the free ends.
            const double w = (p == 0 || p == np - 1) ? 0.5 * ds : ds;
            add_outer(moment, fibers.coupling_force.get(fibers.index(f, p)), x - center, w);
            // The rotlet (1/2) curl(N delta) of the rotational coupling: first moment
            // int f_a x_b = -(1/2) eps_abl N_l, antisymmetric (N in section units here).
            const Vec3 n = fibers.coupling_torque.get(fibers.index(f, p)) * inv_section;
            moment.c[0][1] -= 0.5 * n.z;
            moment.c[1][0] += 0.5 * n.z;
            moment.c[1][2] -= 0.5 * n.x;
            moment.c[2][1] += 0.5 * n.x;
            moment.c[2][0] -= 0.5 * n.y;
            moment.c[0][2] += 0.5 * n.y;
        }
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                acc[3 * i + j] += moment.c[i][j];
            }
        }
    }
    Tensor3 stress;
    const double w = -scales.prefactor();
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            stress.c[i][j] = w * acc[3 * i + j];
        }
    }
    return stress;
}

StressSummary summarize_stress(const BulkStress& stress, double reynolds_stress) {
    const Tensor3 total = stress.fiber_total();
    StressSummary s;
    s.eta_r = 1.0 + total(0, 1);
    s.eta_contact = stress.contact(0, 1);
    s.eta_hydro = s.eta_r - s.eta_contact;
    s.N1 = total.first_normal_difference();
    s.N2 = total.second_normal_difference();
    s.N1_contact = stress.contact.first_normal_difference();
    s.N2_contact = stress.contact.second_normal_difference();
    s.reynolds_stress = reynolds_stress;
    return s;
}

} // namespace fibershear
