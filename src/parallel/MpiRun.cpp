#include "parallel/MpiRun.hpp"

#include "core/Error.hpp"
#include "parallel/DistributedFlow.hpp"
#include "parallel/MpiEnvironment.hpp"
#include "parallel/SlabDecomposition.hpp"
#include "parallel/SlabFields.hpp"

#include <mpi.h>

#include <climits>
#include <cstddef>
#include <cstdlib>
#include <stdexcept>

namespace fibershear {

namespace {

int as_int(std::size_t n, const char* what) {
    if (n > static_cast<std::size_t>(INT_MAX)) {
        throw std::invalid_argument(std::string(what) +
                                    ": more than INT_MAX values do not fit MPI's int counts");
    }
    return static_cast<int>(n);
}

/// A DistributedFlow slab on each rank: its diagnostics, and the whole state gathered to (and
/// scattered from) rank 0 of the flow's communicator, in buffers of the whole grid made there
/// at the first gather or load.
class SlabFlow final : public FlowPartition {
  public:
    SlabFlow(const StaggeredGrid& grid, double reynolds, double dt, MPI_Comm comm)
        : m_flow(grid, reynolds, dt, comm), m_root(comm_rank(m_flow.communicator()) == 0) {}

    FractionalStep& flow() override { return m_flow; }
    const FractionalStep& flow() const override { return m_flow; }
    int z_begin() const override { return m_flow.z_begin(); }

    double wall_shear_stress() const override { return m_flow.wall_shear_stress(); }
    std::vector<double> mean_profile() const override { return m_flow.mean_profile(); }
    double reynolds_stress() const override { return m_flow.reynolds_stress(); }

    WholeFlowView gather(bool history) const override {
        Whole* whole = m_root ? &buffers() : nullptr;
        const SlabDecomposition& d = m_flow.decomposition();
        const MPI_Comm comm = m_flow.communicator();
        gather_vector(m_flow.velocity(), whole != nullptr ? &whole->velocity : nullptr, d, comm);
        gather_field(m_flow.pressure(), whole != nullptr ? &whole->pressure : nullptr, d, comm);
        if (history) {
            for (int c = 0; c < 3; ++c) {
                const std::vector<double>& slab = m_flow.convection_history(c);
                const HistoryLayout layout = history_layout(c);
                MPI_Gatherv(slab.data(), as_int(slab.size(), "SlabFlow::gather"), MPI_DOUBLE,
                            whole != nullptr ? whole->convection[c].data() : nullptr,
                            layout.counts.data(), layout.displs.data(), MPI_DOUBLE, 0, comm);
            }
        }
        WholeFlowView view;
        if (whole != nullptr) {
            view.velocity = &whole->velocity;
            view.pressure = &whole->pressure;
            if (history) {
                for (int c = 0; c < 3; ++c) {
                    view.convection[static_cast<std::size_t>(c)] = &whole->convection[c];
                }
            }
        }
        return view;
    }

    WholeFlowTarget load_target() override {
        WholeFlowTarget target;
        if (m_root) {
            Whole& whole = buffers();
            target.velocity = &whole.velocity;
            target.pressure = &whole.pressure;
            for (int c = 0; c < 3; ++c) {
                target.convection[static_cast<std::size_t>(c)] = &whole.convection[c];
            }
        }
        return target;
    }

    void fill_window(const PredictionView& slab, VelocityWindow& window) const override {
        exchange_velocity_window(slab, m_flow.z_begin(), m_flow.grid().nz(), m_flow.communicator(),
                                 window);
    }

    void scatter() override {
        Whole* whole = m_root ? &buffers() : nullptr;
        const SlabDecomposition& d = m_flow.decomposition();
        const MPI_Comm comm = m_flow.communicator();
        scatter_vector(whole != nullptr ? &whole->velocity : nullptr, m_flow.velocity(), d, comm);
        scatter_field(whole != nullptr ? &whole->pressure : nullptr, m_flow.pressure(), d, comm);
        for (int c = 0; c < 3; ++c) {
            std::vector<double>& slab = m_flow.convection_history(c);
            const HistoryLayout layout = history_layout(c);
            MPI_Scatterv(whole != nullptr ? whole->convection[c].data() : nullptr,
                         layout.counts.data(), layout.displs.data(), MPI_DOUBLE, slab.data(),
                         as_int(slab.size(), "SlabFlow::scatter"), MPI_DOUBLE, 0, comm);
        }
    }

  private:
    /// The whole grid's fields and history, on rank 0.
    struct Whole {
        explicit Whole(const StaggeredGrid& grid)
            : velocity(grid), pressure(grid), convection{std::vector<double>(cells(grid, 0), 0.0),
                                                         std::vector<double>(cells(grid, 1), 0.0),
                                                         std::vector<double>(cells(grid, 2), 0.0)} {
        }
        VectorField velocity;
        CenterField pressure;
        std::vector<double> convection[3];
    };

    /// Unknowns per component of the AB2 history on `grid` (v has ny - 1 planes of them).
    static std::size_t cells(const StaggeredGrid& grid, int c) {
        const auto ny = static_cast<std::size_t>(c == 1 ? grid.ny() - 1 : grid.ny());
        return static_cast<std::size_t>(grid.nx()) * ny * static_cast<std::size_t>(grid.nz());
    }

