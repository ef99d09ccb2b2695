#include "fibers/FiberSet.hpp"

#include <gtest/gtest.h>

using namespace fibershear;

TEST(FiberSet, CenterAndEndToEndOfAStraightFiber) {
    FiberSet fibers(2, 5);
    for (int p = 0; p < 5; ++p) {
        fibers.position.set(fibers.index(1, p), {1.0 + 0.25 * p, 2.0, 3.0});
    }
    const Vec3 c = fibers.center(1);
    EXPECT_DOUBLE_EQ(c.x, 1.5);
    EXPECT_DOUBLE_EQ(c.y, 2.0);
    EXPECT_DOUBLE_EQ(fibers.end_to_end(1).x, 1.0);
    EXPECT_EQ(fibers.tension.size(), 8u);
}
