#pragma once
/// \file Parameters.hpp
/// The validated input of a run, one struct per input-file section (docs/design.md sections 2
/// and 6). Every value is dimensionless: length L (fiber length), time 1/gamma_dot, velocity
/// gamma_dot L. The io module fills these from TOML and validates them; physics modules take
/// the section they need and never parse anything. A choice between named alternatives is an
/// enum, spelled in the input file as `Choices<Enum>::names` says.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

/// flow.initial: the linear Couette profile u = y - Ly/2, or fluid at rest with the walls
/// moving from t = 0+ (start-up flow).
enum class InitialFlow { couette, rest };
/// fibers.placement (docs/design.md section 4 point 10).
enum class FiberPlacement { lattice, random };
/// contact.friction: Brizmer's load-dependent mu, a constant mu, or frictionless.
enum class FrictionModel { load_dependent, constant, none };
/// contact.stiffness: a number K (rate-independent Hertz scale) or "paper" (the seed's literal
/// F_n = F0 (|delta|/L)^1.5), docs/design.md section 4 point 5.
enum class ContactStiffness { rate_independent, paper };
/// lubrication.prefactors (docs/design.md section 4 point 9).
enum class LubricationPrefactors { paper, theory };
/// coupling.scheme (docs/design.md section 4 point 11): the converged no-slip coupling, or the
/// seed paper's explicit direct forcing F = (U - U_ib)/dt.
enum class CouplingScheme { implicit, explicit_ };

/// The input-file spelling of every value of a choice enum, in declaration order.
template <typename Enum> struct Choices;
template <> struct Choices<InitialFlow> {
    static constexpr std::array<std::string_view, 2> names{"couette", "rest"};
};
template <> struct Choices<FiberPlacement> {
    static constexpr std::array<std::string_view, 2> names{"lattice", "random"};
};
template <> struct Choices<FrictionModel> {
    static constexpr std::array<std::string_view, 3> names{"load-dependent", "constant", "none"};
};
/// ContactStiffness::rate_independent is written as the number K itself, not as a word.
template <> struct Choices<ContactStiffness> {
    static constexpr std::array<std::string_view, 2> names{"number", "paper"};
};
template <> struct Choices<LubricationPrefactors> {
    static constexpr std::array<std::string_view, 2> names{"paper", "theory"};
};
template <> struct Choices<CouplingScheme> {
    static constexpr std::array<std::string_view, 2> names{"implicit", "explicit"};
};

/// The input-file spelling of `value` ("load-dependent" for FrictionModel::load_dependent).
template <typename Enum> constexpr std::string_view choice_name(Enum value) {
    return Choices<Enum>::names[static_cast<std::size_t>(value)];
}

/// [flow]
struct FlowParams {
    double reynolds = 0.1;                           ///< Re = rho gamma_dot L^2 / eta, > 0
    InitialFlow initial_flow = InitialFlow::couette; ///< flow.initial

    bool operator==(const FlowParams&) const = default;
};

/// [start]
struct StartParams {
    /// A warm start: the fluid, fibers and friction springs of another run's checkpoint (a run
    /// directory, its checkpoint directory, or one checkpoint file), instead of flow.initial
    /// and the fiber placement; "" (the default) starts from those.
    std::string from;

    bool operator==(const StartParams&) const = default;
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
    double dt = 1e-4;                   ///< time step in 1/gamma_dot
    double strain = 1.0;                ///< total strain gamma_dot t
    std::optional<double> average_from; ///< start of the averaging window; default strain/2

    double averaging_start() const { return average_from.value_or(0.5 * strain); }

    bool operator==(const TimeParams&) const = default;
};

/// One explicitly placed fiber ([[fibers.list]]).
struct FiberSpec {
    std::array<double, 3> center{};    ///< centre of mass in L
    std::array<double, 3> direction{}; ///< end-to-end direction (normalised on input)
    std::string shape = "straight";    ///< "straight" or "arc" (bent, for relaxation studies)
    double curvature = 0.0;            ///< arc curvature in 1/L when shape = "arc"

    bool operator==(const FiberSpec&) const = default;
};

/// [fibers]
struct FiberParams {
    double volume_fraction = 0.0;   ///< phi = n (pi/4) r_p^2 / V, in [0, 0.6)
    double aspect_ratio = 16.0;     ///< AR = L/d, r_p = 1/AR
    int points = 17;                ///< N_p Lagrangian points per fiber, >= 3
    double bending_rigidity = 0.07; ///< B~ = EI / (eta gamma_dot L^4)
    std::uint64_t seed = 1;         ///< random placement seed
    /// lattice: nearly flow-aligned on a jittered lattice (reaches the paper's densest
    /// cases); random: random sequential addition with directions within
    /// `orientation_spread` of x (a disordered start, jams at lower phi).
    FiberPlacement placement = FiberPlacement::lattice;
    double orientation_spread = 0.5; ///< half-angle (rad) of the "random" directions' cone
    /// beta in [0, 0.75]: each segment's rotation is coupled to the fluid's local rotation
    /// (1/2) curl u as well as its points' velocities (rotlets; docs/fibers.md), the couple
    /// removing the share beta of the rotational slip per step. It gives the fiber a finite
    /// hydrodynamic thickness, so that it flips in Jeffery orbits; 0: a material line.
    double rotational_coupling = 0.5;
    std::vector<FiberSpec> list; ///< explicit fibers; replaces random placement

