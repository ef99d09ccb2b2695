#include "grid/Field.hpp"
#include "grid/StaggeredGrid.hpp"

#include <gtest/gtest.h>

using namespace fibershear;

TEST(StaggeredGrid, CoordinatesOfEachLocation) {
    const StaggeredGrid grid(12, 20, 10, 0.25);
    EXPECT_DOUBLE_EQ(grid.lx(), 3.0);
    EXPECT_DOUBLE_EQ(grid.ly(), 5.0);
    EXPECT_DOUBLE_EQ(grid.lz(), 2.5);
    EXPECT_DOUBLE_EQ(grid.coordinate(Location::FaceX, 0, 3), 0.75);
    EXPECT_DOUBLE_EQ(grid.coordinate(Location::FaceX, 1, 3), 0.875);
    EXPECT_DOUBLE_EQ(grid.coordinate(Location::FaceY, 1, 0), 0.0);
    EXPECT_DOUBLE_EQ(grid.coordinate(Location::FaceY, 1, 20), 5.0);
    EXPECT_EQ(grid.points(Location::FaceY, 1), 21);
    EXPECT_EQ(grid.points(Location::FaceX, 1), 20);
}

TEST(Field, GhostLayersAndXFastestStorage) {
    const StaggeredGrid grid(4, 3, 2, 1.0);
    FaceYField v(grid);
    EXPECT_EQ(v.nj(), 4);
    EXPECT_EQ(v.size(), static_cast<std::size_t>(6 * 6 * 4));
    EXPECT_EQ(v.index(1, 0, 0) - v.index(0, 0, 0), 1);
    EXPECT_EQ(v.index(0, 1, 0) - v.index(0, 0, 0), v.stride_j());
    EXPECT_EQ(v.index(-1, -1, -1), 0);
    v(3, 3, 1) = 2.0;
    EXPECT_EQ(v.data()[v.index(3, 3, 1)], 2.0);
}
