// The warm-up frame (session/warm_up.h): deterministic, finite, with contiguous superpoint ids, so that
// the network accepts it like a real frame.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "session/warm_up.h"

TEST(SessionWarmUp, SyntheticRoomFrameIsAValidDeterministicFrame) {
  const auto a = esam::session::synthetic_room_frame(5000, 1, 0.f),
             b = esam::session::synthetic_room_frame(5000, 1, 0.f);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.superpoints, b.superpoints);
  ASSERT_EQ(a.num_points(), 5000u);
  ASSERT_EQ(a.xyz.size(), 15000u);
  for (float v : a.xyz) ASSERT_TRUE(std::isfinite(v));
  const std::set<int32_t> ids(a.superpoints.begin(), a.superpoints.end());
  EXPECT_EQ(int32_t(ids.size()), a.num_superpoints);
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), a.num_superpoints - 1);
  EXPECT_GT(a.num_superpoints, 50);  // room-like: floor, walls and boxes in 0.5 m cells
  const auto shifted = esam::session::synthetic_room_frame(5000, 1, 0.1f);
  EXPECT_FLOAT_EQ(shifted.xyz[0], a.xyz[0] + 0.1f);
}