    double slenderness() const { return 1.0 / aspect_ratio; }    ///< r_p = d/L
    double diameter() const { return 1.0 / aspect_ratio; }       ///< d in L
    double segment_length() const { return 1.0 / (points - 1); } ///< ds in L
    /// Cross-section factor (pi/4) r_p^2 that multiplies forces in spreading and stress.
    double section() const { return 0.25 * std::numbers::pi / (aspect_ratio * aspect_ratio); }
    /// The fiber count that makes `volume_fraction` in a box of `box_volume` (L^3): the
    /// nearest integer to phi V / ((pi/4) r_p^2).
    long count_for(double box_volume) const {
        return std::lround(volume_fraction * box_volume / section());
    }

    bool operator==(const FiberParams&) const = default;
};

/// [contact]
struct ContactParams {
    double shear_rate = 10.0; ///< Gamma = 6 pi eta d^2 gamma_dot / F0, > 0
    double load_scale = 1.0;  ///< c: F0 = c 6 pi eta d^2 gamma_dot / Gamma, > 0
    double roughness = 0.05;  ///< eps_r = h_r / d, in (0, 0.25)
    FrictionModel friction_law = FrictionModel::load_dependent; ///< contact.friction
    double friction_coefficient = 0.5;                          ///< mu when friction = "constant"
    ContactStiffness stiffness_law = ContactStiffness::rate_independent;
    double stiffness = 100.0; ///< K: F_n = K 6 pi eta d^2 gamma_dot (|delta|/h_r)^1.5
    double tangential_stiffness = 2.0 / 7.0; ///< k_t / k_n

    bool operator==(const ContactParams&) const = default;
};

/// [lubrication]
struct LubricationParams {
    bool enabled = true;
    LubricationPrefactors prefactor_set = LubricationPrefactors::paper; ///< lubrication.prefactors

    bool operator==(const LubricationParams&) const = default;
};

/// [walls]: repulsive part of a Morse potential on fiber points near a wall
/// (docs/interactions.md: the defaults hold a point beyond 1.5 dx = 0.094 L, dx = L/16, under
/// loads up to about 10 eta gamma_dot L^2 per point, and are stable at dt = 1e-4).
struct WallParams {
    double strength = 0.01; ///< D_e in eta gamma_dot L^3 (force eta gamma_dot L^2 times L)
    double range = 0.02;    ///< 1/beta in L
    double cutoff = 0.15;   ///< r_e in L: the force vanishes beyond this distance

    bool operator==(const WallParams&) const = default;
};

/// [output]
struct OutputParams {
    double every = 0.1;               ///< time-series interval in strain
    bool trajectories = false;        ///< write trajectories.csv
    double snapshot_every = 0.0;      ///< fiber VTK snapshots, strain; 0 = off
    double flow_snapshot_every = 0.0; ///< flow HDF5/XDMF snapshots, strain; 0 = off
    double checkpoint_every = 0.0;    ///< checkpoints, strain; 0 = off
    double checkpoint_wall = 30.0;    ///< checkpoints, wall-clock minutes; 0 = off

    bool operator==(const OutputParams&) const = default;
};

/// [coupling]: how the fibers and the fluid exchange forces.
struct CouplingParams {
    CouplingScheme scheme = CouplingScheme::implicit;
    /// Fiber sub-steps per flow step (implicit scheme): the fiber solve and the interactions
    /// advance by time.dt / substeps against the step's predicted flow (docs/fibers.md).
    int substeps = 1;

    bool operator==(const CouplingParams&) const = default;
};

/// [limits]: thresholds that stop an unstable run (exit status 3).
struct LimitParams {
    double cfl = 0.5;          ///< max (|u|/dx + |v|/dy + |w|/dz) dt
    double max_stretch = 0.01; ///< max relative segment-length error
    double max_overlap = 0.5;  ///< max surface overlap -delta in d
    /// max rms no-slip residual |U - J u| of the coupling, gamma_dot L (docs/fibers.md): the
    /// implicit coupling keeps it near 5e-4 in dense runs; a diverging coupling passes 1 long
    /// before the fibers leave the box (the explicit scheme's AR 10 blow-up: 0.1 at strain
    /// 0.8, 17 at 0.9).
    double max_slip = 1.0;

    bool operator==(const LimitParams&) const = default;
};

/// The whole input of a run.
struct Parameters {
    FlowParams flow;
    DomainParams domain;
    TimeParams time;
    FiberParams fibers;
    ContactParams contact;
    LubricationParams lubrication;
    CouplingParams coupling;
    WallParams walls;
    OutputParams output;
    LimitParams limits;
    StartParams start;

    bool operator==(const Parameters&) const = default;
};

} // namespace fibershear
