#include "farm/core/fnv1a.h"

#include <gtest/gtest.h>

#include <string>

// The published FNV-1a test vectors (Fowler, Noll, Vo; draft-eastlake-fnv):
// every session name, port and change check rests on these values not moving.
TEST(Fnv1a, GivesThePublishedValues) {
  EXPECT_EQ(farm::fnv1a32(""), 0x811c9dc5u);
  EXPECT_EQ(farm::fnv1a32("a"), 0xe40c292cu);
  EXPECT_EQ(farm::fnv1a32("foobar"), 0xbf9cf968u);

  EXPECT_EQ(farm::Fnv1a64{}.value(), 0xcbf29ce484222325ull);
  farm::Fnv1a64 a;
  a.add("a");
  EXPECT_EQ(a.value(), 0xaf63dc4c8601ec8cull);
  farm::Fnv1a64 foobar;
  foobar.add("foobar");
  EXPECT_EQ(foobar.value(), 0x85944171f73967e8ull);
}

TEST(Fnv1a, PiecesHashAsTheirConcatenation) {
  farm::Fnv1a64 pieces;
  pieces.add("foo");
  pieces.add(std::string("bar"));
  farm::Fnv1a64 whole;
  whole.add("foobar", 6);
  EXPECT_EQ(pieces.value(), whole.value());
}
