#pragma once
/// \file FlowSnapshot.hpp
/// Flow snapshots for ParaView (docs/design.md section 6): u, v, w interpolated to
/// the cell centres and p, as 3-D HDF5 datasets, with an XDMF index per snapshot and a
/// temporal collection of all of them.
///
/// In the snapshot directory (usually RUN/snapshots):
///   flow_NNNNNN.h5   datasets /u /v /w /p, each [nz x ny x nx] doubles (x fastest, C order),
///                    at the cell centres ((i+1/2) dx, (j+1/2) dx, (k+1/2) dx); attributes
///                    "strain" (string, shortest round-trip decimal) and "index" (integer)
///   flow_NNNNNN.xmf  one 3DCoRectMesh grid at that strain: scalars u, v, w, p and the vector
///                    "velocity" (JOIN of u, v, w); open this or
///   flow.xmf         the temporal collection of every snapshot written so far (open this in
///                    ParaView for the time series).
/// Every file is written atomically (temporary file, then rename). Velocities in gamma_dot L,
/// pressure in rho gamma_dot^2 L^2, lengths in L.

#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace fibershear {

/// Staggered velocity interpolated to the cell centres, one array per component, each of
/// nx*ny*nz values with x fastest: the mean of the two faces of each cell,
/// u_c(i,j,k) = (u(i,j,k) + u(i+1,j,k))/2 with i+1 taken periodically (the ghost layers are not
/// read), v_c = (v(j) + v(j+1))/2 over the two wall-normal faces (j+1 <= ny is stored), and
/// w_c = (w(k) + w(k+1))/2 periodic in z. Second-order accurate at the centre.
/// `uc`, `vc`, `wc` must hold nx*ny*nz values.
void velocity_at_centers(const FaceXField& u, const FaceYField& v, const FaceZField& w,
                         std::vector<double>& uc, std::vector<double>& vc, std::vector<double>& wc);

/// One entry of the temporal collection.
struct SnapshotEntry {
    int index = 0;       ///< NNNNNN of the file names
    double strain = 0.0; ///< gamma_dot t of the snapshot
};

/// Writes flow snapshots into one directory (created if missing), numbered from the given
/// entries on (pass the entries of a checkpoint to continue a resumed run's collection).
/// Buffers are allocated once in the constructor; write() allocates only the XML text.
class FlowSnapshotWriter {
  public:
    FlowSnapshotWriter(std::filesystem::path directory, const StaggeredGrid& grid,
                       std::vector<SnapshotEntry> entries = {});

    /// Writes flow_NNNNNN.h5 and flow_NNNNNN.xmf of this state and rewrites flow.xmf.
    /// Returns the path of the HDF5 file. IoError on a failure (with the path).
    std::filesystem::path write(const FaceXField& u, const FaceYField& v, const FaceZField& w,
                                const CenterField& p, double strain);

    const std::vector<SnapshotEntry>& entries() const { return m_entries; }
    const std::filesystem::path& directory() const { return m_directory; }

  private:
    std::string grid_xml(const SnapshotEntry& entry, const std::string& indent) const;

    std::filesystem::path m_directory;
    std::array<int, 3> m_cells;
    double m_dx;
    std::vector<SnapshotEntry> m_entries;
    std::vector<double> m_u, m_v, m_w, m_p;
};

} // namespace fibershear
