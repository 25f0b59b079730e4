// A constant-acceleration predictor for the evtraj open benchmark in C++, against the evtraj core
// library (its .npz reader and writer) and Eigen: the same method as
// examples/python_const_accel/predict.py (see there), so the two scores agree.
//
//   evtraj_example_const_accel EXPORT_DIR predictions.npz [SET]
//   evtraj score --windows EXPORT_DIR --predictions predictions.npz --name const_accel_cpp
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/npz.h"

namespace {

constexpr int kFit = 10;
constexpr int kSubsteps = 16;
constexpr int kSpan = 4;

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

// Coefficient of variation (population std / mean); infinite for a non-positive mean.
double Cv(const std::vector<double>& v) {
  const double m = Mean(v);
  if (!(m > 0)) return INFINITY;
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size())) / m;
}

// One window: `in` [w_in][3] (x px, y px, dt ms) -> `out` [w_out][3] (x px, y px, toa ms).
void PredictWindow(const double* in, int w_in, int w_out, double* out) {
  std::vector<double> t(static_cast<size_t>(w_in), 0.0), dt(static_cast<size_t>(w_in)), steps;
  for (int k = 0; k < w_in; ++k) dt[k] = in[3 * k + 2];
  for (int k = w_in - 1; k > 0; --k) t[k - 1] = t[k] - dt[k];
  for (int k = 1; k < w_in; ++k)
    steps.push_back(std::hypot(in[3 * k] - in[3 * (k - 1)], in[3 * k + 1] - in[3 * (k - 1) + 1]));
  const int m = std::min(w_in, kFit);
  const int deg = std::min(2, m - 1);
  Eigen::MatrixXd a(m, deg + 1);
  Eigen::VectorXd bx(m), by(m);
  for (int r = 0; r < m; ++r) {
    const int k = w_in - m + r;
    for (int c = 0; c <= deg; ++c) a(r, c) = std::pow(t[k], c);
    bx(r) = in[3 * k];
    by(r) = in[3 * k + 1];
  }
  const auto qr = a.colPivHouseholderQr();
  const Eigen::VectorXd cx = qr.solve(bx), cy = qr.solve(by);
  auto at = [&](double tau, double* x, double* y) {
    double p = 1;
    *x = *y = 0;
    for (int c = 0; c <= deg; ++c, p *= tau) *x += cx(c) * p, *y += cy(c) * p;
  };
  const double mean_dt = Mean(dt), mean_step = Mean(steps);
  std::vector<double> toa(static_cast<size_t>(w_out));
  for (int j = 1; j <= w_out; ++j) toa[j - 1] = j * mean_dt;
  if (mean_step > 0 && mean_dt > 0 && Cv(steps) < Cv(dt)) {
    // arc length along the fitted curve on a grid of step h, first grid point past j * step
    const double h = mean_dt / kSubsteps;
    const int n = kSubsteps * kSpan * w_out + 1;
    std::vector<double> cum(static_cast<size_t>(n), 0.0);
    double px, py, x, y;
    at(0, &px, &py);
    for (int i = 1; i < n; ++i) {
      at(h * i, &x, &y);
      cum[i] = cum[i - 1] + std::hypot(x - px, y - py);
      px = x, py = y;
    }
    int i = 0;
    for (int j = 1; j <= w_out; ++j) {
      const double s = j * mean_step;
      while (i < n && cum[i] < s) ++i;
      if (i == n) break;  // the curve stalls: keep j * mean_dt
      toa[j - 1] = h * (i - 1) + h * (s - cum[i - 1]) / (cum[i] - cum[i - 1]);
    }
  }
  for (int j = 0; j < w_out; ++j) {
    at(toa[j], &out[3 * j], &out[3 * j + 1]);
    out[3 * j + 2] = toa[j];
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: %s EXPORT_DIR predictions.npz [SET]\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path dir = argv[1];
    const std::string set = argc == 4 ? argv[3] : "test";
    const nlohmann::json dataset = nlohmann::json::parse(evtraj::ReadFile(dir / "dataset.json"));
    const std::filesystem::path file =
        dir / dataset.at("sets").at(set).at("file").get<std::string>();
    const evtraj::NpzMembers m = evtraj::ReadNpz(file);
    const evtraj::NpyArray& inputs = evtraj::NpzMember(m, "inputs", file.string());
    const evtraj::NpyArray& targets = evtraj::NpzMember(m, "targets", file.string());
    const std::vector<double> in = inputs.ToDoubles("inputs");
    const int64_t n = inputs.shape.at(0);
    const int w_in = static_cast<int>(inputs.shape.at(1));
    const int w_out = static_cast<int>(targets.shape.at(1));
    std::vector<double> pred(static_cast<size_t>(n) * w_out * 3);
    for (int64_t i = 0; i < n; ++i)
      PredictWindow(in.data() + i * w_in * 3, w_in, w_out, pred.data() + i * w_out * 3);
    evtraj::WriteNpz(argv[2], {{"window_id", evtraj::NpzMember(m, "window_id", file.string())},
                               {"predictions", evtraj::NpyArray::Float64({n, w_out, 3}, pred)},
                               {"units", evtraj::NpyArray::String("px,px,ms")}});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "const_accel: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
