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

TEST(TimeSeries, GapInTheNumberingIsNamed) {
  const auto gap = farm::numberingGap({"/d/step_0.vdb", "/d/step_1.vdb", "/d/step_3.vdb"});
  ASSERT_TRUE(gap.has_value());
  EXPECT_EQ(gap->first, 0);
  EXPECT_EQ(gap->last, 3);
  EXPECT_EQ(gap->stride, 1);
  EXPECT_EQ(gap->missingCount, 1);
  EXPECT_EQ(gap->toString(), "numbered 0 to 3, without step_2.vdb");
  // Zero padding is kept; the stride is the greatest common difference.
  EXPECT_EQ(farm::numberingGap({"t0000.vdb", "t0010.vdb", "t0040.vdb"})->toString(),
            "numbered 0 to 40 in steps of 10, without t0020.vdb and t0030.vdb");
  // Many missing: the first three are named.
  EXPECT_EQ(farm::numberingGap({"s1.vdb", "s2.vdb", "s9.vdb"})->toString(),
            "numbered 1 to 9, without s3.vdb, s4.vdb, s5.vdb and 3 more");
  // A number in the folder name: the whole path is named.
  const auto inFolder = farm::numberingGap({"run1/a.vdb", "run2/a.vdb", "run4/a.vdb"});
  ASSERT_TRUE(inFolder.has_value());
  EXPECT_EQ(inFolder->missing, std::vector<std::string>{"run3/a.vdb"});
}

TEST(TimeSeries, NoGapNoWarning) {
  EXPECT_FALSE(farm::numberingGap({"step_0.vdb", "step_1.vdb", "step_2.vdb"}));
  EXPECT_FALSE(farm::numberingGap({"t00.vdb", "t10.vdb", "t20.vdb"})) << "an even stride is no gap";
  EXPECT_FALSE(farm::numberingGap({"step_9.vdb", "step_10.vdb"})) << "natural numbers of different widths";
  EXPECT_FALSE(farm::numberingGap({"one.vdb"}));
  EXPECT_FALSE(farm::numberingGap({"t1.vdb", "t3.vdb"})) << "two files set their own stride";
  EXPECT_FALSE(farm::numberingGap({"a1.vdb", "b3.vdb"})) << "different names: no single numbering";
  EXPECT_FALSE(farm::numberingGap({"r1_t1.vdb", "r2_t3.vdb"})) << "two numbers vary: no single numbering";
  EXPECT_FALSE(farm::numberingGap({"x1.vdb", "x99999999999999999999.vdb"})) << "not a step number";
}

TEST(TimeSeries, GlobWithAGapWarnsAndStillExpands) {
  iotest::TempDir dir;
  for (const char* n : {"step_0.vdb", "step_1.vdb", "step_3.vdb"}) iotest::writeText(dir.file(n), "x");
  std::vector<std::string> warnings;
  const auto files = expandTimeSeries("step_*.vdb", dir.path().string(), &warnings);
  EXPECT_EQ(files.size(), 3u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "time series: 'step_*.vdb' matches 3 files numbered 0 to 3, without step_2.vdb; "
                         "they become time steps 0 to 2");
  // An explicit list is taken as it is.
  warnings.clear();
  expandTimeSeries("step_0.vdb;step_3.vdb", dir.path().string(), &warnings);
  EXPECT_TRUE(warnings.empty());
}
