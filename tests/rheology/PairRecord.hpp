#pragma once
// The pair record the rheology functions read. Until interactions/PairForce.hpp lands, a local
// copy of its agreed layout (force of fiber b on fiber a, total, fiber force unit times L).
#if __has_include("interactions/PairForce.hpp")
#include "interactions/PairForce.hpp"
namespace rheology_test {
using PairForce = fibershear::PairForce;
}
#else
#include "core/Vec3.hpp"
namespace rheology_test {
struct PairForce {
    int fiber_a = 0, fiber_b = 0;
    fibershear::Vec3 contact_force, lubrication_force;
    fibershear::Vec3 branch; // X_c,a - X_c,b, minimum image
    double normal_force = 0.0, tangential_force = 0.0, mu = 0.0, overlap = 0.0;
    bool in_contact = false;
};
} // namespace rheology_test
#endif
