// Comparisons of rows of results files (compare_rows.h): the listed throws map to the ids of
// per_throw by the recorded files' sorted names, and bad input names the file and what is missing.
#include "evtraj/study/compare_rows.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "evtraj/core/util/error.h"
#include "per_throw_score.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("evtraj_compare_rows_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(ListedThrows, NamesMapToTheirIndexAndUnknownNamesAreErrors) {
  const std::vector<std::string> names = {"real_traj_00001", "real_traj_00002", "real_traj_00003"};
  const fs::path list = Write("list.txt", "# block\nreal_traj_00003.txt\n  real_traj_00001  \n");
  EXPECT_EQ(ListedThrows(list, names), (std::vector<int32_t>{2, 0}));
  const fs::path bad = Write("bad.txt", "real_traj_00002.txt\nreal_traj_00009.txt\n");
  try {
    ListedThrows(bad, names);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string() + ":2: 'real_traj_00009'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ListedThrows(Write("empty.txt", "# nothing\n"), names), Error);
  EXPECT_THROW(ListedThrows(fs::temp_directory_path() / "evtraj_no_such_list.txt", names), Error);
}

TEST(ScoreAt, FindsAScoreAndNamesTheFileAndPointerOtherwise) {
  const json results = {{"sim_to_real", {{"a", ScoreOf({1, 2})}, {"label", "x"}}}};
  const fs::path path = Write("results.json", results.dump());
  EXPECT_EQ(ScoreAt(path, "/sim_to_real/a"), results["sim_to_real"]["a"]);
  for (const char* pointer : {"/sim_to_real/b", "/sim_to_real/label"}) {
    try {
      ScoreAt(path, pointer);
      FAIL() << pointer;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(pointer), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ScoreAt(path, "sim_to_real"), Error);  // not a pointer
  EXPECT_THROW(ScoreAt(Write("broken.json", "{\"a\": "), "/a"), Error);
}

TEST(CompareScores, OnTheListedThrowsOnly) {
  // on throws 1 and 2: A 3 and 1 px against B 2 and 2 px
  const std::vector<int32_t> only = {2, 1};
  const json c = CompareScores("a", ScoreOf({9, 3, 1}), "b", ScoreOf({2, 2, 2}), &only);
  EXPECT_EQ(c["throws"], 2);
  EXPECT_NEAR(c["pooled_rmse_px"]["a"].get<double>(), std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(c["pooled_rmse_px"]["b"].get<double>(), 2.0, 1e-12);
  EXPECT_EQ(c["per_throw"]["a_better"], 1);
}

TEST(JoinScores, EachThrowFromTheScoreWhoseListHoldsIt) {
  // throws 0-1 from the first score, 2-3 from the second (throw 3 is in neither: left out)
  const json joined = JoinScores({ScoreOf({1, 2, 50, 50}), ScoreOf({50, 50, 3})}, {{0, 1}, {2, 3}});
  const json& s = joined["per_throw"]["spatial"];
  EXPECT_EQ(s["ids"], json::array({0, 1, 2}));
  EXPECT_EQ(s["squared"], json::array({10.0, 40.0, 90.0}));
  EXPECT_EQ(s["points"], json::array({10.0, 10.0, 10.0}));
  EXPECT_THROW(JoinScores({ScoreOf({1, 2}), ScoreOf({1, 2})}, {{0, 1}, {1}}), Error);  // twice
  EXPECT_THROW(JoinScores({ScoreOf({1, 2})}, {{0}, {1}}), Error);  // a list without a score
}

}  // namespace
}  // namespace evtraj::study
