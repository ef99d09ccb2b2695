#include "io/Trajectories.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const fs::path& path) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
        lines.push_back(line);
    }
    return lines;
}

/// Fiber 0: straight along x from (1, 2, 3), centre (1.5, 2, 3); fiber 1: a right angle
/// (points (0,0,0), (0.5,0,0), (0.5,0.5,0)) with end-to-end (0.5, 0.5, 0).
FiberSet hand_made() {
    FiberSet f(2, 3);
    f.position.set(f.index(0, 0), {1.0, 2.0, 3.0});
    f.position.set(f.index(0, 1), {1.5, 2.0, 3.0});
    f.position.set(f.index(0, 2), {2.0, 2.0, 3.0});
    f.position.set(f.index(1, 0), {0.0, 0.0, 0.0});
    f.position.set(f.index(1, 1), {0.5, 0.0, 0.0});
    f.position.set(f.index(1, 2), {0.5, 0.5, 0.0});
    return f;
}

} // namespace

TEST(Trajectories, HeaderAndRowsOfAHandMadeFiberSet) {
    const fs::path path =
        fs::temp_directory_path() / ("fibershear_traj_" + std::to_string(::getpid()) + ".csv");
    {
        TrajectoryWriter writer(path);
        writer.write(hand_made(), 0.5);
        // Flushed at once: the rows are on disk before the writer closes.
        const auto lines = lines_of(path);
        ASSERT_EQ(lines.size(), 3u);
        EXPECT_EQ(lines[0], "strain,fiber,x,y,z,px,py,pz,end_to_end");
        EXPECT_EQ(lines[1], "0.5,0,1.5,2,3,1,0,0,1");
        // Fiber 1: trapezoidal centre (0.25 (0,0,0) + 0.5 (0.5,0,0) + 0.25 (0.5,0.5,0)) =
        // (0.375, 0.125, 0); end-to-end |(0.5, 0.5, 0)| = sqrt(1/2), direction (1, 1, 0)/sqrt 2.
        const double r = std::sqrt(0.5);
        const std::string row = lines[2];
        EXPECT_EQ(row.substr(0, 18), "0.5,1,0.375,0.125,");
        std::vector<double> cells;
        for (std::size_t at = 0; at != std::string::npos;) {
            const std::size_t next = row.find(',', at);
            cells.push_back(std::stod(row.substr(at, next - at)));
            at = next == std::string::npos ? next : next + 1;
        }
        ASSERT_EQ(cells.size(), 9u);
        EXPECT_EQ(cells[4], 0.0);
        EXPECT_DOUBLE_EQ(cells[5], r);
        EXPECT_DOUBLE_EQ(cells[6], cells[5]);
        EXPECT_DOUBLE_EQ(cells[8], r);
        writer.write(hand_made(), 0.75);
        EXPECT_EQ(lines_of(path).size(), 5u);
    }
    {
        // A resumed run appends without a second header.
        TrajectoryWriter writer(path, true);
        writer.write(hand_made(), 1.0);
    }
    const auto lines = lines_of(path);
    ASSERT_EQ(lines.size(), 7u);
    EXPECT_EQ(lines[5].substr(0, 4), "1,0,");
    fs::remove(path);
}

TEST(Trajectories, UnwritablePathIsAnIoError) {
    EXPECT_THROW(TrajectoryWriter("/nonexistent_dir_fibershear/trajectories.csv"), IoError);
}
