#include "simulation/Model.hpp"

#include "core/Error.hpp"
#include "fluid/NavierStokes.hpp"
#include "io/Config.hpp"
#include "simulation/CoupledStep.hpp"

#include <climits>
#include <cmath>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fibershear {

namespace {

/// The first non-finite value of a field in storage order (deterministic whatever the thread
/// count), as (i, j, k); false when all are finite.
template <Location Loc>
bool first_non_finite(const Field<Loc>& f, int& bad_i, int& bad_j, int& bad_k) {
    long first = LONG_MAX;
    const int ni = f.ni();
    const int nj = f.nj();
    const int nk = f.nk();
#pragma omp parallel for reduction(min : first)
    for (int k = 0; k < nk; ++k) {
        for (int j = 0; j < nj; ++j) {
            for (int i = 0; i < ni; ++i) {
                if (!std::isfinite(f(i, j, k))) {
                    first = std::min(first, (static_cast<long>(k) * nj + j) * ni + i);
                }
            }
        }
    }
    if (first == LONG_MAX) {
        return false;
    }
    bad_i = static_cast<int>(first % ni);
    bad_j = static_cast<int>((first / ni) % nj);
    bad_k = static_cast<int>(first / (static_cast<long>(ni) * nj));
    return true;
}

/// Largest |value| of a field and where (the first such point in storage order).
template <Location Loc> double max_abs(const Field<Loc>& f, int& at_i, int& at_j, int& at_k) {
    double best = -1.0;
    at_i = at_j = at_k = 0;
    for (int k = 0; k < f.nk(); ++k) {
        for (int j = 0; j < f.nj(); ++j) {
            for (int i = 0; i < f.ni(); ++i) {
                if (std::abs(f(i, j, k)) > best) {
                    best = std::abs(f(i, j, k));
                    at_i = i;
                    at_j = j;
                    at_k = k;
                }
            }
        }
    }
    return best;
}

std::string where(const StaggeredGrid& grid, Location loc, int i, int j, int k) {
    std::ostringstream os;
    os << "(" << i << ", " << j << ", " << k << ") at (" << grid.coordinate(loc, 0, i) << ", "
       << grid.coordinate(loc, 1, j) << ", " << grid.coordinate(loc, 2, k) << ") L";
    return os.str();
}

/// The flow of the run on `ranks`, after the refusal of fibers on several ranks.
std::unique_ptr<FlowPartition> make_partition(const Parameters& params, const StaggeredGrid& grid,
                                              const RunRanks& ranks) {
    Model::refuse_fibers_on_ranks(params, ranks);
    return ranks.make_flow(grid, params.flow.reynolds, params.time.dt);
}

/// The largest |value| of a slab field with where it is (the first such point in the whole
/// grid's storage order): (value, global k, j, i) of every rank gathered, the largest value
/// taken, the lowest rank (z) on a tie, as the serial max_abs finds it.
template <Location Loc>
double max_abs_over_ranks(const RunRanks& ranks, int z_begin, const Field<Loc>& f, int& at_i,
                          int& at_j, int& at_k) {
    const double best = max_abs(f, at_i, at_j, at_k);
    const double mine[4] = {best, static_cast<double>(at_k + z_begin), static_cast<double>(at_j),
                            static_cast<double>(at_i)};
    const std::vector<double> all = ranks.all_gather(mine);
    std::size_t pick = 0;
    for (std::size_t r = 1; r < all.size() / 4; ++r) {
        if (all[4 * r] > all[4 * pick]) {
            pick = r;
        }
    }
    at_k = static_cast<int>(all[4 * pick + 1]);
    at_j = static_cast<int>(all[4 * pick + 2]);
    at_i = static_cast<int>(all[4 * pick + 3]);
    return all[4 * pick];
}

/// first_non_finite over every rank's slab (global z), the first in the whole grid's storage
/// order.
template <Location Loc>
bool first_non_finite_over_ranks(const RunRanks& ranks, int z_begin, const Field<Loc>& f,
                                 int& bad_i, int& bad_j, int& bad_k) {
    double mine[3] = {-1.0, 0.0, 0.0};
    if (first_non_finite(f, bad_i, bad_j, bad_k)) {
        mine[0] = static_cast<double>(bad_k + z_begin);
        mine[1] = static_cast<double>(bad_j);
        mine[2] = static_cast<double>(bad_i);
    }
    if (ranks.size() == 1) {
        return mine[0] >= 0.0;
    }
    const std::vector<double> all = ranks.all_gather(mine);
    for (std::size_t r = 0; r < all.size() / 3; ++r) { // the ranks' slabs in z order
        if (all[3 * r] >= 0.0) {
            bad_k = static_cast<int>(all[3 * r]);
            bad_j = static_cast<int>(all[3 * r + 1]);
            bad_i = static_cast<int>(all[3 * r + 2]);
            return true;
        }
    }
    return false;
}

/// The run's ranks and its flow's z-slabs as the coupling sees them (FiberSlabs), and so its
/// ranks as the interactions share their pairs over them (PairRanks, FiberSlabs' base).
class RankSlabs final : public FiberSlabs {
  public:
    /// Collective: gathers every rank's slab.
    RankSlabs(const RunRanks& ranks, const FlowPartition& partition)
        : m_ranks(ranks), m_partition(partition) {
        const double mine[2] = {static_cast<double>(partition.z_begin()),
                                static_cast<double>(partition.flow().field_grid().nz())};
        const std::vector<double> all = ranks.all_gather(mine);
        for (std::size_t r = 0; r + 1 < all.size(); r += 2) {
            const int begin = static_cast<int>(all[r]);
            m_slabs.push_back({begin, begin + static_cast<int>(all[r + 1])});
        }
    }
    int rank() const override { return m_ranks.rank(); }
    int size() const override { return m_ranks.size(); }
    ZCells slab(int r) const override { return m_slabs[static_cast<std::size_t>(r)]; }
    void all_gather(std::span<const double> values, std::span<const int> counts,
                    std::vector<double>& all) const override {
        m_ranks.all_gather_counted(values, counts, all);
    }
    double max(double value) const override { return m_ranks.max(value); }
    void fill_window(const PredictionView& slab, VelocityWindow& window) const override {
        m_partition.fill_window(slab, window);
    }

