#pragma once
/// \file Interactions.hpp
/// Fiber-fiber interactions (lubrication correction, Hertz contact, Coulomb friction with a
/// Cundall-Strack spring) and fiber-wall repulsion (Morse), docs/design.md section 3 and
/// section 4 points 5, 6, 9; the laws are in ForceLaws.hpp, the units and choices in
/// docs/interactions.md.
///
/// One step: neighbour list (cell list over segments; with a skin, a Verlet list of the pairs
/// within range + skin, kept until a point has moved by half the skin) -> branch-free distance
/// of every listed pair, the exact closest points of those within range -> keep one contact
/// per local minimum of the distance between two fibers -> forces per contact (in parallel,
/// into per-contact slots) -> added to the points in a fixed order (so the result does not
/// depend on the thread count) -> wall forces per point.

#include "core/Parameters.hpp"
#include "fibers/FiberSet.hpp"
#include "interactions/CellList.hpp"
#include "interactions/ForceLaws.hpp"
#include "interactions/PairForce.hpp"

#include <array>
#include <span>
#include <utility>
#include <vector>

namespace fibershear {

/// Per-step diagnostics of the interactions (docs/design.md section 4 point 6, section 6).
struct InteractionDiagnostics {
    double mu_avg = 0.0;         ///< mean mu over the active contacts (0 if none)
    double friction_ratio = 0.0; ///< sum |F_t| / sum |F_n| over the contacts (0 if none)
    /// sum mu |F_n| / sum |F_n| over the contacts: the friction they could carry, weighted by
    /// load as friction_ratio is (0 if none); friction_ratio / mu_load is how much of it they do.
    double mu_load = 0.0;
    /// Share of the contacts whose |F_t| is at the Coulomb limit mu |F_n| (sliding), the others
    /// held by their friction spring (sticking); 0 without contacts or without friction.
    double sliding_fraction = 0.0;
    double contacts_per_fiber = 0.0; ///< 2 x contacts / fibers
    double max_overlap = 0.0;        ///< largest -delta / d over the contacts (0 if none)
    int contacts = 0;                ///< pairs with delta < 0
    int pairs = 0;                   ///< interacting pairs (contact or lubrication)
    double min_wall_distance = 0.0;  ///< smallest distance of a fiber point to a wall, L
};

/// The friction spring of one contact, kept from step to step while the contact lasts: a
/// plain record so that checkpoints can write and read it. Key: (fiber_a, fiber_b, location).
struct ContactRecord {
    int fiber_a = 0; ///< fiber_a <= fiber_b
    int fiber_b = 0;
    double location_a = 0.0; ///< arclength of the contact point on fiber a, in [0, 1] L
    double location_b = 0.0; ///< arclength of the contact point on fiber b, in [0, 1] L
    Vec3 spring;             ///< tangential displacement xi (L); F_t on a = -k_t xi
};

/// The ranks of a run that every hold every fiber (docs/scaling.md, "Fibers across ranks"), as
/// the interactions need them to share the distances of the listed pairs: each rank evaluates
/// its run of the pair list and every rank gets every rank's results. No MPI here: the
/// simulation implements it over its RunRanks. Every function but rank and size is
/// collective: every rank calls it, in the same order.
class PairRanks {
  public:
    PairRanks() = default;
    virtual ~PairRanks() = default;
    PairRanks(const PairRanks&) = delete;
    PairRanks& operator=(const PairRanks&) = delete;

    virtual int rank() const = 0;
    virtual int size() const = 0;
    /// Every rank's `values`, one after the other in rank order, into `all` on every rank:
    /// counts[r] is rank r's count, known to every rank (values.size() == counts[rank()]).
    /// `all` is resized to their sum; no allocation once it has grown.
    virtual void all_gather(std::span<const double> values, std::span<const int> counts,
                            std::vector<double>& all) const = 0;
};

/// The Verlet skin of a run's neighbour list in fiber diameters (Suspension; the benchmarks
/// that do what a run does): d/4. In the studies' sheared states it costs 4-9 % less in the
/// interactions than d/2 (fewer listed pairs for a few more rebuilds; docs/performance.md,
/// "Rebuild frequency and cost"); the forces are the same bits with any skin.
inline constexpr double run_skin_diameters = 0.25;

/// The interactions of one run. Allocates in the constructor and while the number of pairs
/// grows; no allocation in steady state.
class Interactions {
  public:
    /// params: the run's input (flow.reynolds, fibers, contact, lubrication, walls);
    /// box: Lx, Ly, Lz in L (walls at y = 0 and y = Ly, periodic in x and z); skin: Verlet
    /// skin of the neighbour list in L (0: rebuild every step; a run's is run_skin_diameters
    /// d; the list is kept while every point's displacement beyond the walls' Couette drift
    /// stays under half of it).
    Interactions(const Parameters& params, std::array<double, 3> box, double skin = 0.0);

