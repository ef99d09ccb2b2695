#pragma once
/// \file Trajectories.hpp
/// `trajectories.csv` (docs/design.md section 6, written when output.trajectories = true): one row
/// per fiber per output,
///   strain, fiber, x, y, z, px, py, pz, end_to_end
/// with (x, y, z) the fiber's centre of mass (FiberSet::center, in L, not wrapped into the
/// periodic box, so that a trajectory is continuous), (px, py, pz) the end-to-end unit vector
/// (X_{N-1} - X_0) / |X_{N-1} - X_0| (zeros for a fiber folded onto itself) and end_to_end =
/// |X_{N-1} - X_0| / L (1 for a straight fiber). Fiber ids count from 0. Numbers are
/// the shortest decimals that read back exactly. Each output's rows go out in one write and
/// are flushed at once, so an interrupted run keeps every output it reported.

#include "fibers/FiberSet.hpp"

#include <filesystem>
#include <fstream>
#include <string>

namespace fibershear {

class TrajectoryWriter {
  public:
    /// The header line of the file.
    static constexpr const char* header = "strain,fiber,x,y,z,px,py,pz,end_to_end";

    /// Creates (truncates) `path` and writes the header; with `append`, continues an existing
    /// file (a resumed run) and writes the header only if the file is empty or new.
    /// IoError if the file cannot be opened.
    explicit TrajectoryWriter(std::filesystem::path path, bool append = false);

    /// Appends one row per fiber of `fibers` at `strain` and flushes. IoError on a write
    /// failure (full disk).
    void write(const FiberSet& fibers, double strain);

    const std::filesystem::path& path() const { return m_path; }

  private:
    std::filesystem::path m_path;
    std::ofstream m_out;
    std::string m_rows; ///< one output's rows, reused between outputs
};

} // namespace fibershear
