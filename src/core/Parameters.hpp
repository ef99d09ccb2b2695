#pragma once
/// \file Parameters.hpp
/// The validated input of a run, one struct per input-file section (DESIGN.md sections 2 and 6).
/// Every value is dimensionless: length L (fiber length), time 1/gamma_dot, velocity
/// gamma_dot L. The io module fills these from TOML and validates them; physics modules take
/// the section they need and never parse anything.

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace fibershear {

/// [flow]
struct FlowParams {
    double reynolds = 0.1;           ///< Re = rho gamma_dot L^2 / eta, > 0
    std::string initial = "couette"; ///< "couette" (linear profile) or "rest" (walls start at 0+)

    bool operator==(const FlowParams&) const = default;
};

/// [domain]
struct DomainParams {
    std::array<double, 3> size{2.0, 2.0, 2.0}; ///< Lx, Ly, Lz in L
    std::array<int, 3> cells{32, 32, 32};      ///< nx, ny, nz; dx = Lx/nx = Ly/ny = Lz/nz

    double spacing() const { return size[0] / cells[0]; }
    double volume() const { return size[0] * size[1] * size[2]; }

    bool operator==(const DomainParams&) const = default;
};

/// [time]
struct TimeParams {
    double dt = 1e-4;                         ///< time step in 1/gamma_dot
    double strain = 1.0;                      ///< total strain gamma_dot t
    std::optional<double> average_from;       ///< start of the averaging window; default strain/2

    double averaging_start() const { return average_from.value_or(0.5 * strain); }

    bool operator==(const TimeParams&) const = default;
};

/// One explicitly placed fiber ([[fibers.list]]).
struct FiberSpec {
    std::array<double, 3> center{};     ///< centre of mass in L
    std::array<double, 3> direction{};  ///< end-to-end direction (normalised on input)
    std::string shape = "straight";     ///< "straight" or "arc" (bent, for relaxation studies)
    double curvature = 0.0;             ///< arc curvature in 1/L when shape = "arc"

    bool operator==(const FiberSpec&) const = default;
};

/// [fibers]
struct FiberParams {
    double volume_fraction = 0.0;    ///< phi = n (pi/4) r_p^2 / V, in [0, 0.6)
    double aspect_ratio = 16.0;      ///< AR = L/d, r_p = 1/AR
    int points = 17;                 ///< N_p Lagrangian points per fiber, >= 3
    double bending_rigidity = 0.07;  ///< B~ = EI / (eta gamma_dot L^4)
    std::uint64_t seed = 1;          ///< random placement seed
    /// "lattice": nearly flow-aligned on a jittered lattice (reaches the paper's densest
    /// cases); "random": random sequential addition with directions within
    /// `orientation_spread` of x (a disordered start, jams at lower phi).
    std::string placement = "lattice";
    double orientation_spread = 0.5; ///< half-angle (rad) of the "random" directions' cone
    /// beta in [0, 0.75]: each segment's rotation is coupled to the fluid's local rotation
    /// (1/2) curl u as well as its points' velocities (rotlets; docs/fibers.md), the couple
    /// removing the share beta of the rotational slip per step. It gives the fiber a finite
    /// hydrodynamic thickness, so that it flips in Jeffery orbits; 0: a material line.
    double rotational_coupling = 0.5;
    std::vector<FiberSpec> list;     ///< explicit fibers; replaces random placement

    double slenderness() const { return 1.0 / aspect_ratio; } ///< r_p = d/L
    double diameter() const { return 1.0 / aspect_ratio; }    ///< d in L
    double segment_length() const { return 1.0 / (points - 1); } ///< ds in L
    /// Cross-section factor (pi/4) r_p^2 that multiplies forces in spreading and stress.
    double section() const { return 0.25 * std::numbers::pi / (aspect_ratio * aspect_ratio); }

    bool operator==(const FiberParams&) const = default;
};

/// The fiber-fluid coupling (docs/fibers.md, "Coupling schemes").
enum class CouplingScheme {
    implicit,        ///< "implicit": converged no-slip coupling, massless fibers (default)
    explicit_forcing ///< "explicit": the seed paper's direct forcing F = (U - U_ib) / dt
};

/// [coupling]
struct CouplingParams {
    CouplingScheme scheme = CouplingScheme::implicit;

    bool operator==(const CouplingParams&) const = default;
};

/// [contact]
struct ContactParams {
    double shear_rate = 10.0;          ///< Gamma = 6 pi eta d^2 gamma_dot / F0, > 0
    double roughness = 0.05;           ///< eps_r = h_r / d, in (0, 0.25)
    std::string friction = "load-dependent"; ///< "load-dependent" (Brizmer), "constant", "none"
    double friction_coefficient = 0.5; ///< mu when friction = "constant"
    bool paper_stiffness = false;      ///< contact.stiffness = "paper": F_n = F0 (|delta|/L)^1.5
    double stiffness = 100.0;          ///< K: F_n = K 6 pi eta d^2 gamma_dot (|delta|/h_r)^1.5
    double tangential_stiffness = 2.0 / 7.0; ///< k_t / k_n

    bool operator==(const ContactParams&) const = default;
};

/// [lubrication]
struct LubricationParams {
    bool enabled = true;
    std::string prefactors = "paper"; ///< "paper" (seed's formulas) or "theory" (DESIGN 4.9)

    bool operator==(const LubricationParams&) const = default;
};

/// [walls]: repulsive part of a Morse potential on fiber points near a wall
/// (docs/interactions.md: the defaults hold a point beyond 1.5 dx = 0.094 L, dx = L/16, under
/// loads up to about 10 eta gamma_dot L^2 per point, and are stable at dt = 1e-4).
struct WallParams {
    double strength = 0.01;    ///< D_e in eta gamma_dot L^3 (force eta gamma_dot L^2 times L)
    double range = 0.02;       ///< 1/beta in L
    double cutoff = 0.15;      ///< r_e in L: the force vanishes beyond this distance

    bool operator==(const WallParams&) const = default;
};

/// [output]
struct OutputParams {
    double every = 0.1;                  ///< time-series interval in strain
    bool trajectories = false;           ///< write trajectories.csv
    double snapshot_every = 0.0;         ///< fiber VTK snapshots, strain; 0 = off
    double flow_snapshot_every = 0.0;    ///< flow HDF5/XDMF snapshots, strain; 0 = off
    double checkpoint_every = 0.0;       ///< checkpoints, strain; 0 = off
    double checkpoint_wall = 30.0;       ///< checkpoints, wall-clock minutes; 0 = off

    bool operator==(const OutputParams&) const = default;
};

/// [limits]: thresholds that stop an unstable run (exit status 3).
struct LimitParams {
    double cfl = 0.5;          ///< max (|u|/dx + |v|/dy + |w|/dz) dt
    double max_stretch = 0.01; ///< max relative segment-length error
    double max_overlap = 0.5;  ///< max surface overlap -delta in d

    bool operator==(const LimitParams&) const = default;
};

/// The whole input of a run.
struct Parameters {
    FlowParams flow;
    DomainParams domain;
    TimeParams time;
    FiberParams fibers;
    CouplingParams coupling;
    ContactParams contact;
    LubricationParams lubrication;
    WallParams walls;
    OutputParams output;
    LimitParams limits;

    bool operator==(const Parameters&) const = default;
};

} // namespace fibershear
