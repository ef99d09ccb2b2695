#include "parallel/SlabFields.hpp"

#include "parallel/MpiEnvironment.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace fibershear {

namespace {

constexpr std::size_t max_halo_fields = 8;

int as_count(long doubles, const char* what) {
    if (doubles < 0 || doubles > INT_MAX) {
        throw std::invalid_argument(std::string(what) +
                                    ": more than INT_MAX doubles do not fit MPI's int counts");
    }
    return static_cast<int>(doubles);
}

/// Counts and displacements (doubles) of every rank's slab in a whole field's storage: rank
/// r's planes z_begin(r)..z_end(r)-1, which start at plane index z_begin(r) + 1 (after the
/// ghost plane k = -1).
void slab_counts(const SlabDecomposition& d, long plane, std::vector<int>& counts,
                 std::vector<int>& displs, const char* what) {
    counts.resize(static_cast<std::size_t>(d.ranks()));
    displs.resize(static_cast<std::size_t>(d.ranks()));
    for (int r = 0; r < d.ranks(); ++r) {
        const IndexRange z = d.z_slab(r);
        counts[static_cast<std::size_t>(r)] = as_count(plane * z.count, what);
        displs[static_cast<std::size_t>(r)] = as_count(plane * (z.begin + 1), what);
    }
}

void check_slab(const SlabDecomposition& d, int nk, MPI_Comm comm, const char* what) {
    if (d.ranks() != comm_size(comm) || d.rank() != comm_rank(comm)) {
        throw std::invalid_argument(std::string(what) +
                                    ": the decomposition is not of this communicator");
    }
    if (nk != d.z_slab().count) {
        throw std::invalid_argument(std::string(what) +
                                    ": the slab field does not have this rank's z cells");
    }
}

} // namespace

ZNeighbours z_neighbours(MPI_Comm comm) {
    const int ranks = comm_size(comm);
    const int rank = comm_rank(comm);
    return {(rank + ranks - 1) % ranks, (rank + 1) % ranks};
}

void exchange_z_halos(std::initializer_list<SlabPlanes> fields, MPI_Comm comm) {
    if (fields.size() > max_halo_fields) {
        throw std::invalid_argument("exchange_z_halos: at most 8 fields per exchange");
    }
    const ZNeighbours n = z_neighbours(comm);
    std::array<MPI_Request, 4 * max_halo_fields> requests{};
    int count = 0;
    int tag = 0;
    for (const SlabPlanes& f : fields) {
        const int plane = as_count(f.plane, "exchange_z_halos");
        double* ghost_below = f.data;                        // k = -1
        double* first = f.data + f.plane;                    // k = 0
        double* last = f.data + f.plane * f.nk;              // k = nk - 1
        double* ghost_above = f.data + f.plane * (f.nk + 1); // k = nk
        // Tag 2 n: a plane travelling up (the sender's last, the receiver's k = -1); 2 n + 1:
        // down (the sender's first, the receiver's k = nk).
        MPI_Irecv(ghost_below, plane, MPI_DOUBLE, n.below, tag, comm, &requests[count++]);
        MPI_Irecv(ghost_above, plane, MPI_DOUBLE, n.above, tag + 1, comm, &requests[count++]);
        MPI_Isend(last, plane, MPI_DOUBLE, n.above, tag, comm, &requests[count++]);
        MPI_Isend(first, plane, MPI_DOUBLE, n.below, tag + 1, comm, &requests[count++]);
        tag += 2;
    }
    MPI_Waitall(count, requests.data(), MPI_STATUSES_IGNORE);
}

void scatter_slabs(const double* whole, SlabPlanes slab, const SlabDecomposition& decomposition,
                   MPI_Comm comm, int root) {
    check_slab(decomposition, slab.nk, comm, "scatter_slabs");
    std::vector<int> counts;
    std::vector<int> displs;
    slab_counts(decomposition, slab.plane, counts, displs, "scatter_slabs");
    const bool on_root = comm_rank(comm) == root;
    if (on_root && whole == nullptr) {
        throw std::invalid_argument("scatter_slabs: no whole field on the root rank");
    }
    MPI_Scatterv(on_root ? whole : nullptr, counts.data(), displs.data(), MPI_DOUBLE,
                 slab.data + slab.plane, counts[static_cast<std::size_t>(decomposition.rank())],
                 MPI_DOUBLE, root, comm);
    exchange_z_halos({slab}, comm);
}

