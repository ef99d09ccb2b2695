#pragma once
/// \file VtkWriter.hpp
/// Fiber snapshots for ParaView (docs/design.md section 6): every fiber as one
/// polyline of its N_p points in a VTK XML PolyData file, and a .pvd collection that indexes
/// the snapshots by strain.
///
/// In the snapshot directory (usually RUN/snapshots):
///   fibers_NNNNNN.vtp  Points: X [Float64 x 3] (lengths in L, fibers not wrapped into the
///                      box); Lines: one per fiber, connectivity and offsets [Int64];
///                      PointData: "fiber" [Int32] (id from 0), "tension" [Float64] (T at the
///                      points: mean of the two neighbouring half-points, the free ends'
///                      T = 0 taking the place of the missing one), "velocity" [Float64 x 3]
///                      (gamma_dot L); CellData: "fiber" [Int32]
///   fibers.pvd         <Collection> of every snapshot written so far, timestep = strain.
/// Data arrays are inline, either ASCII (shortest round-trip decimals) or base64 binary
/// (header_type UInt64, uncompressed: the byte count and the data in one base64 stream, as
/// VTK writes them). Files are written atomically (temporary file, then rename).

#include "fibers/FiberSet.hpp"
#include "io/FlowSnapshot.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace fibershear {

enum class VtkEncoding { ascii, binary };

/// The complete .vtp text of `fibers` (see the file comment).
std::string fibers_to_vtp(const FiberSet& fibers, VtkEncoding encoding);

/// Standard base64 (RFC 4648, with '=' padding) of `size` bytes.
std::string base64_encode(const unsigned char* data, std::size_t size);

/// Writes fiber snapshots into one directory (created if missing), numbered from the given
/// entries on (pass a checkpoint's entries to continue the collection of a resumed run).
class FiberSnapshotWriter {
  public:
    explicit FiberSnapshotWriter(std::filesystem::path directory,
                                 VtkEncoding encoding = VtkEncoding::binary,
                                 std::vector<SnapshotEntry> entries = {});

    /// Writes fibers_NNNNNN.vtp and rewrites fibers.pvd; returns the .vtp path. IoError on a
    /// failure (with the path).
    std::filesystem::path write(const FiberSet& fibers, double strain);

    const std::vector<SnapshotEntry>& entries() const { return m_entries; }
    const std::filesystem::path& directory() const { return m_directory; }

  private:
    std::filesystem::path m_directory;
    VtkEncoding m_encoding;
    std::vector<SnapshotEntry> m_entries;
};

} // namespace fibershear
