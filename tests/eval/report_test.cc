#include "symfm6d/eval/report.h"

#include "symfm6d/core/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace symfm6d::eval {
namespace {

using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Three classes, 13 symmetric; class 7 has no name; one missed instance.
MetricSummary ExampleSummary() {
  std::vector<InstanceErrors> instances;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> error(0.0, 0.12);
  for (int class_id : {2, 7, 13}) {
    for (int k = 0; k < 20 + class_id; ++k) instances.push_back({class_id, error(rng), error(rng)});
  }
  instances.push_back({2, kInf, kInf});
  return SummarizeMetrics(instances, {13});
}

const std::map<int, std::string> kNames = {{2, "003_cracker_box"}, {13, "024_bowl"}};

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  std::string line;
  while (std::getline(stream, line)) lines.push_back(line);
  return lines;
}

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream stream(line);
  while (std::getline(stream, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

void ExpectRowEq(const MetricRow& actual, const MetricRow& expected, double tolerance) {
  EXPECT_EQ(actual.num_instances, expected.num_instances);
  EXPECT_NEAR(actual.adds_auc, expected.adds_auc, tolerance);
  EXPECT_NEAR(actual.add_or_adds_auc, expected.add_or_adds_auc, tolerance);
  EXPECT_NEAR(actual.adds_below, expected.adds_below, tolerance);
  EXPECT_NEAR(actual.add_or_adds_below, expected.add_or_adds_below, tolerance);
}

MetricRow RowFromCsv(const std::vector<std::string>& fields) {
  MetricRow row;
  row.num_instances = std::stoi(fields[3]);
  row.adds_auc = std::stod(fields[4]);
  row.add_or_adds_auc = std::stod(fields[5]);
  row.adds_below = std::stod(fields[6]);
  row.add_or_adds_below = std::stod(fields[7]);
  return row;
}

TEST(MetricsCsvTest, ParsesBackToTheSummary) {
  const MetricSummary summary = ExampleSummary();
  const std::vector<std::string> lines = SplitLines(MetricsCsv(summary, kNames, {13}));
  ASSERT_EQ(lines.size(), 1 + summary.per_class.size() + 2);
  EXPECT_EQ(lines[0],
            "class_id,name,symmetric,instances,adds_auc,add_s_auc,adds_below_2cm,add_s_below_2cm");
  size_t i = 1;
  for (const auto& [class_id, row] : summary.per_class) {
    const std::vector<std::string> fields = SplitCommas(lines[i++]);
    ASSERT_EQ(fields.size(), 8u) << lines[i - 1];
    EXPECT_EQ(fields[0], std::to_string(class_id));
    EXPECT_EQ(fields[1], class_id == 7 ? "7" : kNames.at(class_id));
    EXPECT_EQ(fields[2], class_id == 13 ? "1" : "0");
    ExpectRowEq(RowFromCsv(fields), row, 0.0);  // Lossless.
  }
  const std::vector<std::string> all = SplitCommas(lines[i++]);
  const std::vector<std::string> mean = SplitCommas(lines[i++]);
  ASSERT_EQ(all.size(), 8u);
  ASSERT_EQ(mean.size(), 8u);
  EXPECT_EQ(all[0], "all");
  EXPECT_EQ(mean[0], "mean");
  EXPECT_EQ(all[1], kPooledRowName);
  EXPECT_EQ(mean[1], kMeanRowName);
  ExpectRowEq(RowFromCsv(all), summary.all, 0.0);
  ExpectRowEq(RowFromCsv(mean), summary.mean_over_classes, 0.0);
}

TEST(MetricsCsvTest, QuotesNamesWithCommas) {
  const MetricSummary summary = ExampleSummary();
  const std::string csv = MetricsCsv(summary, {{2, "box, \"big\""}}, {});
  EXPECT_THAT(csv, HasSubstr("\n2,\"box, \"\"big\"\"\",0,"));
}

TEST(MetricsMarkdownTest, HasOneRowPerClassPlusTwoAndStarsSymmetricClasses) {
  const MetricSummary summary = ExampleSummary();
  const std::string markdown = MetricsMarkdown(summary, kNames, {13});
  std::vector<std::string> rows;
  for (const std::string& line : SplitLines(markdown)) {
    if (!line.empty() && line[0] == '|') rows.push_back(line);
  }
  // Header, separator, classes, pooled, mean.
  ASSERT_EQ(rows.size(), 2 + summary.per_class.size() + 2) << markdown;
  EXPECT_EQ(rows[0], "| class | instances | ADD-S AUC | ADD(-S) AUC | ADD-S <2cm | ADD(-S) <2cm |");
  EXPECT_THAT(rows[2], HasSubstr("| 003_cracker_box | 23 |"));
  EXPECT_THAT(rows[3], HasSubstr("| 7 | 27 |"));
  EXPECT_THAT(rows[4], HasSubstr("| 024_bowl* | 33 |"));
  EXPECT_THAT(rows[5], HasSubstr("| All (pooled) | 83 |"));
  EXPECT_THAT(rows[6], HasSubstr("| Mean over classes | 83 |"));
  EXPECT_EQ(markdown.find("cracker_box*"), std::string::npos);
  char expected[64];
  std::snprintf(expected, sizeof(expected), "| %.2f |", summary.all.adds_auc);
  EXPECT_THAT(rows[5], HasSubstr(expected));
  std::snprintf(expected, sizeof(expected), "| %.2f |", summary.per_class.at(13).add_or_adds_below);
  EXPECT_THAT(rows[4], HasSubstr(expected));
}

TEST(MetricsMarkdownTest, EscapesPipesInNames) {
  const std::string markdown = MetricsMarkdown(ExampleSummary(), {{2, "a|b"}}, {});
  EXPECT_THAT(markdown, HasSubstr("| a\\|b | 23 |"));
  EXPECT_EQ(markdown.find('*'), std::string::npos);
}

TEST(MetricsJsonTest, RoundTripsThroughText) {
  const MetricSummary summary = ExampleSummary();
  const nlohmann::json json = MetricsJson(summary, kNames, {13});
  const nlohmann::json parsed = nlohmann::json::parse(json.dump(2));
  EXPECT_EQ(parsed, json);
  ASSERT_EQ(parsed.at("classes").size(), 3u);
  EXPECT_EQ(parsed["classes"][0]["name"], "003_cracker_box");
  EXPECT_EQ(parsed["classes"][1]["name"], "7");
  EXPECT_EQ(parsed["classes"][2]["symmetric"], true);
  EXPECT_EQ(parsed["classes"][0]["symmetric"], false);
  EXPECT_EQ(parsed["all"]["name"], kPooledRowName);
  const MetricSummary back = MetricSummaryFromJson(parsed);
  ASSERT_EQ(back.per_class.size(), summary.per_class.size());
  for (const auto& [class_id, row] : summary.per_class) {
    ASSERT_EQ(back.per_class.count(class_id), 1u);
    ExpectRowEq(back.per_class.at(class_id), row, 0.0);
  }
  ExpectRowEq(back.all, summary.all, 0.0);
  ExpectRowEq(back.mean_over_classes, summary.mean_over_classes, 0.0);
}

TEST(MetricsJsonTest, FromJsonNamesAMissingKey) {
  nlohmann::json json = MetricsJson(ExampleSummary(), kNames, {13});
  json["classes"][1].erase("adds_auc");
  try {
    MetricSummaryFromJson(json);
    ADD_FAILURE() << "no error";
  } catch (const core::Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("classes[1] lacks \"adds_auc\""));
  }
}

TEST(AccuracyCurveTest, IsMonotonicWithExpectedEndpoints) {
  std::vector<double> errors = {0.01, 0.02, 0.03, 0.2, kInf};
  const auto curve = AccuracyCurve(errors, 0.1, 101);
  ASSERT_EQ(curve.size(), 101u);
  EXPECT_EQ(curve.front().first, 0.0);
  EXPECT_EQ(curve.front().second, 0.0);
  EXPECT_EQ(curve.back().first, 0.1);
  EXPECT_DOUBLE_EQ(curve.back().second, 60.0);  // 0.2 and inf are missed.
  for (size_t i = 1; i < curve.size(); ++i) {
    EXPECT_GT(curve[i].first, curve[i - 1].first);
    EXPECT_GE(curve[i].second, curve[i - 1].second);
  }
  // At t = 0.025 two of five errors are <= t, as AccuracyBelow.
  EXPECT_NEAR(curve[25].first, 0.025, 1e-15);
  EXPECT_DOUBLE_EQ(curve[25].second, 40.0);
  EXPECT_DOUBLE_EQ(curve[25].second, AccuracyBelow(errors, 0.025));
}

TEST(AccuracyCurveTest, AreaMatchesYcbAuc) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> error(0.0, 0.13);
  std::vector<double> errors;
  for (int i = 0; i < 500; ++i) errors.push_back(error(rng) * error(rng) / 0.13);
  errors.push_back(kInf);
  const double max_threshold = 0.1;
  const auto curve = AccuracyCurve(errors, max_threshold, 101);
  double area = 0;
  for (size_t i = 1; i < curve.size(); ++i) {
    area += 0.5 * (curve[i].second + curve[i - 1].second) * (curve[i].first - curve[i - 1].first);
  }
  area /= max_threshold;
  const double auc = YcbAuc(errors, max_threshold);
  EXPECT_GT(auc, 30.0);
  EXPECT_NEAR(area, auc, 1.0);
}

TEST(AccuracyCurveTest, AllMissedIsZero) {
  const auto curve = AccuracyCurve({kInf, 0.5}, 0.1, 11);
  ASSERT_EQ(curve.size(), 11u);
  for (const auto& [t, accuracy] : curve) EXPECT_EQ(accuracy, 0.0) << t;
}

TEST(AccuracyCurveTest, RejectsBadInput) {
  EXPECT_THROW(AccuracyCurve({}, 0.1), core::Error);
  EXPECT_THROW(AccuracyCurve({std::nan("")}, 0.1), core::Error);
  EXPECT_THROW(AccuracyCurve({-0.01}, 0.1), core::Error);
  EXPECT_THROW(AccuracyCurve({0.01}, 0.0), core::Error);
  EXPECT_THROW(AccuracyCurve({0.01}, 0.1, 1), core::Error);
}

}  // namespace
}  // namespace symfm6d::eval
