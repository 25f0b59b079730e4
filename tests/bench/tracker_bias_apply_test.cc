// The recorded tracker's bias field on synthetic tracks (tracker_bias_apply.h): every tracker
// point moves by the field at it, the ground truth stays, and the throws' key changes with the
// field's coefficients (not with the file's samples); without a field nothing changes.
#include "tracker_bias_apply.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "evtraj/calib/tracker_bias.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/config.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;

// A field over u 10..290, v 20..140 whose coefficients grow along u and v (so it is not a shift).
calib::TrackerBiasField Field(double scale) {
  calib::TrackerBiasField f({10, 290, 20, 140}, 4, 2);
  Eigen::VectorXd c(f.Size());
  for (int i = 0; i < f.Size(); ++i) c[i] = scale * std::sin(0.7 * i);
  f.set_coefficients(c);
  return f;
}

fs::path WriteField(const calib::TrackerBiasField& f, const std::string& name, double step) {
  const fs::path p = fs::path(::testing::TempDir()) / name;
  std::ofstream(p) << f.ToJson(step).dump(2);
  return p;
}

std::vector<TrackedThrow> Throws() {
  std::vector<TrackedThrow> out(2);
  for (int i = 0; i < 30; ++i) {
    out[0].track.push_back({1000 * i, 280.0 - 9 * i, 40.0 + 3 * i});
    out[1].track.push_back({1000 * i, 20.0 + 8 * i, 130.0 - 2 * i});
  }
  for (TrackedThrow& t : out) t.truth = t.track;
  return out;
}

StageOutput Tracked() {
  StageOutput t;
  t.key.hash = "0123456789abcdef";
  return t;
}

TEST(TrackerBiasApply, MovesEveryTrackerPointByTheFieldAndKeysTheThrows) {
  const calib::TrackerBiasField field = Field(1.5);
  BenchConfig c;
  c.tracker_bias = WriteField(field, "bias_a.json", 8.0);
  std::vector<TrackedThrow> throws = Throws();
  const std::vector<TrackedThrow> before = throws;
  StageOutput tracked = Tracked();
  ApplyTrackerBias(c, &tracked, &throws);
  double moved = 0;
  for (size_t k = 0; k < throws.size(); ++k) {
    for (size_t i = 0; i < throws[k].track.size(); ++i) {
      const TrackPoint& a = before[k].track[i];
      const TrackPoint& b = throws[k].track[i];
      const Eigen::Vector2d d = field.At(a.u_px, a.v_px);
      EXPECT_EQ(b.t_us, a.t_us);
      EXPECT_DOUBLE_EQ(b.u_px, a.u_px + d.x());
      EXPECT_DOUBLE_EQ(b.v_px, a.v_px + d.y());
      moved += d.norm();
      EXPECT_EQ(throws[k].truth[i].u_px, before[k].truth[i].u_px);
      EXPECT_EQ(throws[k].truth[i].v_px, before[k].truth[i].v_px);
    }
  }
  EXPECT_GT(moved / 60, 0.3);
  EXPECT_NE(tracked.key.hash, Tracked().key.hash);

  // the same coefficients written with other samples: the same key; another field: another
  StageOutput same = Tracked(), other = Tracked();
  std::vector<TrackedThrow> t2 = Throws(), t3 = Throws();
  c.tracker_bias = WriteField(field, "bias_b.json", 4.0);
  ApplyTrackerBias(c, &same, &t2);
  EXPECT_EQ(same.key.hash, tracked.key.hash);
  c.tracker_bias = WriteField(Field(1.6), "bias_c.json", 8.0);
  ApplyTrackerBias(c, &other, &t3);
  EXPECT_NE(other.key.hash, tracked.key.hash);
}

TEST(TrackerBiasApply, WithoutAFieldNothingChanges) {
  BenchConfig c;
  std::vector<TrackedThrow> throws = Throws();
  StageOutput tracked = Tracked();
  ApplyTrackerBias(c, &tracked, &throws);
  EXPECT_EQ(tracked.key.hash, Tracked().key.hash);
  EXPECT_EQ(throws[0].track[5].u_px, Throws()[0].track[5].u_px);
}

TEST(TrackerBiasApply, AMalformedFieldNamesItsFile) {
  BenchConfig c;
  c.tracker_bias = fs::path(::testing::TempDir()) / "bias_bad.json";
  std::ofstream(c.tracker_bias) << R"({"format": "evtraj-tracker-bias", "cells": [4]})";
  std::vector<TrackedThrow> throws = Throws();
  StageOutput tracked = Tracked();
  try {
    ApplyTrackerBias(c, &tracked, &throws);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bias_bad.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evtraj::study