  private:
    const RunRanks& m_ranks;
    const FlowPartition& m_partition;
    std::vector<ZCells> m_slabs;
};

} // namespace

void Model::refuse_fibers_on_ranks(const Parameters& params, const RunRanks& ranks) {
    refuse_fibers_on_ranks(params, ranks.size());
}

void Model::refuse_fibers_on_ranks(const Parameters& params, int ranks) {
    if (ranks <= 1 || requested_fiber_count(params) == 0) {
        return;
    }
    const std::string start = "this case has fibers (" +
                              std::to_string(requested_fiber_count(params)) +
                              " requested) and runs on " + std::to_string(ranks) + " MPI ranks: ";
    const std::string advice = "; run it on one rank, without mpirun or with mpirun -np 1";
    if (params.coupling.scheme != CouplingScheme::implicit) {
        throw InputError(start +
                         "coupling.scheme = \"explicit\" across ranks is not implemented (only "
                         "the implicit scheme shares its fibers over the ranks)" +
                         advice);
    }
    if (params.coupling.substeps > 1) {
        throw InputError(start + "coupling.substeps = " + std::to_string(params.coupling.substeps) +
                         ": fiber sub-steps across ranks are not implemented (set "
                         "coupling.substeps = 1 and time.dt to the contacts' step)" +
                         advice);
    }
    const int nz = params.domain.cells[2];
    if (nz < 2 * ranks) {
        throw InputError(start +
                         "fibers across ranks need at least 2 z cells per rank (the "
                         "kernel reads one plane below a slab and two above it from the "
                         "neighbouring ranks), and domain.cells has nz = " +
                         std::to_string(nz) + advice);
    }
}

Model::Model(const Parameters& params, const RunRanks& ranks, FiberStart start)
    : m_params(params), m_grid(params.domain), m_ranks(ranks),
      m_partition(make_partition(params, m_grid, ranks)), m_flow(m_partition->flow()),
      m_serial(m_partition->serial()) {
    if (params.flow.initial_flow == InitialFlow::rest) {
        m_flow.set_rest();
    } else {
        m_flow.set_couette();
    }
    if (params.fibers.volume_fraction > 0.0 || !params.fibers.list.empty()) {
        m_suspension = std::make_unique<Suspension>(params, m_grid, start);
        if (m_suspension->count() > 0) {
            if (ranks.size() > 1) {
                auto slabs = std::make_unique<RankSlabs>(ranks, *m_partition);
                m_suspension->immersed().share_over(slabs.get());
                m_suspension->interactions().share_pairs(slabs.get());
                m_fiber_slabs = std::move(slabs);
            }
            m_suspension->initialize(m_flow.velocity());
        } else {
            m_suspension.reset(); // a volume fraction that rounds to no fiber: flow only
        }
    }
}

const NavierStokes& Model::flow() const {
    if (m_serial == nullptr) {
        throw std::logic_error("Model::flow(): the flow is distributed over several ranks");
    }
    return *m_serial;
}

NavierStokes& Model::flow() {
    if (m_serial == nullptr) {
        throw std::logic_error("Model::flow(): the flow is distributed over several ranks");
    }
    return *m_serial;
}