    /// ADD the interaction forces per unit length (fiber unit rho (pi d^2/4) gamma_dot^2 L) to
    /// fibers.interaction_force (the caller zeroes it). Friction springs advance by dt.
    /// `predicted_velocity` (optional, [3 x total_points], gamma_dot L): the velocity the points
    /// would have at the new time level without lubrication; the lubrication is implicit in
    /// it (docs/interactions.md). Without it fibers.velocity is used.
    void compute(FiberSet& fibers, double dt, const PointArrays* predicted_velocity = nullptr);
    /// The mass that a point's velocity answers a force with within one step, per point of a
    /// fiber (N_p values, fiber units: length share times mass per length), for the implicit
    /// lubrication. Default: the fiber's own length shares (ds, ds/2 at the ends). The implicit
    /// coupling sets its local fluid mass (docs/fibers.md), since its massless fibers move
    /// only as the fluid lets them.
    void set_point_mass(std::vector<double> mass) { m_point_mass = std::move(mass); }
    /// Shares the distance evaluation of the listed pairs over `ranks` (nullptr: none), whose
    /// every rank holds every fiber in the same state: rank r of P evaluates the r-th of P
    /// contiguous runs of blocks of the pair list (the cell list's at a rebuild, the Verlet
    /// list's between), and the pairs within range and, at a rebuild, the new list's entries
    /// are all-gathered in rank order. The candidates then come in the serial order (the
    /// blocks' order), the list is sorted by its unique key, and every later stage runs on
    /// every rank as in a serial run: the forces, springs and diagnostics are the serial ones
    /// bit for bit. Collective from then on: every rank calls compute() in the same order.
    void share_pairs(const PairRanks* ranks) { m_pair_ranks = ranks; }

    /// The interacting pairs of the last compute(), sorted by (fiber_a, fiber_b, location).
    const std::vector<PairForce>& pairs() const { return m_pairs; }
    InteractionDiagnostics diagnostics() const;

    /// Friction springs of the active contacts (for checkpoints), sorted by fiber pair.
    const std::vector<ContactRecord>& contact_history() const { return m_history; }
    void set_contact_history(std::vector<ContactRecord> history);

    const HertzNormalLaw& normal_law() const { return m_normal; }
    const TangentialSpringLaw& tangential_law() const { return m_tangential; }
    const FrictionLaw& friction_law() const { return m_friction; }
    const LubricationLaw& lubrication_law() const { return m_lubrication; }
    const WallLaw& wall_law() const { return m_wall; }
    /// Axis distance d + d/4 below which a pair of segments interacts, L.
    double interaction_range() const { return m_range; }
    const CellList& cell_list() const { return m_cells; }
    /// Whether the last compute() rebuilt the neighbour list (cell list and Verlet list).
    bool rebuilt() const { return m_rebuilt; }
    /// Number of neighbour-list rebuilds so far (the first compute() included).
    long rebuilds() const { return m_rebuilds; }
    /// Number of segment pairs compute() evaluates between rebuilds: with a skin, the cell-list
    /// pairs whose segments were within interaction_range() + skin at the last rebuild; without
    /// one (or in a box too small for it), all cell-list pairs.
    std::size_t neighbour_pair_count() const {
        return m_verlet_active ? m_verlet.size() : m_cells.pairs().size();
    }

  private:
    /// A segment pair after the closest-point kernel.
    struct Candidate {
        int fiber_a = 0, fiber_b = 0, segment_a = 0, segment_b = 0;
        double s = 0.0, t = 0.0, distance = 0.0, sin_angle = 0.0, overlap = 0.0;
        bool parallel = false;
        Vec3 separation; ///< P_a - P_b with b's minimum image
        Vec3 shift;      ///< minimum-image shift added to fiber b's points
    };
    /// Where a contact's force goes: the two points of each segment and their weights.
    struct Split {
        std::size_t a0 = 0, a1 = 0, b0 = 0, b1 = 0;
        double s = 0.0, t = 0.0;
        Vec3 normal;          ///< unit normal, from b to a
        double damping = 0.0; ///< lubrication coefficient C (total force per hdot)
        Vec3 force;           ///< total force on a (b gets -force)
    };