void gather_slabs(const double* slab, long plane, int nk, double* whole,
                  const SlabDecomposition& decomposition, MPI_Comm comm, int root) {
    check_slab(decomposition, nk, comm, "gather_slabs");
    std::vector<int> counts;
    std::vector<int> displs;
    slab_counts(decomposition, plane, counts, displs, "gather_slabs");
    const bool on_root = comm_rank(comm) == root;
    if (on_root && whole == nullptr) {
        throw std::invalid_argument("gather_slabs: no whole field on the root rank");
    }
    MPI_Gatherv(slab + plane, counts[static_cast<std::size_t>(decomposition.rank())], MPI_DOUBLE,
                on_root ? whole : nullptr, counts.data(), displs.data(), MPI_DOUBLE, root, comm);
    if (on_root) {
        const int nz = decomposition.nz();
        std::copy_n(whole + plane * nz, plane, whole);               // k = -1 from k = nz - 1
        std::copy_n(whole + plane, plane, whole + plane * (nz + 1)); // k = nz from k = 0
    }
}

void scatter_vector(const VectorField* whole, VectorField& slab,
                    const SlabDecomposition& decomposition, MPI_Comm comm, int root) {
    scatter_field(whole != nullptr ? &whole->x : nullptr, slab.x, decomposition, comm, root);
    scatter_field(whole != nullptr ? &whole->y : nullptr, slab.y, decomposition, comm, root);
    scatter_field(whole != nullptr ? &whole->z : nullptr, slab.z, decomposition, comm, root);
}

void gather_vector(const VectorField& slab, VectorField* whole,
                   const SlabDecomposition& decomposition, MPI_Comm comm, int root) {
    gather_field(slab.x, whole != nullptr ? &whole->x : nullptr, decomposition, comm, root);
    gather_field(slab.y, whole != nullptr ? &whole->y : nullptr, decomposition, comm, root);
    gather_field(slab.z, whole != nullptr ? &whole->z : nullptr, decomposition, comm, root);
}

namespace {

/// Local z plane k of one component's view into `out` (nj rows of ni values), the rows below
/// `first_row` zero.
template <Location Loc>
void copy_plane(const FaceView<Loc>& view, int k, int first_row, double* out) {
    const auto ni = static_cast<std::size_t>(view.ni());
    for (int j = 0; j < view.nj(); ++j) {
        double* row = out + static_cast<std::size_t>(j) * ni;
        if (j < first_row) {
            std::fill(row, row + ni, 0.0);
        } else {
            const double* from = view.data() + view.index(0, j, k);
            std::copy(from, from + ni, row);
        }
    }
}

/// One component of exchange_velocity_window; tags `tag` and `tag + 1`.
template <Location Loc>
void window_component(const FaceView<Loc>& view, int z_begin, int nz, ZNeighbours neighbours,
                      MPI_Comm comm, int tag, std::vector<double>& values,
                      WindowView<Loc>& window) {
    const int nk = view.nk();
    const std::size_t plane =
        static_cast<std::size_t>(view.ni()) * static_cast<std::size_t>(view.nj());
    const int first_row = Loc == Location::FaceY ? 1 : 0;
    values.resize(plane * static_cast<std::size_t>(nk + 3));
    // Window plane w is the whole grid's z_begin - 1 + w: the slab's planes at 1 .. nk.
    for (int k = 0; k < nk; ++k) {
        copy_plane(view, k, first_row, values.data() + static_cast<std::size_t>(k + 1) * plane);
    }
    const int count = static_cast<int>(plane);
    // The first two planes down, the rank above's first two into planes nk + 1 and nk + 2.
    MPI_Sendrecv(values.data() + plane, 2 * count, MPI_DOUBLE, neighbours.below, tag,
                 values.data() + static_cast<std::size_t>(nk + 1) * plane, 2 * count, MPI_DOUBLE,
                 neighbours.above, tag, comm, MPI_STATUS_IGNORE);
    // The last plane up, the rank below's last into plane 0.
    MPI_Sendrecv(values.data() + static_cast<std::size_t>(nk) * plane, count, MPI_DOUBLE,
                 neighbours.above, tag + 1, values.data(), count, MPI_DOUBLE, neighbours.below,
                 tag + 1, comm, MPI_STATUS_IGNORE);
    window.values = values.data();
    window.ni_ = view.ni();
    window.nj_ = view.nj();
    window.nk_ = nz;
    window.k_first = z_begin - 1;
}

} // namespace

void exchange_velocity_window(const PredictionView& slab, int z_begin, int nz, MPI_Comm comm,
                              VelocityWindow& window) {
    if (slab.x.nk() < 2) {
        throw std::invalid_argument("exchange_velocity_window: a slab of fewer than 2 z planes");
    }
    const ZNeighbours neighbours = z_neighbours(comm);
    window_component(slab.x, z_begin, nz, neighbours, comm, 700, window.values[0], window.x);
    window_component(slab.y, z_begin, nz, neighbours, comm, 702, window.values[1], window.y);
    window_component(slab.z, z_begin, nz, neighbours, comm, 704, window.values[2], window.z);
}

} // namespace fibershear
