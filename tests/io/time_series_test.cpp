// Time series specs: a path, a glob in natural order, a ';' list, errors.
#include <gtest/gtest.h>

#include "farm/core/time_series.h"
#include "io_test_util.h"

using farm::expandTimeSeries;

TEST(TimeSeries, GlobSortsNaturally) {
  iotest::TempDir dir;
  for (const char* n : {"step10.vdb", "step2.vdb", "step1.vdb", "other.txt", "step002b.vdb"})
    iotest::writeText(dir.file(n), "x");
  const auto files = expandTimeSeries("step*.vdb", dir.path().string());
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0], dir.file("step1.vdb"));
  EXPECT_EQ(files[1], dir.file("step2.vdb"));
  EXPECT_EQ(files[2], dir.file("step002b.vdb"));
  EXPECT_EQ(files[3], dir.file("step10.vdb"));
}

TEST(TimeSeries, SinglePathAndListKeepTheirOrder) {
  iotest::TempDir dir;
  for (const char* n : {"a.vdb", "b1.vdb", "b2.vdb"}) iotest::writeText(dir.file(n), "x");
  EXPECT_EQ(expandTimeSeries("a.vdb", dir.path().string()), std::vector<std::string>{dir.file("a.vdb")});
  const auto list = expandTimeSeries("b*.vdb; a.vdb ;", dir.path().string());
  EXPECT_EQ(list, (std::vector<std::string>{dir.file("b1.vdb"), dir.file("b2.vdb"), dir.file("a.vdb")}));
  // An absolute path ignores the base folder.
  EXPECT_EQ(expandTimeSeries(dir.file("a.vdb"), "/nowhere"), std::vector<std::string>{dir.file("a.vdb")});
}

TEST(TimeSeries, NothingMatchingIsAnError) {
  iotest::TempDir dir;
  EXPECT_THROW(expandTimeSeries("step*.vdb", dir.path().string()), std::runtime_error);
  EXPECT_THROW(expandTimeSeries("missing.vdb", dir.path().string()), std::runtime_error);
  EXPECT_THROW(expandTimeSeries(" ; ", dir.path().string()), std::runtime_error);
  try {
    expandTimeSeries("step*.vdb", dir.path().string());
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.file("step*.vdb")), std::string::npos) << e.what();
  }
}

TEST(TimeSeries, NaturalLess) {
  EXPECT_TRUE(farm::naturalLess("t2", "t10"));
  EXPECT_FALSE(farm::naturalLess("t10", "t2"));
  EXPECT_TRUE(farm::naturalLess("a", "b"));
  EXPECT_TRUE(farm::naturalLess("t7", "t007"));
  EXPECT_FALSE(farm::naturalLess("t7", "t7"));
}
