// The direct end-point model: backward pass against central finite differences, windows as the
// online query sees them, training that learns (held-out throws), determinism over thread counts,
// the model file, and the online predictor equal to batched inference.
#include "evtraj/core/learn/endpoint_net.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numeric>

#include "endpoint_test_throws.h"
#include "evtraj/core/learn/endpoint_model.h"
#include "evtraj/core/learn/endpoint_predictor.h"
#include "evtraj/core/learn/endpoint_windows.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/quantile.h"

namespace evtraj {
namespace {

struct Shape {
  int hidden, w_in, batch;
};
class EndPointGradient : public ::testing::TestWithParam<Shape> {};

TEST_P(EndPointGradient, MatchesFiniteDifferences) {
  const Shape s = GetParam();
  EndPointShape shape;
  shape.hidden_size = s.hidden;
  shape.w_in = s.w_in;
  // larger than the default init so the gates leave their linear range.
  std::vector<double> p = InitEndPointParams(shape, 5);
  for (double& v : p) v *= 3;
  Rng rng(13);
  std::vector<double> x(static_cast<size_t>(s.batch) * s.w_in * 3), y(s.batch * 3);
  for (double& v : x) v = rng.Normal();
  for (double& v : y) v = rng.Normal();
  std::vector<size_t> index(s.batch);
  std::iota(index.begin(), index.end(), 0);
  EndPointNet<double> net(shape, s.batch);
  net.LoadBatch(x.data(), y.data(), index);
  const double scale = 0.41;
  const auto loss = [&](const std::vector<double>& q) {
    net.Forward(q);
    return scale * net.SquaredError();
  };
  std::vector<double> grad(p.size());
  net.Backward(p, scale, grad);
  double max_grad = 0;
  for (double g : grad) max_grad = std::max(max_grad, std::abs(g));
  ASSERT_GT(max_grad, 1e-3);
  for (const auto& t : EndPointParamLayout(shape)) {
    for (size_t k = t.offset; k < t.offset + t.size(); ++k) {
      const double h = 1e-5;
      std::vector<double> q = p;
      q[k] = p[k] + h;
      const double up = loss(q);
      q[k] = p[k] - h;
      const double down = loss(q);
      EXPECT_NEAR(grad[k], (up - down) / (2 * h), 1e-7 * max_grad)
          << t.name << "[" << k - t.offset << "]";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(RandomShapes, EndPointGradient,
                         ::testing::Values(Shape{4, 3, 3}, Shape{7, 5, 2}, Shape{3, 1, 4},
                                           Shape{6, 8, 1}));

TEST(EndPointWindows, PaddedAtTheStartThenSliding) {
  Track t = {{0, 1, 2}, {1000, 3, 4}, {3000, 5, 6}, {6000, 7, 8}};
  const WindowSet w = MakeEndPointWindows({t}, 2);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w.w_out, 1);
  // sample 0: the first sample twice, dT 0; target (7, 8, 6 ms).
  EXPECT_EQ(std::vector<double>(w.input(0), w.input(0) + 6),
            (std::vector<double>{1, 2, 0, 1, 2, 0}));
  EXPECT_EQ(std::vector<double>(w.target(0), w.target(0) + 3), (std::vector<double>{7, 8, 6}));
  // sample 1: samples 0, 1 (dT of sample 0 unknown: 0).
  EXPECT_EQ(std::vector<double>(w.input(1), w.input(1) + 6),
            (std::vector<double>{1, 2, 0, 3, 4, 1}));
  // sample 3: samples 2, 3 with their own dT (2 ms, 3 ms); 0 ms left.
  EXPECT_EQ(std::vector<double>(w.input(3), w.input(3) + 6),
            (std::vector<double>{5, 6, 2, 7, 8, 3}));
  EXPECT_EQ(w.target(3)[2], 0);
  EXPECT_EQ(w.t_now_us[2], 3000);
  EXPECT_EQ(MakeEndPointWindows({t}, 2, {}, 5).size(), 0u);
}

std::vector<Track> Throws(uint64_t first, int count) {
  std::vector<Track> out;
  for (int i = 0; i < count; ++i)
    out.push_back(testing::AnalyticThrow(testing::RandomThrow(first + i)));
  return out;
}

EndPointModel TrainSmall(const WindowSet& train, int threads, EndPointTrainSummary* summary) {
  EndPointModel model;
  model.shape.w_in = 8;
  model.shape.hidden_size = 12;
  EndPointTrainOptions o;
  o.epochs = 20;
  o.batch_windows = 64;
  o.threads = threads;
  o.chunk_windows = 16;
  o.quiet = true;
  o.seed = 3;
  *summary = TrainEndPointModel(train, {}, o, &model);
  return model;
}

TEST(EndPointModel, LearnsHeldOutThrowsDeterministicallyAndRoundTrips) {
  const auto train_tracks = Throws(100, 24), test_tracks = Throws(500, 8);
  const WindowSet train = MakeEndPointWindows(train_tracks, 8);
  EndPointTrainSummary s1, s2;
  const EndPointModel m1 = TrainSmall(train, 1, &s1);
  const EndPointModel m2 = TrainSmall(train, 2, &s2);
  ASSERT_TRUE(s1.ok) << s1.message;
  EXPECT_EQ(m1.params, m2.params) << "results must not depend on the thread count";
  ASSERT_EQ(s1.train_loss.size(), 20u);
  // the end x of these throws (5..5.5 px, the sampling phase) is noise: the loss cannot fall
  // below about a third of its start.
  EXPECT_LT(s1.train_loss.back(), 0.75 * s1.train_loss.front());

  // held-out throws: the time left, which the speed and the distance to the exit give, is far
  // better than the best constant (the training mean), and late end points better than the mean
  // end point.
  const WindowSet test = MakeEndPointWindows(test_tracks, 8);
  const std::vector<double> pred = PredictEndPoints(m1, test);
  const WindowSet train_again = MakeEndPointWindows(train_tracks, 8);
  double mean_t = 0, mean_y = 0;
  for (size_t w = 0; w < train_again.size(); ++w) {
    mean_t += train_again.target(w)[2] / train_again.size();
    mean_y += train_again.target(w)[1] / train_again.size();
  }
  double model_t = 0, const_t = 0, model_y = 0, const_y = 0;
  for (size_t w = 0; w < test.size(); ++w) {
    model_t += std::abs(pred[3 * w + 2] - test.target(w)[2]);
    const_t += std::abs(mean_t - test.target(w)[2]);
    if (test.target(w)[2] > 150) continue;  // the last 150 ms
    model_y += std::abs(pred[3 * w + 1] - test.target(w)[1]);
    const_y += std::abs(mean_y - test.target(w)[1]);
  }
  EXPECT_LT(model_t, 0.3 * const_t);
  EXPECT_LT(model_y, 0.7 * const_y);

  // the online predictor gives the batched predictions (float rounding apart).
  DirectEndPointPredictor online(m1);
  const auto along = PredictAlongTrack(online, test_tracks[0]);
  for (size_t i = 0; i < along.size(); ++i) {
    ASSERT_TRUE(along[i].valid);
    EXPECT_NEAR(along[i].x_px, pred[3 * i], 1e-3);
    EXPECT_NEAR(along[i].y_px, pred[3 * i + 1], 1e-3);
    EXPECT_NEAR(along[i].time_left_ms, std::max(0.0, pred[3 * i + 2]), 1e-3);
  }

  // model file: exact round trip; errors name the file and field.
  const auto dir = std::filesystem::temp_directory_path() / "evtraj_endpoint_model_test";
  std::filesystem::create_directories(dir);
  SaveEndPointModel(m1, dir);
  const EndPointModel back = LoadEndPointModel(dir);
  EXPECT_EQ(back.params, m1.params);
  EXPECT_EQ(back.shape, m1.shape);
  EXPECT_EQ(back.normalization.target_std, m1.normalization.target_std);
  WriteFileAtomic(dir / "bad.json", "{\"format\": \"evtraj-endpoint-model-1\", \"shape\": 3}");
  try {
    LoadEndPointModel(dir / "bad.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
  WriteFileAtomic(dir / "trunc.json", "{\"format\": ");
  EXPECT_THROW(LoadEndPointModel(dir / "trunc.json"), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evtraj
