// The tracker bias field: uniform cubic B-splines over an image box, its file format, and the
// basis of fields free of camera modes.
#include "evtraj/calib/tracker_bias.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/json_fields.h"

namespace evtraj::calib {

namespace {
constexpr const char* kFormat = "evtraj-tracker-bias";

// Uniform cubic B-spline weights (and their derivatives, per cell) at fraction t of a cell.
void CubicWeights(double t, double w[4], double d[4]) {
  const double s = 1 - t;
  w[0] = s * s * s / 6;
  w[1] = (3 * t * t * t - 6 * t * t + 4) / 6;
  w[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6;
  w[3] = t * t * t / 6;
  d[0] = -0.5 * s * s;
  d[1] = 1.5 * t * t - 2 * t;
  d[2] = -1.5 * t * t + t + 0.5;
  d[3] = 0.5 * t * t;
}

// Cell and fraction of x in [lo, hi] split into `cells` cells; `inside` is false when x was
// clamped to the box (the field is flat there).
void Locate(double x, double lo, double hi, int cells, int* cell, double* t, double* scale,
            bool* inside) {
  *inside = x >= lo && x <= hi;
  const double h = (hi - lo) / cells;
  const double f = (std::clamp(x, lo, hi) - lo) / h;
  *cell = std::min(static_cast<int>(std::floor(f)), cells - 1);
  *t = f - *cell;
  *scale = 1 / h;
}
}  // namespace

TrackerBiasField::TrackerBiasField(std::array<double, 4> box_px, int cells_u, int cells_v)
    : box_(box_px), cells_u_(cells_u), cells_v_(cells_v) {
  EVTRAJ_CHECK(std::isfinite(box_[0]) && std::isfinite(box_[1]) && std::isfinite(box_[2]) &&
                   std::isfinite(box_[3]) && box_[1] > box_[0] && box_[3] > box_[2],
               "tracker bias: box [", box_[0], ", ", box_[1], "] x [", box_[2], ", ", box_[3],
               "] px, expected u_min < u_max and v_min < v_max");
  EVTRAJ_CHECK(cells_u >= 1 && cells_u <= kMaxBiasCells && cells_v >= 1 && cells_v <= kMaxBiasCells,
               "tracker bias: ", cells_u, " x ", cells_v, " cells, expected 1..", kMaxBiasCells,
               " per axis");
  coefficients_ = Eigen::VectorXd::Zero(Size());
}

void TrackerBiasField::set_coefficients(const Eigen::VectorXd& c) {
  EVTRAJ_CHECK(c.size() == Size(), "tracker bias: ", c.size(), " coefficients, expected ", Size());
  coefficients_ = c;
}

TrackerBiasField::Weights TrackerBiasField::BasisAt(double u_px, double v_px) const {
  int iu, iv;
  double tu, tv, su, sv;
  bool in_u, in_v;
  Locate(u_px, box_[0], box_[1], cells_u_, &iu, &tu, &su, &in_u);
  Locate(v_px, box_[2], box_[3], cells_v_, &iv, &tv, &sv, &in_v);
  double wu[4], du[4], wv[4], dv[4];
  CubicWeights(tu, wu, du);
  CubicWeights(tv, wv, dv);
  Weights out;
  const int row = cells_u_ + 3;
  for (int b = 0; b < 4; ++b) {
    for (int a = 0; a < 4; ++a) {
      const int k = 4 * b + a;
      out.index[k] = (iv + b) * row + iu + a;
      out.w[k] = wu[a] * wv[b];
      out.du[k] = in_u ? du[a] * su * wv[b] : 0.0;
      out.dv[k] = in_v ? wu[a] * dv[b] * sv : 0.0;
    }
  }
  return out;
}

Eigen::Vector2d TrackerBiasField::At(double u_px, double v_px, Eigen::Matrix2d* jacobian) const {
  const Weights w = BasisAt(u_px, v_px);
  const int n = BasisSize();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  Eigen::Matrix2d J = Eigen::Matrix2d::Zero();
  for (int k = 0; k < 16; ++k) {
    const double cu = coefficients_[w.index[k]], cv = coefficients_[n + w.index[k]];
    b += w.w[k] * Eigen::Vector2d(cu, cv);
    J(0, 0) += w.du[k] * cu, J(0, 1) += w.dv[k] * cu;
    J(1, 0) += w.du[k] * cv, J(1, 1) += w.dv[k] * cv;
  }
  if (jacobian != nullptr) *jacobian = J;
  return b;
}

Eigen::MatrixXd TrackerBiasField::SecondDifferences() const {
  const int nu = cells_u_ + 3, nv = cells_v_ + 3, n = BasisSize();
  const int rows = 2 * ((nu - 2) * nv + nu * (nv - 2));
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(rows, Size());
  int r = 0;
  for (int axis = 0; axis < 2; ++axis) {
    const int off = axis * n;
    for (int j = 0; j < nv; ++j)
      for (int i = 1; i + 1 < nu; ++i, ++r)
        D(r, off + j * nu + i - 1) = 1, D(r, off + j * nu + i) = -2, D(r, off + j * nu + i + 1) = 1;
    for (int j = 1; j + 1 < nv; ++j)
      for (int i = 0; i < nu; ++i, ++r)
        D(r, off + (j - 1) * nu + i) = 1, D(r, off + j * nu + i) = -2,
                                  D(r, off + (j + 1) * nu + i) = 1;
  }
  return D;
}

nlohmann::ordered_json TrackerBiasField::ToJson(double sample_step_px) const {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["basis"] = "uniform cubic B-spline tensor product over box_px; coefficients row by row (v)";
  j["box_px"] = box_;
  j["cells"] = {cells_u_, cells_v_};
  const int n = BasisSize();
  j["coefficients_u_px"] = std::vector<double>(coefficients_.data(), coefficients_.data() + n);
  j["coefficients_v_px"] =
      std::vector<double>(coefficients_.data() + n, coefficients_.data() + 2 * n);
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (double v = box_[2]; v <= box_[3] + 1e-9; v += sample_step_px) {
    for (double u = box_[0]; u <= box_[1] + 1e-9; u += sample_step_px) {
      const Eigen::Vector2d b = At(u, v);
      rows.push_back({u, v, b.x(), b.y()});
    }
  }
  j["samples"] = {{"columns", {"u_px", "v_px", "du_px", "dv_px"}}, {"rows", rows}};
  return j;
}

TrackerBiasField TrackerBiasField::FromJson(const nlohmann::json& j, const std::string& source) {
  EVTRAJ_CHECK(j.is_object(), source, ": expected a JSON object (an evtraj-tracker-bias file)");
  JsonFields f(j, "", source);
  const std::string format = f.String("format", "the file format");
  if (format != kFormat) f.Bad("/format", j["format"], std::string("\"") + kFormat + "\"");
  f.String("basis", "the basis description");
  const std::vector<double> box = f.Numbers("box_px", 4, AnyFinite(), "u_min, u_max, v_min, v_max");
  if (!(box[1] > box[0] && box[3] > box[2]))
    f.BadMessage("/box_px", "expected u_min < u_max and v_min < v_max");
  const std::vector<double> cells =
      f.Numbers("cells", 2, Between(1, kMaxBiasCells), "cells along u and v");
  for (double c : cells)
    if (c != std::floor(c)) f.Bad("/cells", j["cells"], "two whole numbers of cells");
  TrackerBiasField out({box[0], box[1], box[2], box[3]}, static_cast<int>(cells[0]),
                       static_cast<int>(cells[1]));
  const size_t n = static_cast<size_t>(out.BasisSize());
  const std::vector<double> cu =
      f.Numbers("coefficients_u_px", n, Between(-1e3, 1e3), "the u component's coefficients, px");
  const std::vector<double> cv =
      f.Numbers("coefficients_v_px", n, Between(-1e3, 1e3), "the v component's coefficients, px");
  f.Get("samples");
  f.Get("summary");
  f.Finish();
  Eigen::VectorXd c(2 * n);
  for (size_t i = 0; i < n; ++i) c[i] = cu[i], c[n + i] = cv[i];
  out.set_coefficients(c);
  return out;
}

TrackerBiasField ReadTrackerBias(const std::filesystem::path& path) {
  return TrackerBiasField::FromJson(ParseJsonText(ReadFile(path), path.string()), path.string());
}

int CameraModes::Count() const {
  const int monomials = (polynomial_degree + 1) * (polynomial_degree + 2) / 2;
  return 2 * monomials + 2 + (tangential ? 2 : 0);
}

Eigen::Matrix<double, 2, Eigen::Dynamic> CameraModes::At(double u_px, double v_px) const {
  const double x = (u_px - cx_px) / fx_px, y = (v_px - cy_px) / fy_px;
  const double r2 = x * x + y * y;
  Eigen::Matrix<double, 2, Eigen::Dynamic> m = Eigen::MatrixXd::Zero(2, Count());
  // every monomial x^a y^b (a + b <= degree) along u and along v: the shift (degree 0), the
  // linear maps (focal, aspect, roll, shear), and from degree 2 the perspective of a small
  // pitch or yaw and the low-order shapes that trade with focal length against depth
  int k = 0;
  for (int d = 0; d <= polynomial_degree; ++d) {
    for (int b = 0; b <= d; ++b) {
      const double mono = std::pow(x, d - b) * std::pow(y, b);
      m(0, k++) = mono;
      m(1, k++) = mono;
    }
  }
  m.col(k++) << x * r2, y * r2;  // radial k1, k2
  m.col(k++) << x * r2 * r2, y * r2 * r2;
  if (tangential) {
    m.col(k++) << 2 * x * y, r2 + 2 * y * y;  // p1, p2
    m.col(k++) << r2 + 2 * x * x, 2 * x * y;
  }
  return m;
}

Eigen::MatrixXd ModeFreeBasis(const TrackerBiasField& field, const CameraModes& modes,
                              const std::vector<Eigen::Vector2d>& points) {
  const int n = field.BasisSize();
  // C(j, k) = sum over points of mode j . basis field k
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(modes.Count(), field.Size());
  for (const Eigen::Vector2d& p : points) {
    const TrackerBiasField::Weights w = field.BasisAt(p.x(), p.y());
    const Eigen::Matrix<double, 2, Eigen::Dynamic> m = modes.At(p.x(), p.y());
    for (int k = 0; k < 16; ++k) {
      C.col(w.index[k]) += w.w[k] * m.row(0).transpose();
      C.col(n + w.index[k]) += w.w[k] * m.row(1).transpose();
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < s.size(); ++i) rank += s[i] > 1e-9 * std::max(1.0, s[0]);
  return svd.matrixV().rightCols(field.Size() - rank);
}

}  // namespace evtraj::calib
