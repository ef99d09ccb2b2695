#pragma once
/// \file SlabFields.hpp
/// Staggered fields split into z-slabs over MPI ranks (docs/scaling.md): the z halo exchange
/// of a rank's slab fields, and the scatter and gather between a whole serial field on one
/// rank and every rank's slab.
///
/// A slab field is an ordinary Field on the rank's local grid (nx x ny x local_nz cells,
/// DistributedFlow::local_grid()): its z cells k = 0..local_nz-1 are the global cells
/// z_begin + k, and its z ghost planes k = -1 and k = local_nz hold the neighbouring ranks'
/// planes (periodic in z: rank 0's k = -1 is the last rank's last plane). Field stores each z
/// plane contiguously (stride_k() doubles, the x and y ghost rows included), so a plane
/// travels as one message and a slab is one contiguous run of a whole field's storage.

#include "grid/Field.hpp"
#include "grid/FieldView.hpp"
#include "parallel/SlabDecomposition.hpp"

#include <mpi.h>

#include <initializer_list>

namespace fibershear {

/// The storage of one slab field as the halo exchange and the transfers see it: data
/// (Field::data()), doubles per z plane (Field::stride_k()), local z cells (Field::nk()).
struct SlabPlanes {
    double* data = nullptr;
    long plane = 0;
    int nk = 0;
};

template <Location Loc> SlabPlanes slab_planes(Field<Loc>& f) {
    return {f.data(), f.stride_k(), f.nk()};
}

/// The ranks below (holding the z cells before this rank's) and above, periodic in z.
struct ZNeighbours {
    int below = 0;
    int above = 0;
};
ZNeighbours z_neighbours(MPI_Comm comm);

/// Fills the z ghost planes of up to 8 slab fields from the neighbouring ranks: plane k = -1
/// from the rank below's plane nk - 1, plane k = nk from the rank above's plane 0, each whole
/// (x and y ghost rows included, so set those first, as fill_ghosts does before its periodic
/// copy). Collective over comm: every rank passes the same fields in the same order. Non-
/// blocking sends and receives, all posted before one wait; on one rank the copies go through
/// MPI to the rank itself. Allocates nothing. Throws std::invalid_argument for more than 8.
void exchange_z_halos(std::initializer_list<SlabPlanes> fields, MPI_Comm comm);

/// Copies every rank's slab (its z planes, each with its x and y ghost rows) out of `whole` on
/// `root` into that rank's `slab`, then fills the slabs' z ghost planes (exchange_z_halos).
/// Collective. whole: a field of the whole grid, read on root only (nullptr elsewhere is fine);
/// slab: a field of the rank's local grid. decomposition: of comm's ranks.
void scatter_slabs(const double* whole, SlabPlanes slab, const SlabDecomposition& decomposition,
                   MPI_Comm comm, int root = 0);
/// The reverse: every rank's slab planes (x and y ghost rows included) into `whole` on root,
/// whose z ghost planes are then set to the periodic copies of its planes nz - 1 and 0.
/// whole: written on root only (nullptr elsewhere is fine).
/// slab: the rank's slab field's data, doubles per z plane and local z cells, as SlabPlanes.
void gather_slabs(const double* slab, long plane, int nk, double* whole,
                  const SlabDecomposition& decomposition, MPI_Comm comm, int root = 0);

/// scatter_slabs for one field; `whole` is read on root only (nullptr elsewhere).
template <Location Loc>
void scatter_field(const Field<Loc>* whole, Field<Loc>& slab,
                   const SlabDecomposition& decomposition, MPI_Comm comm, int root = 0) {
    scatter_slabs(whole != nullptr ? whole->data() : nullptr, slab_planes(slab), decomposition,
                  comm, root);
}
/// gather_slabs for one field; `whole` is written on root only (nullptr elsewhere).
template <Location Loc>
void gather_field(const Field<Loc>& slab, Field<Loc>* whole, const SlabDecomposition& decomposition,
                  MPI_Comm comm, int root = 0) {
    gather_slabs(slab.data(), slab.stride_k(), slab.nk(),
                 whole != nullptr ? whole->data() : nullptr, decomposition, comm, root);
}
/// The three components of a velocity or body force, in turn.
void scatter_vector(const VectorField* whole, VectorField& slab,
                    const SlabDecomposition& decomposition, MPI_Comm comm, int root = 0);
void gather_vector(const VectorField& slab, VectorField* whole,
                   const SlabDecomposition& decomposition, MPI_Comm comm, int root = 0);

/// The planes of a velocity around a rank's slab that the kernels of the points in its z cells
/// read (docs/scaling.md, "Fibers across ranks"): `window` gets the whole grid's planes
/// z_begin - 1 .. z_begin + local nz + 1 of `slab` (a view of the rank's faces, its local z
/// planes 0 .. nk - 1, e.g. the prediction of a DistributedFlow), its own planes copied, the
/// one below from the rank below's last plane, the two above from the rank above's first two
/// (periodic in z). nz: the whole grid's z planes. Collective over comm; every slab needs at
/// least 2 z planes (std::invalid_argument otherwise). v's rows j = 0 (a wall the prediction
/// does not store) are zero in the window.
void exchange_velocity_window(const PredictionView& slab, int z_begin, int nz, MPI_Comm comm,
                              VelocityWindow& window);

} // namespace fibershear
