#include "symfm6d/eval/paired.h"

#include "symfm6d/core/check.h"
#include "symfm6d/eval/instances.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace symfm6d::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Four non-symmetric objects of one image with these ADD = ADD-S errors.
std::vector<InstanceRecord> Arm(const std::vector<double>& errors) {
  std::vector<InstanceRecord> records;
  for (size_t i = 0; i < errors.size(); ++i) {
    InstanceRecord r;
    r.key = {1, 6, static_cast<int>(i) + 2, 0};
    r.add_m = r.adds_m = errors[i];
    r.kp_err_m = r.kp_err_nearest_hyp_m = std::nan("");
    records.push_back(r);
  }
  return records;
}

const PairedDifference& Row(const std::vector<PairedDifference>& rows,
                            const std::string& subset,
                            const std::string& metric) {
  for (const PairedDifference& d : rows) {
    if (d.subset == subset && d.metric == metric) return d;
  }
  throw std::runtime_error("no row " + subset + " " + metric);
}

// VOCap AUC by hand (auc.h): A's sorted errors 5, 5 cm and two misses give
// (0.05·1/4 + 0.05·2/4) / 0.1 = 37.5; B's four 1 cm errors (0.01·1/4 + 0.09·1) / 0.1 = 92.5.
TEST(ComparePaired, ADifferenceKnownByHandWithAnIntervalThatExcludesZero) {
  const auto rows = ComparePaired({Arm({0.05, kInf, 0.05, kInf})}, {Arm({0.01, 0.01, 0.01, 0.01})});
  ASSERT_EQ(rows.size(), 4u);  // all and non-symmetric, two metrics each; no symmetric object.
  const PairedDifference& d = Row(rows, "all", "ADD-S AUC");
  EXPECT_EQ(d.instances, 4);
  EXPECT_NEAR(d.a_mean, 37.5, 1e-9);
  EXPECT_NEAR(d.b_mean, 92.5, 1e-9);
  EXPECT_NEAR(d.difference, 55.0, 1e-9);
  // Resampled, A has 0 to 4 misses: its AUC lies in [0, 62.5], B stays 92.5.
  EXPECT_GE(d.ci_low, 30.0 - 1e-9);
  EXPECT_LE(d.ci_high, 92.5 + 1e-9);
  EXPECT_LT(d.ci_low, d.difference);
  EXPECT_GT(d.ci_high, d.difference);
  EXPECT_TRUE(d.significant);
  EXPECT_EQ(d.seed_sd, 0.0);
}

TEST(ComparePaired, IdenticalArmsShowNoEffect) {
  const std::vector<InstanceRecord> same = Arm({0.02, 0.07, kInf, 0.001});
  for (const PairedDifference& d : ComparePaired({same, same}, {same, same})) {
    EXPECT_EQ(d.difference, 0.0);
    EXPECT_EQ(d.ci_low, 0.0);
    EXPECT_EQ(d.ci_high, 0.0);
    EXPECT_FALSE(d.significant);
  }
}

// Seed 0: B better by 55; seed 1: B worse by 1.5 (A 92.5; B's four 1.2 cm: 91.0). The interval
// of the mean excludes 0, but the seeds disagree: no effect is claimed.
TEST(ComparePaired, SeedsThatDisagreeInSignClaimNoEffect) {
  const auto rows =
      ComparePaired({Arm({0.05, kInf, 0.05, kInf}), Arm({0.01, 0.01, 0.01, 0.01})},
                    {Arm({0.01, 0.01, 0.01, 0.01}), Arm({0.012, 0.012, 0.012, 0.012})});
  const PairedDifference& d = Row(rows, "all", "ADD(-S) AUC");
  ASSERT_EQ(d.difference_per_seed.size(), 2u);
  EXPECT_NEAR(d.difference_per_seed[0], 55.0, 1e-9);
  EXPECT_NEAR(d.difference_per_seed[1], -1.5, 1e-9);
  EXPECT_NEAR(d.difference, 26.75, 1e-9);
  EXPECT_NEAR(d.seed_sd, std::sqrt(2 * 28.25 * 28.25), 1e-9);
  EXPECT_GT(d.ci_low, 0.0);
  EXPECT_FALSE(d.significant);
}

TEST(ComparePaired, SymmetricObjectsAreScoredApartAndAddSSelected) {
  std::vector<InstanceRecord> a = Arm({0.01, 0.01, 0.01, 0.01});
  std::vector<InstanceRecord> b = a;
  a[0].symmetric = b[0].symmetric = true;
  b[0].add_m = kInf;  // A wrong symmetric pose: ADD fails, ADD-S (and so ADD(-S)) does not.
  const auto rows = ComparePaired({a}, {b});
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(Row(rows, "symmetric", "ADD(-S) AUC").instances, 1);
  EXPECT_EQ(Row(rows, "symmetric", "ADD(-S) AUC").difference, 0.0);
  EXPECT_EQ(Row(rows, "non-symmetric", "ADD-S AUC").instances, 3);
}

TEST(ComparePaired, DifferentObjectListsAreRefused) {
  std::vector<InstanceRecord> b = Arm({0.01, 0.01, 0.01, 0.01});
  b[2].key.class_id = 40;
  try {
    ComparePaired({Arm({0.01, 0.01, 0.01, 0.01})}, {b});
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("arm B seed 0 lists scene 1 image 6 class 5"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("one common list"), std::string::npos);
  }
  EXPECT_THROW(ComparePaired({Arm({0.01, 0.01, 0.01})}, {Arm({0.01, 0.01, 0.01, 0.02})}),
               core::Error);
  EXPECT_THROW(ComparePaired({Arm({0.01})}, {Arm({0.01}), Arm({0.01})}), core::Error);
}

TEST(InstancesCsv, RoundTripsMissesAndRefusesBadFiles) {
  std::vector<InstanceRecord> records = Arm({0.0123456789012345, kInf, 0.5, 0});
  records[1].symmetric = true;
  records[0].kp_err_m = 0.031;
  records[0].kp_err_nearest_hyp_m = 0.004;
  const std::string path = ::testing::TempDir() + "/instances.csv";
  WriteInstancesCsv(path, records);
  const std::vector<InstanceRecord> back = ReadInstancesCsv(path);
  ASSERT_EQ(back.size(), records.size());
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(back[i].key, records[i].key);
    EXPECT_EQ(back[i].symmetric, records[i].symmetric);
    EXPECT_EQ(back[i].add_m, records[i].add_m);
    EXPECT_EQ(back[i].adds_m, records[i].adds_m);
  }
  EXPECT_EQ(back[0].kp_err_nearest_hyp_m, 0.004);
  EXPECT_TRUE(std::isnan(back[1].kp_err_m));

  auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(path) << text;
    try {
      ReadInstancesCsv(path);
    } catch (const core::Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string header = InstancesCsv({});
  EXPECT_NE(error_of("scene,im\n").find("instances.csv:1: expected the header"), std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,0,0,0.1,0.1,nan\n").find(":2: 8 fields, expected 9"),
            std::string::npos);
  EXPECT_NE(error_of(header + "1,2,x,0,0,0.1,0.1,nan,nan\n").find("'x' is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,0,0,-1,0.1,nan,nan\n").find("must be >= 0"),
            std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,0,0,1,1,nan,nan\n1,2,3,0,0,2,2,nan,nan\n").find("twice"),
            std::string::npos);
  EXPECT_NE(error_of("").find("is empty"), std::string::npos);
}

}  // namespace
}  // namespace symfm6d::eval