    /// Segment pairs as structure of arrays: the first point of each segment and the
    /// minimum-image shift added to b's points (x, z; fixed between rebuilds).
    struct NeighbourList {
        std::vector<int> point_a, point_b;
        std::vector<double> shift_x, shift_z;
        std::size_t size() const { return point_a.size(); }
        void clear();
        void push(int a, int b, double sx, double sz);
        void append(const NeighbourList& other);
    };

    /// One pair of the Verlet list while it is sorted at a rebuild.
    struct ListEntry {
        int fiber_b = 0;
        int point_a = 0, point_b = 0;
        double shift_x = 0.0, shift_z = 0.0;
    };

    bool update_neighbours(const FiberSet& fibers);
    /// The margin of the branch-free distance's early rejection above the range (far above the
    /// round-off of the two distance kernels), in L.
    double pair_margin() const { return 1e-3 * m_diameter; }
    /// Every rank's candidates (and with `list` its new Verlet list entries) from its run of
    /// blocks, in rank order, on every rank (share_pairs).
    void gather_shared_pairs(bool list);
    void sort_verlet_list(const FiberSet& fibers);
    void evaluate_candidates(const FiberSet& fibers, bool rebuilt);
    bool evaluate_pair(const FiberSet& fibers, int point_a, int point_b, const Vec3& shift,
                       Candidate& out) const;
    void select_contacts();
    void match_history(double ds);
    void evaluate_contacts(const FiberSet& fibers, const PointArrays& lub_velocity, double dt);
    void add_to_points(FiberSet& fibers) const;
    void add_wall_forces(FiberSet& fibers);

    std::array<double, 3> m_box;
    double m_diameter;
    double m_roughness;
    std::vector<double> m_point_mass; ///< per point of a fiber; empty: the length shares
    double m_range;
    HertzNormalLaw m_normal;
    TangentialSpringLaw m_tangential;
    FrictionLaw m_friction;
    LubricationLaw m_lubrication;
    WallLaw m_wall;
    CellList m_cells;
    double m_skin;

    // Verlet list over the cell list (docs/interactions.md, "One step").
    NeighbourList m_verlet;
    bool m_verlet_active = false; ///< m_verlet is the list (else all cell-list pairs)
    bool m_rebuilt = false;
    std::vector<double> m_built_x, m_built_y, m_built_z; ///< point positions at the rebuild
    double m_since_rebuild = 0.0; ///< the time the points have moved since the rebuild
    long m_rebuilds = 0;
    std::vector<NeighbourList> m_thread_verlet;
    std::vector<std::size_t> m_fiber_offset; ///< counting sort of the list by fiber a
    std::vector<ListEntry> m_list_entries;   ///< the list while it is sorted
    /// Per point: 1 if it starts a segment that is not its fiber's last (whose far node is
    /// the next segment's start).
    std::vector<unsigned char> m_inner_segment;
    std::vector<unsigned char> m_first_point; ///< per point: 1 if it is its fiber's first
    int m_inner_points_per_fiber = 0;
    std::vector<std::vector<Candidate>> m_thread_candidates;

    std::vector<Candidate> m_candidates; ///< the segment pairs at a local minimum within range
    std::vector<int> m_selected;         ///< indices into m_candidates, one per contact
    std::vector<int> m_matched;          ///< per contact: index into m_history or -1
    std::vector<Vec3> m_centers;
    std::vector<PairForce> m_pairs;
    std::vector<Split> m_splits;
    std::vector<double> m_point_damping; ///< Lambda_p per point, for implicit lubrication
    std::vector<ContactRecord> m_new_records;
    std::vector<char> m_record_valid;
    std::vector<char> m_history_used;
    std::vector<ContactRecord> m_history;
    int m_fiber_count = 0;
    double m_min_wall_distance = 0.0;

    const PairRanks* m_pair_ranks = nullptr;
    std::vector<double> m_share_send, m_share_all; ///< packed candidates or list entries
    std::vector<int> m_share_counts;               ///< per rank, in doubles
    std::vector<double> m_share_sizes;             ///< every rank's two counts
};

} // namespace fibershear
