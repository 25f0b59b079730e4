#include "evtraj/study/study_results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "evtraj/core/util/error.h"

namespace evtraj::study {
namespace {

using json = nlohmann::json;

// A committed results.json (the ci study's): the typed view must hold what the JSON holds.
json CommittedResults() {
  std::ifstream in(std::filesystem::path(EVTRAJ_SOURCE_DIR) / "results/ci/results.json");
  EXPECT_TRUE(in.good());
  return json::parse(in);
}

TEST(StudyResults, TypedViewHoldsEveryFigureOfTheJson) {
  const json raw = CommittedResults();
  const StudyResults r = ParseStudyResults(raw);
  EXPECT_EQ(r.main_run, raw["main_run"].get<std::string>());
  ASSERT_EQ(r.runs.size(), raw["runs"].size());
  int scores = 0;
  for (const auto& [label, run] : raw["runs"].items()) {
    const RunResult& typed = r.Run(label);
    EXPECT_EQ(typed.w_in, run["w_in"].get<int>());
    EXPECT_EQ(typed.strategy, run["strategy"].get<std::string>());
    EXPECT_DOUBLE_EQ(typed.rates.mean_hz, run["rates"]["mean_hz"].get<double>());
    for (const auto& [predictor, score] : run["test"].items()) {
      const ScoreResult* s = typed.Score("test", predictor);
      ASSERT_NE(s, nullptr) << label << " " << predictor;
      EXPECT_DOUBLE_EQ(s->spatial_rmse_px, score["spatial_rmse_px"].get<double>());
      EXPECT_DOUBLE_EQ(s->temporal_rmse_ms, score["temporal_rmse_ms"].get<double>());
      if (score.contains("over") && score["over"]["spatial_rmse_px"]["n"].get<int>() > 1) {
        EXPECT_DOUBLE_EQ(s->Spread("spatial_rmse_px"),
                         score["over"]["spatial_rmse_px"]["std"].get<double>());
      }
      ++scores;
    }
  }
  EXPECT_GT(scores, 0);
  ASSERT_EQ(r.comparisons.size(), raw["comparisons"].size());
  for (size_t i = 0; i < r.comparisons.size(); ++i) {
    EXPECT_EQ(r.comparisons[i].verdict, raw["comparisons"][i]["verdict"].get<std::string>());
    if (raw["comparisons"][i].contains("comparison")) {
      EXPECT_DOUBLE_EQ(r.comparisons[i].difference.value,
                       raw["comparisons"][i]["comparison"]["difference"]["value"].get<double>());
    }
  }
  EXPECT_EQ(r.figures.at("fig5a").size(), raw["figures"]["fig5a"].size());
  EXPECT_EQ(r.timings_s.size(), raw["timings_s"].size());
  if (raw.contains("sim_to_real")) {
    ASSERT_TRUE(r.has_sim_to_real);
    EXPECT_DOUBLE_EQ(r.sim_to_real.models.at("trained_on_recorded").spatial_rmse_px,
                     raw["sim_to_real"]["trained_on_recorded"]["spatial_rmse_px"].get<double>());
  }
  if (raw.contains("fidelity")) {
    EXPECT_EQ(r.fidelity.rows.size(), raw["fidelity"]["rows"].size());
  }
}

// The default study's by-throw table (sim_to_real.excess_by_throw) comes through typed, NaN for
// a null (an untested row).
TEST(StudyResults, TypedViewHoldsTheByThrowTable) {
  std::ifstream in(std::filesystem::path(EVTRAJ_SOURCE_DIR) / "results/default/results.json");
  ASSERT_TRUE(in.good());
  const json raw = json::parse(in);
  ASSERT_TRUE(raw["sim_to_real"].contains("excess_by_throw"));
  const json& e = raw["sim_to_real"]["excess_by_throw"];
  const ExcessByThrowResult& t = ParseStudyResults(raw).sim_to_real.excess_by_throw;
  EXPECT_EQ(t.a, e["a"].get<std::string>());
  EXPECT_EQ(t.throws, e["throws"].get<int>());
  ASSERT_EQ(t.rows.size(), e["rows"].size());
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const json& row = e["rows"][i];
    EXPECT_EQ(t.rows[i].statistic, row["statistic"].get<std::string>());
    for (const char* side : {"value", "distance"}) {
      const ThrowAssociationResult& a =
          std::string(side) == "value" ? t.rows[i].value : t.rows[i].distance;
      EXPECT_EQ(a.throws, row[side]["throws"].get<int>());
      if (row[side]["rho"].is_null()) {
        EXPECT_TRUE(std::isnan(a.rho));
      } else {
        EXPECT_DOUBLE_EQ(a.rho, row[side]["rho"].get<double>());
        EXPECT_DOUBLE_EQ(a.p_holm, row[side]["p_holm"].get<double>());
        EXPECT_GE(a.p_holm, a.p);  // Holm never lowers a p
      }
    }
  }
}

TEST(StudyResults, WrongTypeIsAnErrorNamingTheField) {
  json raw = CommittedResults();
  const std::string label = raw["main_run"].get<std::string>();
  raw["runs"][label]["test"]["lstm"]["spatial_rmse_px"] = "2.4";
  try {
    ParseStudyResults(raw);
    FAIL() << "a string RMSE was accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/runs/" + label + "/test/lstm/spatial_rmse_px"), std::string::npos)
        << what;
    EXPECT_NE(what.find("a number"), std::string::npos) << what;
  }
  EXPECT_THROW(ParseStudyResults(json::array()), Error);
}

TEST(StudyResults, NullNumbersAreNanAndAbsentSectionsStayEmpty) {
  // nlohmann writes NaN as null: read back, it is NaN again, not an error.
  json raw = {
      {"main_run", "r"},
      {"runs",
       {{"r", {{"strategy", "spatial"}, {"test", {{"lstm", {{"spatial_rmse_px", nullptr}}}}}}}}}};
  const StudyResults r = ParseStudyResults(raw);
  EXPECT_TRUE(std::isnan(r.Run("r").Score("test", "lstm")->spatial_rmse_px));
  EXPECT_EQ(r.Run("r").Score("test", "ballistic"), nullptr);
  EXPECT_FALSE(r.has_sim_to_real);
  EXPECT_TRUE(r.comparisons.empty());
  EXPECT_TRUE(r.endpoint.is_null());
  EXPECT_THROW(r.Run("missing"), Error);
}

}  // namespace
}  // namespace evtraj::study