    Whole& buffers() const {
        if (!m_whole) {
            m_whole = std::make_unique<Whole>(m_flow.grid());
        }
        return *m_whole;
    }

    /// Every rank's share of component c's history (counts and displacements for
    /// MPI_Gatherv / MPI_Scatterv): its z cells' contiguous run of the compact [k][j][i] array.
    struct HistoryLayout {
        std::vector<int> counts, displs;
    };
    HistoryLayout history_layout(int c) const {
        const SlabDecomposition& d = m_flow.decomposition();
        const std::size_t plane = cells(m_flow.grid(), c) / static_cast<std::size_t>(d.nz());
        HistoryLayout layout;
        for (int r = 0; r < d.ranks(); ++r) {
            const IndexRange slab = d.z_slab(r);
            layout.counts.push_back(
                as_int(plane * static_cast<std::size_t>(slab.count), "SlabFlow"));
            layout.displs.push_back(
                as_int(plane * static_cast<std::size_t>(slab.begin), "SlabFlow"));
        }
        return layout;
    }

    DistributedFlow m_flow;
    bool m_root;
    mutable std::unique_ptr<Whole> m_whole;
};

} // namespace

bool launched_by_mpi() {
    for (const char* name :
         {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
        if (std::getenv(name) != nullptr) {
            return true;
        }
    }
    return false;
}

MpiRanks::MpiRanks(int& argc, char**& argv)
    : m_environment(std::make_unique<MpiEnvironment>(argc, argv)), m_rank(m_environment->rank()),
      m_size(m_environment->size()) {}

MpiRanks::~MpiRanks() = default;

double MpiRanks::max(double value) const {
    double result = value;
    MPI_Allreduce(&value, &result, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return result;
}

std::vector<double> MpiRanks::all_gather(std::span<const double> values) const {
    std::vector<double> all(values.size() * static_cast<std::size_t>(m_size));
    const int count = as_int(values.size(), "MpiRanks::all_gather");
    MPI_Allgather(values.data(), count, MPI_DOUBLE, all.data(), count, MPI_DOUBLE, MPI_COMM_WORLD);
    return all;
}

std::vector<double> MpiRanks::all_gather_varying(std::span<const double> values) const {
    const int count = as_int(values.size(), "MpiRanks::all_gather_varying");
    std::vector<int> counts(static_cast<std::size_t>(m_size));
    MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::vector<int> displs(static_cast<std::size_t>(m_size), 0);
    std::size_t total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
        displs[r] = as_int(total, "MpiRanks::all_gather_varying");
        total += static_cast<std::size_t>(counts[r]);
    }
    std::vector<double> all(total);
    MPI_Allgatherv(values.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                   MPI_DOUBLE, MPI_COMM_WORLD);
    return all;
}

void MpiRanks::all_gather_counted(std::span<const double> values, std::span<const int> counts,
                                  std::vector<double>& all) const {
    if (counts.size() != static_cast<std::size_t>(m_size) ||
        static_cast<std::size_t>(counts[static_cast<std::size_t>(m_rank)]) != values.size()) {
        throw std::logic_error("MpiRanks::all_gather_counted: counts do not match the ranks");
    }
    m_displacements.resize(counts.size());
    std::size_t total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
        m_displacements[r] = as_int(total, "MpiRanks::all_gather_counted");
        total += static_cast<std::size_t>(counts[r]);
    }
    all.resize(total);
    MPI_Allgatherv(values.data(), counts[static_cast<std::size_t>(m_rank)], MPI_DOUBLE, all.data(),
                   counts.data(), m_displacements.data(), MPI_DOUBLE, MPI_COMM_WORLD);
}

void MpiRanks::broadcast(std::span<double> values) const {
    MPI_Bcast(values.data(), as_int(values.size(), "MpiRanks::broadcast"), MPI_DOUBLE, 0,
              MPI_COMM_WORLD);
}

void MpiRanks::broadcast(std::string& text) const {
    long length = static_cast<long>(text.size());
    MPI_Bcast(&length, 1, MPI_LONG, 0, MPI_COMM_WORLD);
    text.resize(static_cast<std::size_t>(length));
    MPI_Bcast(text.data(), as_int(text.size(), "MpiRanks::broadcast"), MPI_CHAR, 0, MPI_COMM_WORLD);
}

std::unique_ptr<FlowPartition> MpiRanks::make_flow(const StaggeredGrid& grid, double reynolds,
                                                   double dt) const {
    if (m_size == 1) {
        return single_rank().make_flow(grid, reynolds, dt);
    }
    const int limit = SlabDecomposition::max_ranks(grid.nx(), grid.nz());
    if (m_size > limit) {
        throw InputError(std::to_string(m_size) + " MPI ranks for a " + std::to_string(grid.nx()) +
                         " x " + std::to_string(grid.ny()) + " x " + std::to_string(grid.nz()) +
                         " grid: the flow's z-slab decomposition takes at most min(nz, nx/2 + "
                         "1) = " +
                         std::to_string(limit) +
                         " ranks (every rank one z cell and one kx "
                         "mode); run it on fewer ranks");
    }
    return std::make_unique<SlabFlow>(grid, reynolds, dt, MPI_COMM_WORLD);
}

void MpiRanks::abort(int status) const {
    MPI_Abort(MPI_COMM_WORLD, status);
    std::_Exit(status); // MPI_Abort does not return; this is for the compiler
}

} // namespace fibershear
