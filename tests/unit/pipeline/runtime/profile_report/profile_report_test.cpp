// SPDX-License-Identifier: MIT
// The deadline profile's report formats, from histograms whose contents the test knows.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "linenav/pipeline/runtime/profile.hpp"

namespace linenav::pipeline {
namespace {

// 1000 samples: 1 ms .. 1000 ms in 1 ms steps, so the q-quantile is q seconds.
// (The histogram is neither copyable nor movable: it is filled in place.)
void fillLinear(core::LatencyHistogram& h) {
  for (int i = 1; i <= 1000; ++i) h.record(i * 1e-3);
}

// A bucket is 10^(1/24) ~ 1.1 wide: a percentile is the upper edge of its bucket, so it
// lies in [true, true * 1.1].
void expectWithinBucket(double got, double truth) {
  EXPECT_GE(got, truth * 0.999) << "percentile below the true value";
  EXPECT_LE(got, truth * 1.101) << "percentile more than one bucket above the true value";
}

ProfileReport knownReport() {
  core::LatencyHistogram h;
  fillLinear(h);
  core::LatencyHistogram fast;
  for (int i = 0; i < 100; ++i) fast.record(2e-3);
  ProfileReport r;
  r.source = "sim:room";
  r.requested_s = 5.0;
  r.measured_s = 5.0;
  r.fps = 30.0;
  r.deadline_s = 1.0 / 6.0;
  r.frames = 150;
  r.commands_sent = 140;
  r.deadline_misses = 3;
  r.longest_miss_run = 2;
  r.drops = 1;
  r.stages.push_back(latencyProfile("acquire", "a", fast));
  r.stages.push_back(latencyProfile("extract", "b", h));
  r.stages.push_back(latencyProfile("match", "c", h));
  r.stages.push_back(latencyProfile("control", "d", fast));
  r.end_to_end = latencyProfile("end_to_end", "e", h);
  r.end_to_end_pipeline = latencyProfile("end_to_end_pipeline", "f", h);
  r.period = latencyProfile("period", "g", fast);
  r.capture_interval = {0.0334, 0.0004, 0.0329, 0.0361, 0.0028, 149};
  return r;
}

TEST(ProfileReport, PercentilesOfAKnownHistogramLieWithinOneBucketOfTheTruth) {
  core::LatencyHistogram h;
  fillLinear(h);
  const Percentiles p = percentilesOf(h);
  EXPECT_EQ(p.count, 1000u);
  expectWithinBucket(p.p50_s, 0.500);
  expectWithinBucket(p.p90_s, 0.900);
  expectWithinBucket(p.p99_s, 0.990);
  expectWithinBucket(p.p999_s, 0.999);
  EXPECT_DOUBLE_EQ(p.max_s, 1.0);
}

TEST(ProfileReport, LatencyProfileKeepsEveryBucketCount) {
  core::LatencyHistogram h;
  fillLinear(h);
  const LatencyProfile l = latencyProfile("x", "y", h);
  ASSERT_EQ(l.buckets.size(), static_cast<std::size_t>(core::LatencyHistogram::kBuckets));
  std::uint64_t total = 0;
  for (std::uint64_t c : l.buckets) total += c;
  EXPECT_EQ(total, 1000u);
  // Each sample is counted in the bucket whose edges enclose it (24 log buckets a decade
  // from 1 us); a sample within rounding of an edge may be on either side of it.
  std::vector<std::uint64_t> expected(l.buckets.size(), 0);
  for (int i = 1; i <= 1000; ++i) {
    const double s = i * 1e-3;
    ++expected[static_cast<std::size_t>(1 + static_cast<int>(std::floor((std::log10(s) + 6.0) * 24)))];
  }
  for (std::size_t b = 1; b + 1 < expected.size(); ++b) {
    EXPECT_EQ(l.buckets[b], expected[b]) << "bucket " << b << " up to "
                                         << core::LatencyHistogram::bucketUpperEdge(static_cast<int>(b)) << " s";
    if (l.buckets[b] > 0) {
      EXPECT_GE(core::LatencyHistogram::bucketUpperEdge(static_cast<int>(b)), 1e-3 * 0.999);
    }
  }
}

TEST(ProfileReport, JsonHasTheIssuesKeysWithTheMeasuredValues) {
  const nlohmann::json j = toJson(knownReport());
  for (const char* key : {"frames", "deadline_misses", "longest_miss_run", "drops", "end_to_end_p50_s",
                          "end_to_end_p99_s", "end_to_end_max_s", "stages"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames"].get<int>(), 150);
  EXPECT_EQ(j["deadline_misses"].get<int>(), 3);
  EXPECT_EQ(j["longest_miss_run"].get<int>(), 2);
  EXPECT_EQ(j["drops"].get<int>(), 1);
  expectWithinBucket(j["end_to_end_p50_s"].get<double>(), 0.5);
  expectWithinBucket(j["end_to_end_p99_s"].get<double>(), 0.99);
  EXPECT_DOUBLE_EQ(j["end_to_end_max_s"].get<double>(), 1.0);
  ASSERT_TRUE(j["stages"].is_object());
  for (const char* stage : {"acquire", "extract", "match", "control"}) {
    ASSERT_TRUE(j["stages"].contains(stage)) << stage;
    for (const char* key : {"p50_s", "p90_s", "p99_s", "p999_s", "max_s", "count"}) {
      EXPECT_TRUE(j["stages"][stage].contains(key)) << stage << "." << key;
    }
  }
  expectWithinBucket(j["stages"]["extract"]["p90_s"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j["capture_interval"]["max_jitter_s"].get<double>(), 0.0028);
  EXPECT_EQ(j["capture_interval"]["count"].get<int>(), 149);
  expectWithinBucket(j["stages"]["acquire"]["p50_s"].get<double>(), 2e-3);
  EXPECT_EQ(j["stages"]["acquire"]["count"].get<int>(), 100);
}

TEST(ProfileReport, TextNamesEveryStageAndTheCounters) {
  const std::string t = toText(knownReport());
  for (const char* s : {"acquire", "extract", "match", "control", "end_to_end", "period", "deadline misses 3",
                        "longest run 2", "drops 1", "max jitter 2.800 ms over 149 intervals"}) {
    EXPECT_NE(t.find(s), std::string::npos) << s << " missing from:\n" << t;
  }
  // The extract row's p50 in ms: the 0.5 s bucket's upper edge, 500.00 .. 550.
  EXPECT_NE(t.find(" 5"), std::string::npos);
}

TEST(ProfileReport, PngIsWrittenWithOnePanelPerStagePlusEndToEnd) {
  const std::string path = (std::filesystem::temp_directory_path() / "linenav_profile_test.png").string();
  std::filesystem::remove(path);
  const ProfileReport r = knownReport();
  writeHistogramPng(r, path);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << path << " was not written or not readable";
  // 4 stages + end-to-end; the pipeline's end-to-end is drawn only with a wire measurement.
  EXPECT_EQ(img.rows, 40 + 5 * 120 + 40);
  // The deadline line is red and the bars are drawn: count pixels of each colour.
  int red = 0;
  int bar = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (p[2] > 200 && p[1] < 40 && p[0] < 40) ++red;
      if (p == cv::Vec3b(180, 120, 40)) ++bar;
    }
  }
  EXPECT_GT(red, 5 * 80) << "the deadline line is missing from some panel";
  EXPECT_GT(bar, 1000) << "no histogram bars drawn";
  std::filesystem::remove(path);
}

TEST(ProfileReport, PngToAnUnwritablePathThrowsNamingIt) {
  const std::string path = "/nonexistent-dir/linenav/profile.png";
  try {
    writeHistogramPng(knownReport(), path);
    FAIL() << "no error for " << path;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::pipeline
