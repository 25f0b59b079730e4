#include "evtraj/sim/dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj::sim {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kCount = 12;

// The folders FreshDir made, removed when the process ends unless a test failed (then they are
// kept to be looked at).
struct MadeDirs {
  std::vector<fs::path> paths;
  ~MadeDirs() {
    if (::testing::UnitTest::GetInstance()->Failed()) return;
    std::error_code ignored;
    for (const fs::path& p : paths) fs::remove_all(p, ignored);
  }
};

fs::path FreshDir(const std::string& name) {
  // Per process: ctest runs each test case in its own process, in parallel, and every one of
  // them makes its own reference run in SetUpTestSuite.
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("dataset_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  static MadeDirs made;
  made.paths.push_back(dir);
  return dir;
}

DatasetOptions Options(const fs::path& dir) {
  DatasetOptions o;
  o.scene_path = testing::SourceDir() / "scenes" / "icub_table.json";
  o.out_dir = dir;
  o.count = kCount;
  o.seed = 5;
  o.quiet = true;
  o.collect_items = true;
  return o;
}

void ExpectSameFile(const fs::path& a, const fs::path& b) {
  ASSERT_TRUE(fs::exists(a)) << a;
  ASSERT_TRUE(fs::exists(b)) << b;
  EXPECT_TRUE(ReadFile(a) == ReadFile(b)) << a << " differs from " << b;
}

std::string ErrorOf(const DatasetOptions& o) {
  try {
    SimulateDataset(o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// One unsharded single-thread run, the reference of the other tests.
class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    reference_ = new fs::path(FreshDir("reference"));
    summary_ = new DatasetSummary(SimulateDataset(Options(*reference_)));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete summary_;
  }
  static fs::path* reference_;
  static DatasetSummary* summary_;
};
fs::path* DatasetTest::reference_ = nullptr;
DatasetSummary* DatasetTest::summary_ = nullptr;

TEST_F(DatasetTest, WritesTrajectoriesSceneAndManifest) {
  EXPECT_EQ(summary_->trajectories, kCount);
  EXPECT_EQ(summary_->written, kCount);
  EXPECT_EQ(summary_->skipped, 0);
  for (int64_t i = 0; i < kCount; ++i)
    EXPECT_TRUE(fs::exists(*reference_ / TrajectoryFileName(i))) << i;
  EXPECT_EQ(TrajectoryFileName(7), "trajectory_000007.csv");
  ExpectSameFile(*reference_ / "scene.json", Options(*reference_).scene_path);
  const std::string manifest = ReadFile(*reference_ / "manifest.json");
  EXPECT_NE(manifest.find("\"complete\": true"), std::string::npos);
  EXPECT_NE(manifest.find("\"global_seed\": 5"), std::string::npos);
  EXPECT_NE(manifest.find(scene::LoadScene(Options(*reference_).scene_path).content_hash),
            std::string::npos);
  int64_t rejections = 0;
  for (const auto& t : summary_->items) rejections += t.redraws;
  EXPECT_EQ(rejections, summary_->rejections);
  EXPECT_NE(manifest.find("\"total_rejections\": " + std::to_string(rejections)),
            std::string::npos);
  EXPECT_GE(summary_->mean_bounces_in_view, 2.0);
  EXPECT_LE(summary_->mean_bounces_in_view, 3.0);
  // No temporary files left behind.
  for (const auto& e : fs::directory_iterator(*reference_))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(DatasetTest, ThreadCountDoesNotChangeAnyByte) {
  const fs::path dir = FreshDir("threads");
  DatasetOptions o = Options(dir);
  o.threads = 3;
  SimulateDataset(o);
  for (int64_t i = 0; i < kCount; ++i)
    ExpectSameFile(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  ExpectSameFile(*reference_ / "manifest.json", dir / "manifest.json");
}

TEST_F(DatasetTest, ShardsTogetherEqualTheUnshardedRun) {
  const fs::path dir = FreshDir("shards");
  for (int k = 0; k < 3; ++k) {
    DatasetOptions o = Options(dir);
    o.shard_index = k;
    o.shard_count = 3;
    o.threads = 2;
    const DatasetSummary s = SimulateDataset(o);
    EXPECT_EQ(s.trajectories, kCount / 3);
    EXPECT_EQ(s.items.size(), static_cast<size_t>(kCount / 3));
    for (const auto& t : s.items) EXPECT_EQ(t.index % 3, k);
  }
  for (int64_t i = 0; i < kCount; ++i)
    ExpectSameFile(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  // each shard's run kept the other shards' entries (read back one at a time), in index order
  const auto sharded = nlohmann::json::parse(ReadFile(dir / "manifest.json"));
  const auto whole = nlohmann::json::parse(ReadFile(*reference_ / "manifest.json"));
  EXPECT_EQ(sharded["trajectories"], whole["trajectories"]);
  EXPECT_EQ(sharded["total_rejections"], whole["total_rejections"]);
  EXPECT_FALSE(fs::exists(dir / (".manifest.entries." + std::to_string(::getpid()))));
}

TEST_F(DatasetTest, ResumeRefusesAManifestWithDuplicateKeysOrEntriesOutOfOrder) {
  const fs::path dir = FreshDir("bad_manifest");
  fs::copy(*reference_, dir);
  const std::string text = ReadFile(*reference_ / "manifest.json");
  const std::string first = "\"index\": 0,";
  ASSERT_NE(text.find(first), std::string::npos);
  std::string duplicate = text;
  duplicate.replace(duplicate.find(first), first.size(), first + " \"index\": 0,");
  WriteFileAtomic(dir / "manifest.json", duplicate);
  std::string msg = ErrorOf(Options(dir));
  EXPECT_NE(msg.find("manifest.json: duplicate key \"index\""), std::string::npos) << msg;
  std::string swapped = text;
  swapped.replace(swapped.find("\"index\": 1,"), 11, "\"index\": 9,");
  WriteFileAtomic(dir / "manifest.json", swapped);
  msg = ErrorOf(Options(dir));
  EXPECT_NE(msg.find("/trajectories/2/index is 2, expected entries in increasing index order"),
            std::string::npos)
      << msg;
  WriteFileAtomic(dir / "manifest.json", text.substr(0, text.size() / 2));
  msg = ErrorOf(Options(dir));
  EXPECT_NE(msg.find("manifest.json: malformed JSON at byte"), std::string::npos) << msg;
}

TEST_F(DatasetTest, ResumeCompletesAHalfWrittenDirToTheSameBytes) {
  const fs::path dir = FreshDir("resume");
  fs::create_directories(dir);
  // What an interrupted run leaves: its manifest, half the files, a temporary file, and a
  // file truncated by some other tool.
  fs::copy_file(*reference_ / "manifest.json", dir / "manifest.json");
  fs::copy_file(*reference_ / "scene.json", dir / "scene.json");
  for (int64_t i = 0; i < kCount / 2; ++i)
    fs::copy_file(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  WriteFileAtomic(dir / ".trajectory_000007.csv.tmp.1.0", "t_us,u_px");
  const std::string two = ReadFile(*reference_ / TrajectoryFileName(2));
  WriteFileAtomic(dir / TrajectoryFileName(2), two.substr(0, two.size() / 2));

  const DatasetSummary s = SimulateDataset(Options(dir));
  EXPECT_EQ(s.written, kCount / 2 + 1);
  EXPECT_EQ(s.skipped, kCount / 2 - 1);
  EXPECT_EQ(s.rejections, summary_->rejections);
  for (int64_t i = 0; i < kCount; ++i)
    ExpectSameFile(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  ExpectSameFile(*reference_ / "manifest.json", dir / "manifest.json");
}

TEST_F(DatasetTest, ResumeRedoesAFileCutAtALineBoundary) {
  const fs::path dir = FreshDir("resume_cut");
  fs::copy(*reference_, dir);
  // a whole line off the end: the file still ends in a newline, but lacks rows of its entry
  const std::string three = ReadFile(*reference_ / TrajectoryFileName(3));
  WriteFileAtomic(dir / TrajectoryFileName(3),
                  three.substr(0, three.rfind('\n', three.size() - 2) + 1));
  ASSERT_LT(fs::file_size(dir / TrajectoryFileName(3)), three.size());
  const DatasetSummary s = SimulateDataset(Options(dir));
  EXPECT_EQ(s.written, 1);
  EXPECT_EQ(s.skipped, kCount - 1);
  for (int64_t i = 0; i < kCount; ++i)
    ExpectSameFile(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  ExpectSameFile(*reference_ / "manifest.json", dir / "manifest.json");
}

TEST_F(DatasetTest, ResumeWithoutRecordedFiguresStillGivesTheSameManifest) {
  // Files complete but the manifest lists none of them (the run died before updating it).
  const fs::path dir = FreshDir("resume_figures");
  DatasetOptions first = Options(dir);
  first.count = 1;
  first.shard_index = 1;  // an empty shard: a manifest without entries
  first.shard_count = 2;
  SimulateDataset(first);
  for (int64_t i = 0; i < kCount; ++i)
    fs::copy_file(*reference_ / TrajectoryFileName(i), dir / TrajectoryFileName(i));
  const std::string before = ReadFile(dir / "manifest.json");
  EXPECT_EQ(before.find("trajectory_000000.csv"), std::string::npos);
  const DatasetSummary s = SimulateDataset(Options(dir));
  EXPECT_EQ(s.written, 0);
  ExpectSameFile(*reference_ / "manifest.json", dir / "manifest.json");
}

TEST_F(DatasetTest, RefusesADirOfAnotherSeedOrScene) {
  const fs::path dir = FreshDir("mismatch");
  fs::copy(*reference_, dir);
  DatasetOptions other_seed = Options(dir);
  other_seed.seed = 6;
  std::string msg = ErrorOf(other_seed);
  EXPECT_NE(msg.find("with seed 5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("another --out"), std::string::npos) << msg;

  DatasetOptions other_scene = Options(dir);
  other_scene.scene_path = testing::TestData("scenes/valid_two_balls.json");
  msg = ErrorOf(other_scene);
  EXPECT_NE(msg.find("scene hash"), std::string::npos) << msg;
  // Nothing was overwritten.
  ExpectSameFile(*reference_ / "manifest.json", dir / "manifest.json");

  // Trajectory files without a manifest are of unknown origin.
  fs::remove(dir / "manifest.json");
  msg = ErrorOf(Options(dir));
  EXPECT_NE(msg.find("no manifest.json"), std::string::npos) << msg;
}

TEST(DatasetOptions, ValidateNamesTheBadField) {
  DatasetOptions o;
  o.out_dir = "x";
  EXPECT_NO_THROW(o.Validate());
  o.shard_index = 3;
  o.shard_count = 3;
  EXPECT_THROW(o.Validate(), Error);
  o.shard_index = 0;
  o.count = 0;
  EXPECT_THROW(o.Validate(), Error);
  o.count = 5;
  o.threads = 0;
  EXPECT_THROW(o.Validate(), Error);
  o.threads = 1;
  o.out_dir.clear();
  EXPECT_THROW(o.Validate(), Error);
}

TEST(DatasetOptions, BadSceneFileIsReported) {
  DatasetOptions o = Options(FreshDir("bad_scene"));
  o.scene_path = testing::TestData("scenes/negative_radius.json");
  EXPECT_NE(ErrorOf(o).find("/balls/0/radius_m"), std::string::npos);
}

}  // namespace
}  // namespace evtraj::sim