void Model::step() {
    if (m_suspension && m_params.coupling.scheme == CouplingScheme::implicit) {
        // 1. Interactions at X^n.
        m_suspension->interact();
        // 2-4. The implicit coupling (docs/fibers.md): the forces of the last step at X^n in
        //    the fluid's predictor u*; the fibers solved as massless elasticas against J u* and
        //    the local fluid mass; their force increment added to u*; the projection.
        coupled_step(m_flow, m_suspension->immersed());
        return;
    }
    if (m_suspension) {
        // 1. Interactions at X^n: neighbour list, lubrication (implicit per pair), contact and
        //    friction, walls, into the fibers' interaction force.
        // 2. Coupled fiber sub-step: interpolate U_ib, coupling force, tension and position
        //    solves, spreading onto the body force.
        m_suspension->step(m_flow.velocity(), m_flow.body_force());
    }
    // 3. Fluid: AB2 convection, Crank-Nicolson Helmholtz solves, Poisson solve, projection,
    //    with the fibers' body force.
    m_flow.step();
    // 4. Statistics are computed by observe(), only on steps where an output reads them.
}

Observables Model::observe() const {
    Observables o;
    // docs/design.md section 4 point 4: the Reynolds stress column is -Re <u'v'>, so that on
    // average wall_shear_stress = eta_r + reynolds_stress (0.0 - x: no "-0" in the CSV).
    o.set(Column::reynolds_stress, 0.0 - m_partition->reynolds_stress());
    m_last_wall_stress = m_partition->wall_shear_stress();
    o.set(Column::wall_shear_stress, m_last_wall_stress);
    o.set(Column::max_divergence, m_flow.max_divergence());
    // Whether the middle of the gap shears (1 in Couette flow) or moves as a plug (0).
    const double core = core_shear_rate(m_partition->mean_profile(), m_grid.dx());
    if (std::isfinite(core)) {
        o.set(Column::core_shear_rate, core);
    }
    if (m_suspension) {
        m_suspension->observe(o, 0.0 - m_partition->reynolds_stress());
    }
    return o;
}

double Model::progress_viscosity() const {
    if (m_suspension) {
        return 1.0 + m_suspension->stress().fiber_total()(0, 1);
    }
    if (m_serial == nullptr) {
        return m_last_wall_stress;
    }
    return m_serial->wall_shear_stress();
}

void Model::check_stability(long step, double strain) const {
    std::ostringstream at;
    at << "step " << step << ", strain " << strain << ": ";
    const VectorField& u = m_flow.velocity();
    const int z0 = m_partition->z_begin();
    int i = 0;
    int j = 0;
    int k = 0;
    const auto non_finite = [&](const auto& f, int& bad_i, int& bad_j, int& bad_k) {
        return first_non_finite_over_ranks(m_ranks, z0, f, bad_i, bad_j, bad_k);
    };
    if (non_finite(u.x, i, j, k)) {
        throw InstabilityError(at.str() + "u is not finite at x-face " +
                               where(m_grid, Location::FaceX, i, j, k));
    }
    if (non_finite(u.y, i, j, k)) {
        throw InstabilityError(at.str() + "v is not finite at y-face " +
                               where(m_grid, Location::FaceY, i, j, k));
    }
    if (non_finite(u.z, i, j, k)) {
        throw InstabilityError(at.str() + "w is not finite at z-face " +
                               where(m_grid, Location::FaceZ, i, j, k));
    }
    if (non_finite(m_flow.pressure(), i, j, k)) {
        throw InstabilityError(at.str() + "p is not finite at cell " +
                               where(m_grid, Location::Center, i, j, k));
    }
    const double cfl = m_flow.cfl();
    if (cfl > m_params.limits.cfl) {
        // Name the face with the fastest velocity component: the cause of the CFL number.
        int fi[3][3];
        const double speed[3] = {
            max_abs_over_ranks(m_ranks, z0, u.x, fi[0][0], fi[0][1], fi[0][2]),
            max_abs_over_ranks(m_ranks, z0, u.y, fi[1][0], fi[1][1], fi[1][2]),
            max_abs_over_ranks(m_ranks, z0, u.z, fi[2][0], fi[2][1], fi[2][2])};
        int c = 0;
        for (int d = 1; d < 3; ++d) {
            if (speed[d] > speed[c]) {
                c = d;
            }
        }
        const Location loc[3] = {Location::FaceX, Location::FaceY, Location::FaceZ};
        const char* name[3] = {"u", "v", "w"};
        std::ostringstream os;
        os << at.str() << "CFL number " << cfl << " above limits.cfl = " << m_params.limits.cfl
           << "; fastest component |" << name[c] << "| = " << speed[c] << " at face "
           << where(m_grid, loc[c], fi[c][0], fi[c][1], fi[c][2]);
        throw InstabilityError(os.str());
    }
    if (m_suspension) {
        m_suspension->check_stability(step, strain);
        m_suspension->check_coupling(step, strain, m_flow.velocity());
    }
}

std::vector<std::pair<std::string, double>> Model::timings() const {
    const FluidTimers& t = m_flow.timers();
    std::vector<std::pair<std::string, double>> parts{{"fluid: convection", t.convection},
                                                      {"fluid: helmholtz", t.helmholtz},
                                                      {"fluid: poisson", t.poisson},
                                                      {"fluid: projection", t.projection}};
    if (m_suspension) {
        for (auto& part : m_suspension->timings()) {
            parts.push_back(std::move(part));
        }
    }
    return parts;
}

} // namespace fibershear
