// Calibrate: per-throw and joint Ceres fits of the analytic bounce model to recorded tracks;
// the fitted distributions and the calibrated scene. Ceres is private to this file.
#include "evtraj/calib/calibrate.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

#include "evtraj/core/track/track_shape.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::calib {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
// Nominal bounce coefficients (initial values and the weak prior's centre) and the prior's sigma.
constexpr double kNominalE = 0.85;
constexpr double kNominalLoss = 0.1;
constexpr double kBouncePriorSigma = 0.5;

// One track point: time since the throw's first point (s) and image position (px).
struct Obs {
  double t_s, u_px, v_px;
};

// The tracker's part of the model, beside the ball's (CalibrationOptions): its window, shared by
// all throws (bounce_model.h TrackedPoint), and per throw the offset of its acquisition hook,
// decaying as exp(-t / hook_tau_s) from the first fitted point.
struct TrackerModel {
  bool windowed = false;
  bool hooked = false;
  double hook_tau_s = 0.03;
};

// One observation's image residual (track - model), px. Parameter blocks: the throw (q), the
// camera, the tracker window (1, s) and the throw's hook offset (2, px); the last two only
// count when the tracker model uses them (they are held constant otherwise).
struct PointResidual {
  PointResidual(const Obs& o, const ModelConstants* c, const TrackerModel* m)
      : obs(o), constants(c), tracker(m) {}
  template <typename T>
  bool operator()(const T* q, const T* cam, const T* window_s, const T* hook_px, T* r) const {
    T u, v;
    if (tracker->windowed) {
      if (!TrackedPoint(q, cam, window_s[0], *constants, obs.t_s, &u, &v)) return false;
    } else if (!ProjectPoint(cam, *constants, BallPosition(q, *constants, obs.t_s), &u, &v)) {
      return false;
    }
    if (tracker->hooked) {
      const T decay(std::exp(-obs.t_s / tracker->hook_tau_s));
      u += hook_px[0] * decay;
      v += hook_px[1] * decay;
    }
    r[0] = u - T(obs.u_px);
    r[1] = v - T(obs.v_px);
    return true;
  }
  Obs obs;
  const ModelConstants* constants;
  const TrackerModel* tracker;
};

// The recorded tracker's bias field in the fit (CalibrationOptions): the field's grid, the basis
// its parameters span (columns: coefficient vectors; the mode-free basis when fitted, the
// identity when held) and the parameters.
struct BiasTerm {
  TrackerBiasField grid;
  Eigen::MatrixXd basis;
  Eigen::VectorXd params;
  bool free = false;
  TrackerBiasField Current() const {
    TrackerBiasField f = grid;
    f.set_coefficients(basis * params);
    return f;
  }
};

// PointResidual plus the bias field at the model point: r = m + b(m) - track point, where m is
// the model point (ball, tracker window, hook). The field's Jacobian is its basis at m; the
// other blocks' are PointResidual's, times (I + db/dm).
class BiasedPointCost final : public ceres::CostFunction {
 public:
  BiasedPointCost(const Obs& o, const ModelConstants* c, const TrackerModel* m, const BiasTerm* b)
      : inner_(new PointResidual(o, c, m)), obs_(o), bias_(b) {
    set_num_residuals(2);
    *mutable_parameter_block_sizes() = {kThrowParams, kCameraParams, 1, 2,
                                        static_cast<int32_t>(b->basis.cols())};
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    static constexpr int kSizes[4] = {kThrowParams, kCameraParams, 1, 2};
    double jq[2 * kThrowParams], jc[2 * kCameraParams], jw[2], jh[4];
    double* inner_jacobians[4] = {jq, jc, jw, jh};
    double r0[2];
    if (jacobians == nullptr) {
      if (!inner_.Evaluate(parameters, r0, nullptr)) return false;
    } else {
      for (int k = 0; k < 4; ++k)
        if (jacobians[k] == nullptr) inner_jacobians[k] = nullptr;
      if (!inner_.Evaluate(parameters, r0, inner_jacobians)) return false;
    }
    // the field's coefficients at the model point's 16 basis functions, per image axis
    const TrackerBiasField::Weights w = bias_->grid.BasisAt(r0[0] + obs_.u_px, r0[1] + obs_.v_px);
    const int n = bias_->grid.BasisSize();
    const auto p = Eigen::Map<const Eigen::VectorXd>(parameters[4], bias_->basis.cols());
    Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
    double b[2] = {0, 0};
    for (int k = 0; k < 16; ++k) {
      const double cu = bias_->basis.row(w.index[k]).dot(p);
      const double cv = bias_->basis.row(n + w.index[k]).dot(p);
      b[0] += w.w[k] * cu, b[1] += w.w[k] * cv;
      G(0, 0) += w.du[k] * cu, G(0, 1) += w.dv[k] * cu;
      G(1, 0) += w.du[k] * cv, G(1, 1) += w.dv[k] * cv;
    }
    residuals[0] = r0[0] + b[0];
    residuals[1] = r0[1] + b[1];
    if (jacobians == nullptr) return true;
    for (int k = 0; k < 4; ++k) {
      if (jacobians[k] == nullptr) continue;
      const int m = kSizes[k];
      for (int c = 0; c < m; ++c) {
        const double a0 = inner_jacobians[k][c], a1 = inner_jacobians[k][m + c];
        jacobians[k][c] = a0 + G(0, 0) * a0 + G(0, 1) * a1;
        jacobians[k][m + c] = a1 + G(1, 0) * a0 + G(1, 1) * a1;
      }
    }
    if (jacobians[4] != nullptr) {
      const auto cols = bias_->basis.cols();
      Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[4], 2,
                                                                              cols);
      J.setZero();
      for (int k = 0; k < 16; ++k) {
        J.row(0) += w.w[k] * bias_->basis.row(w.index[k]);
        J.row(1) += w.w[k] * bias_->basis.row(n + w.index[k]);
      }
    }
    return true;
  }

 private:
  ceres::AutoDiffCostFunction<PointResidual, 2, kThrowParams, kCameraParams, 1, 2> inner_;
  Obs obs_;
  const BiasTerm* bias_;
};

// The bias field's prior, linear in its parameters: r = A p (each coefficient over the prior's
// sigma, each second difference of neighbouring coefficients over the smoothness sigma).
class LinearPrior final : public ceres::CostFunction {
 public:
  explicit LinearPrior(Eigen::MatrixXd A) : A_(std::move(A)) {
    set_num_residuals(static_cast<int>(A_.rows()));
    *mutable_parameter_block_sizes() = {static_cast<int32_t>(A_.cols())};
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const auto p = Eigen::Map<const Eigen::VectorXd>(parameters[0], A_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, A_.rows()) = A_ * p;
    if (jacobians != nullptr && jacobians[0] != nullptr)
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], A_.rows(), A_.cols()) = A_;
    return true;
  }

 private:
  Eigen::MatrixXd A_;
};

// The tracker parameters of one throw's residuals: the shared window and the throw's hook.
struct TrackerParams {
  double* window_s;
  double* hook_px;
};

// Residual of one observation for plain doubles, with the bias field at the model point if given.
bool ModelResidual(const Obs& o, const ModelConstants& c, const TrackerModel& m, const double* q,
                   const double* cam, double window_s, const double* hook_px, double* e,
                   const TrackerBiasField* bias = nullptr) {
  if (!PointResidual(o, &c, &m)(q, cam, &window_s, hook_px, e)) return false;
  if (bias != nullptr) {
    const Eigen::Vector2d b = bias->At(e[0] + o.u_px, e[1] + o.v_px);
    e[0] += b.x(), e[1] += b.y();
  }
  return true;
}

// Weak prior holding bounce coefficients that no data constrains (bounces after the track).
struct BouncePrior {
  template <typename T>
  bool operator()(const T* q, T* r) const {
    for (int k = 0; k < kModelBounces; ++k) {
      r[k] = (q[6 + k] - T(kNominalE)) / T(kBouncePriorSigma);
      r[kModelBounces + k] = (q[6 + kModelBounces + k] - T(kNominalLoss)) / T(kBouncePriorSigma);
    }
    return true;
  }
};

// Gaussian prior of the camera around the scene's (z, pitch, roll, focal; x, y, yaw are fixed).
struct CameraPrior {
  std::array<double, kCameraParams> c0;
  std::array<double, kCameraParams> sigma;
  template <typename T>
  bool operator()(const T* cam, T* r) const {
    for (int i = 0; i < kCameraParams; ++i) r[i] = (cam[i] - T(c0[i])) / T(sigma[i]);
    return true;
  }
};

// Track points as observations, t from the first kept point; with `camera`, only points at
// least margin_px inside the image.
std::vector<Obs> ToObs(const Track& track, const scene::CameraModel* camera = nullptr,
                       double margin_px = 0, int64_t* t0_us = nullptr, int64_t skip_us = 0) {
  std::vector<Obs> out;
  out.reserve(track.size());
  int64_t t0 = -1, first = -1;
  for (const TrackPoint& p : track) {
    if (camera != nullptr &&
        (p.u_px < margin_px - 0.5 || p.u_px > camera->width_px - 0.5 - margin_px ||
         p.v_px < margin_px - 0.5 || p.v_px > camera->height_px - 0.5 - margin_px))
      continue;
    if (first < 0) first = p.t_us;
    if (p.t_us - first < skip_us) continue;
    if (t0 < 0) t0 = p.t_us;
    out.push_back({static_cast<double>(p.t_us - t0) * 1e-6, p.u_px, p.v_px});
  }
  if (t0_us != nullptr) *t0_us = t0;
  return out;
}

// Bounce candidates of a track: indices of local maxima of v (lowest image points) over ±20 ms
// with 8 px prominence over ±80 ms on both sides.
std::vector<size_t> DetectBounces(const std::vector<Obs>& obs) {
  std::vector<size_t> out;
  const size_t n = obs.size();
  for (size_t i = 0; i < n; ++i) {
    double before_min = obs[i].v_px, after_min = obs[i].v_px;
    bool peak = true, before_ok = false, after_ok = false;
    for (size_t j = i; j-- > 0 && obs[i].t_s - obs[j].t_s <= 0.08;) {
      if (obs[i].t_s - obs[j].t_s <= 0.02 && obs[j].v_px > obs[i].v_px) peak = false;
      before_min = std::min(before_min, obs[j].v_px);
    }
    for (size_t j = i + 1; j < n && obs[j].t_s - obs[i].t_s <= 0.08; ++j) {
      if (obs[j].t_s - obs[i].t_s <= 0.02 && obs[j].v_px >= obs[i].v_px) peak = false;
      after_min = std::min(after_min, obs[j].v_px);
    }
    before_ok = obs[i].v_px - before_min >= 8;
    after_ok = obs[i].v_px - after_min >= 8;
    if (peak && before_ok && after_ok) out.push_back(i);
  }
  return out;
}

// Ray of pixel (u, v) of camera `cam` (no distortion: an initial guess), world frame.
Eigen::Vector3d PixelRay(const std::array<double, kCameraParams>& cam, const ModelConstants& c,
                         double u, double v) {
  // (distortion ignored: an initial guess)
  (void)c;
  const Eigen::Vector3d d((u - cam[11]) / cam[6], (v - cam[12]) / (cam[6] * c.fy_over_fx), 1.0);
  return CameraRotation(cam.data()) * d;
}

// Least-squares line/parabola through (t, x): x = a + b t (known_accel = 0) or with the known
// second-order term -accel/2 t^2 subtracted first. Returns (a, b).
Eigen::Vector2d FitLine(const std::vector<double>& t, const std::vector<double>& x, double accel) {
  Eigen::MatrixXd A(t.size(), 2);
  Eigen::VectorXd b(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    A(i, 0) = 1;
    A(i, 1) = t[i];
    b(i) = x[i] + 0.5 * accel * t[i] * t[i];
  }
  return A.colPivHouseholderQr().solve(b);
}

// Initial throw parameters: the track back-projected onto the vertical plane y = const through
// the first bounce's point on the table (or y = plane_y without a bounce), then a ballistic fit
// of the first arc (or of the arc after the first bounce, run backwards through it).
std::array<double, kThrowParams> InitialThrow(const std::vector<Obs>& obs,
                                              const std::array<double, kCameraParams>& cam,
                                              const ModelConstants& c, double plane_y,
                                              double depth_offset_m) {
  const Eigen::Vector3d eye(cam[0], cam[1], cam[2]);
  const std::vector<size_t> bounces = DetectBounces(obs);
  double y = plane_y;
  if (!bounces.empty()) {
    const Eigen::Vector3d d = PixelRay(cam, c, obs[bounces[0]].u_px, obs[bounces[0]].v_px);
    if (d.z() < -1e-6) y = (eye + d * ((c.contact_z_m - eye.z()) / d.z())).y();
  }
  y += depth_offset_m;
  std::vector<double> ts, xs, zs;
  auto collect = [&](double t_lo, double t_hi) {
    ts.clear(), xs.clear(), zs.clear();
    for (const Obs& o : obs) {
      if (o.t_s < t_lo || o.t_s > t_hi) continue;
      const Eigen::Vector3d d = PixelRay(cam, c, o.u_px, o.v_px);
      if (std::abs(d.y()) < 1e-9) continue;
      const Eigen::Vector3d p = eye + d * ((y - eye.y()) / d.y());
      ts.push_back(o.t_s);
      xs.push_back(p.x());
      zs.push_back(p.z());
    }
  };
  std::array<double, kThrowParams> q{};
  for (int k = 0; k < kModelBounces; ++k) {
    q[6 + k] = kNominalE;
    q[6 + kModelBounces + k] = kNominalLoss;
  }
  const double g = c.gravity_mps2;
  const double t_b = bounces.empty() ? 1e9 : obs[bounces[0]].t_s;
  collect(-1, t_b - 0.01);
  const bool first_arc_ok = ts.size() >= 6 && ts.back() - ts.front() >= 0.05;
  if (first_arc_ok || bounces.empty()) {
    if (!first_arc_ok) collect(-1, 1e9);
    const Eigen::Vector2d fx = FitLine(ts, xs, 0), fz = FitLine(ts, zs, g);
    q[0] = fx[0], q[1] = std::clamp(y, c.table_y_min_m, c.table_y_max_m),
    q[2] = std::max(fz[0], c.contact_z_m + 1e-3);
    q[3] = fx[1], q[4] = 0, q[5] = fz[1];
    return q;
  }
  // the arc after the first bounce, then back through it with the nominal coefficients
  const double t_b2 = bounces.size() > 1 ? obs[bounces[1]].t_s : 1e9;
  collect(t_b + 0.01, t_b2 - 0.01);
  for (double& t : ts) t -= t_b;
  const Eigen::Vector2d fx = FitLine(ts, xs, 0), fz = FitLine(ts, zs, g);
  const Eigen::Vector3d v_in(fx[1] / (1 - kNominalLoss), 0, -std::abs(fz[1]) / kNominalE);
  const Eigen::Vector3d p_b(fx[0], y, c.contact_z_m);
  const Eigen::Vector3d v0 = v_in + Eigen::Vector3d(0, 0, g * t_b);
  const Eigen::Vector3d p0 = p_b - v0 * t_b + Eigen::Vector3d(0, 0, 0.5 * g * t_b * t_b);
  q[0] = p0.x(), q[1] = std::clamp(p0.y(), c.table_y_min_m, c.table_y_max_m),
  q[2] = std::max(p0.z(), c.contact_z_m + 1e-3);
  q[3] = v0.x(), q[4] = v0.y(), q[5] = v0.z();
  return q;
}

void AddThrow(ceres::Problem* problem, const std::vector<Obs>& obs, const ModelConstants* c,
              const TrackerModel* m, double huber_px, double* q, double* cam, TrackerParams t,
              BiasTerm* bias = nullptr) {
  for (const Obs& o : obs) {
    if (bias != nullptr) {
      problem->AddResidualBlock(new BiasedPointCost(o, c, m, bias), new ceres::HuberLoss(huber_px),
                                {q, cam, t.window_s, t.hook_px, bias->params.data()});
      continue;
    }
    auto* cost =
        new ceres::AutoDiffCostFunction<PointResidual, 2, kThrowParams, kCameraParams, 1, 2>(
            new PointResidual(o, c, m));
    problem->AddResidualBlock(cost, new ceres::HuberLoss(huber_px), q, cam, t.window_s, t.hook_px);
  }
  problem->AddResidualBlock(
      new ceres::AutoDiffCostFunction<BouncePrior, 2 * kModelBounces, kThrowParams>(
          new BouncePrior),
      nullptr, q);
  problem->SetParameterLowerBound(q, 2, c->contact_z_m);
  // the ball bounces on the table: its depth stays within the footprint (this also fixes the
  // scale that focal length and depth otherwise trade)
  problem->SetParameterLowerBound(q, 1, c->table_y_min_m);
  problem->SetParameterUpperBound(q, 1, c->table_y_max_m);
  for (int k = 0; k < kModelBounces; ++k) {
    problem->SetParameterLowerBound(q, 6 + k, 0.3);
    problem->SetParameterUpperBound(q, 6 + k, 1.1);
    problem->SetParameterLowerBound(q, 6 + kModelBounces + k, -0.6);
    problem->SetParameterUpperBound(q, 6 + kModelBounces + k, 0.8);
  }
}

// Plain (non-robust) reconstruction errors of a throw.
void Errors(const std::vector<Obs>& obs, const ModelConstants& c, const TrackerModel& m,
            const double* q, const double* cam, double window_s, const double* hook_px,
            const TrackerBiasField* bias, double* rmse, double* max_error) {
  double sum = 0, worst = 0;
  for (const Obs& o : obs) {
    double e[2];
    if (!ModelResidual(o, c, m, q, cam, window_s, hook_px, e, bias)) e[0] = e[1] = 1e3;
    const double d2 = e[0] * e[0] + e[1] * e[1];
    sum += d2;
    worst = std::max(worst, std::sqrt(d2));
  }
  *rmse = obs.empty() ? 0 : std::sqrt(sum / static_cast<double>(obs.size()));
  *max_error = worst;
}

// A throw's hook offset is fitted (within ±kMaxHookPx) when modelled, else held at 0.
constexpr double kMaxHookPx = 40.0;
void FreeHook(ceres::Problem* problem, const TrackerModel& m, double* hook_px) {
  if (!m.hooked) {
    problem->SetParameterBlockConstant(hook_px);
    return;
  }
  for (int i = 0; i < 2; ++i) {
    problem->SetParameterLowerBound(hook_px, i, -kMaxHookPx);
    problem->SetParameterUpperBound(hook_px, i, kMaxHookPx);
  }
}

ceres::Solver::Options SolverOptions(int max_iterations, bool schur) {
  ceres::Solver::Options o;
  o.linear_solver_type = schur ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
  o.max_num_iterations = max_iterations;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.function_tolerance = 1e-10;
  o.parameter_tolerance = 1e-10;
  return o;
}

// Fits one throw (and its hook, if modelled) with the camera, the tracker window and the bias
// field (if modelled; `field` its current coefficients) fixed; returns the plain RMSE.
double FitThrow(const std::vector<Obs>& obs, const ModelConstants& c, const TrackerModel& m,
                std::array<double, kCameraParams>* cam, TrackerParams t,
                const CalibrationOptions& options, std::array<double, kThrowParams>* q,
                BiasTerm* bias, const TrackerBiasField* field) {
  ceres::Problem problem;
  AddThrow(&problem, obs, &c, &m, options.huber_px, q->data(), cam->data(), t, bias);
  problem.SetParameterBlockConstant(cam->data());
  problem.SetParameterBlockConstant(t.window_s);
  if (bias != nullptr) problem.SetParameterBlockConstant(bias->params.data());
  FreeHook(&problem, m, t.hook_px);
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options.max_iterations, false), &problem, &summary);
  double rmse, worst;
  Errors(obs, c, m, q->data(), cam->data(), *t.window_s, t.hook_px, field, &rmse, &worst);
  return rmse;
}

// The joint fit's camera terms: the prior around the scene's camera, the gauge freedoms held and
// the focal length's bounds.
void AddCameraTerms(ceres::Problem* problem, const std::array<double, kCameraParams>& c0,
                    const CalibrationOptions& o, std::array<double, kCameraParams>* cam) {
  CameraPrior prior;
  prior.c0 = c0;
  prior.sigma = {1,
                 1,
                 o.eye_prior_sigma_m,
                 1,
                 o.angle_prior_sigma_deg * kDeg,
                 o.angle_prior_sigma_deg * kDeg,
                 o.focal_prior_sigma_frac * c0[6],
                 o.distortion_prior_sigma,
                 o.distortion_prior_sigma,
                 o.tangential_prior_sigma,
                 o.tangential_prior_sigma,
                 o.principal_point_prior_sigma_px,
                 o.principal_point_prior_sigma_px};
  problem->AddResidualBlock(
      new ceres::AutoDiffCostFunction<CameraPrior, kCameraParams, kCameraParams>(
          new CameraPrior(prior)),
      nullptr, cam->data());
  // x, y and yaw are gauge freedoms of the unbounded table plane
  std::vector<int> fixed = {0, 1, 3};
  if (!o.fit_principal_point) fixed.insert(fixed.end(), {9, 10, 11, 12});
  problem->SetManifold(cam->data(), new ceres::SubsetManifold(kCameraParams, fixed));
  // a focal length outside its bounds starts the joint fit at the nearest bound (as Ceres
  // would project it)
  if (o.focal_min_px > 0) {
    (*cam)[6] = std::max((*cam)[6], o.focal_min_px);
    problem->SetParameterLowerBound(cam->data(), 6, o.focal_min_px);
  }
  if (o.focal_max_px > 0) {
    (*cam)[6] = std::min((*cam)[6], o.focal_max_px);
    problem->SetParameterUpperBound(cam->data(), 6, o.focal_max_px);
  }
}

}  // namespace

void CalibrationOptions::Validate() const {
  EVTRAJ_CHECK(huber_px > 0, "calibrate: huber_px = ", huber_px, ", expected > 0 px");
  EVTRAJ_CHECK(edge_margin_px >= 0, "calibrate: edge_margin_px = ", edge_margin_px,
               ", expected >= 0 px");
  EVTRAJ_CHECK(entry_skip_ms >= 0 && entry_skip_ms <= 1000,
               "calibrate: entry_skip_ms = ", entry_skip_ms, ", expected 0..1000 ms");
  EVTRAJ_CHECK(eye_prior_sigma_m > 0 && angle_prior_sigma_deg > 0 && focal_prior_sigma_frac > 0,
               "calibrate: the camera prior sigmas (eye_prior_sigma_m, angle_prior_sigma_deg, "
               "focal_prior_sigma_frac) must be > 0");
  EVTRAJ_CHECK(principal_point_prior_sigma_px > 0 && tangential_prior_sigma > 0,
               "calibrate: principal_point_prior_sigma_px and tangential_prior_sigma must be > 0");
  EVTRAJ_CHECK(min_points >= 8, "calibrate: min_points = ", min_points, ", expected >= 8");
  EVTRAJ_CHECK(rounds >= 1 && rounds <= 100, "calibrate: rounds = ", rounds, ", expected 1..100");
  EVTRAJ_CHECK(max_iterations >= 1, "calibrate: max_iterations = ", max_iterations,
               ", expected >= 1");
  EVTRAJ_CHECK(restarts >= 0 && restart_above_px > 0,
               "calibrate: restarts must be >= 0 and restart_above_px > 0");
  EVTRAJ_CHECK(min_points_after_bounce >= 1 && min_time_after_bounce_s >= 0,
               "calibrate: min_points_after_bounce must be >= 1, min_time_after_bounce_s >= 0");
  EVTRAJ_CHECK(tracker_window_ms >= 0 && tracker_window_ms <= kMaxTrackerWindowMs,
               "calibrate: tracker_window_ms = ", tracker_window_ms, ", expected 0..",
               kMaxTrackerWindowMs, " ms");
  EVTRAJ_CHECK(hook_tau_ms > 0 && hook_tau_ms <= 1000, "calibrate: hook_tau_ms = ", hook_tau_ms,
               ", expected in (0, 1000] ms");
  EVTRAJ_CHECK(!(fit_tracker_bias && held_tracker_bias.has_value()),
               "calibrate: fit_tracker_bias and held_tracker_bias are exclusive: fit a field or "
               "hold a given one");
  EVTRAJ_CHECK(tracker_bias_cells_u >= 1 && tracker_bias_cells_u <= kMaxBiasCells &&
                   tracker_bias_cells_v >= 1 && tracker_bias_cells_v <= kMaxBiasCells,
               "calibrate: tracker_bias_cells = ", tracker_bias_cells_u, " x ",
               tracker_bias_cells_v, ", expected 1..", kMaxBiasCells, " per axis");
  EVTRAJ_CHECK(tracker_bias_free_degree >= 1 && tracker_bias_free_degree <= 4,
               "calibrate: tracker_bias_free_degree = ", tracker_bias_free_degree,
               ", expected 1..4");
  EVTRAJ_CHECK(tracker_bias_prior_px > 0 && tracker_bias_smooth_px > 0,
               "calibrate: tracker_bias_prior_px = ", tracker_bias_prior_px,
               " and tracker_bias_smooth_px = ", tracker_bias_smooth_px, ", expected both > 0 px");
  EVTRAJ_CHECK(
      focal_min_px >= 0 && focal_max_px >= 0 && (focal_max_px == 0 || focal_min_px < focal_max_px),
      "calibrate: focal bounds [", focal_min_px, ", ", focal_max_px,
      "] px, expected 0 (unbounded) or 0 <= min < max");
  EVTRAJ_CHECK(max_rmse_for_distributions_px > 0,
               "calibrate: max_rmse_for_distributions_px = ", max_rmse_for_distributions_px,
               ", expected > 0 px");
}

ModelConstants ConstantsFromScene(const scene::SceneModel& scene) {
  EVTRAJ_CHECK(!scene.balls.empty(), "calibrate: scene '", scene.name, "' has no ball");
  ModelConstants c;
  c.gravity_mps2 = scene.physics.gravity_mps2;
  c.contact_z_m = scene.table.top_center_m.z() + scene.balls[0].radius_m;
  c.table_y_min_m =
      scene.table.top_center_m.y() - scene.table.size_m.y() / 2 + scene.balls[0].radius_m;
  c.table_y_max_m =
      scene.table.top_center_m.y() + scene.table.size_m.y() / 2 - scene.balls[0].radius_m;
  c.cx_px = scene.camera.cx_px;
  c.cy_px = scene.camera.cy_px;
  c.fy_over_fx = scene.camera.fy_px / scene.camera.fx_px;
  c.distortion = scene.camera.distortion;
  return c;
}

std::array<double, kCameraParams> CameraParamsFromScene(const scene::CameraModel& camera) {
  const Eigen::Vector3d eye = camera.T_world_camera.translation();
  const Eigen::Vector3d z = camera.T_world_camera.linear().col(2);
  return {eye.x(),
          eye.y(),
          eye.z(),
          std::atan2(z.y(), z.x()),
          std::asin(std::clamp(z.z(), -1.0, 1.0)),
          camera.roll_rad,
          camera.fx_px,
          camera.distortion[0],
          camera.distortion[1],
          camera.distortion[2],
          camera.distortion[3],
          camera.cx_px,
          camera.cy_px};
}

CalibrationResult Calibrate(const scene::SceneModel& scene, const std::vector<Track>& tracks,
                            const std::vector<std::string>& names,
                            const CalibrationOptions& options) {
  options.Validate();
  EVTRAJ_CHECK(tracks.size() == names.size(), "calibrate: ", tracks.size(), " tracks but ",
               names.size(), " names");
  CalibrationResult result;
  result.constants = ConstantsFromScene(scene);
  const ModelConstants& c = result.constants;
  result.camera_initial = CameraParamsFromScene(scene.camera);
  std::array<double, kCameraParams> cam = result.camera_initial;
  const double plane_y = 0.5 * (scene.throw_distribution.position_m.min.y() +
                                scene.throw_distribution.position_m.max.y());

  const size_t n = tracks.size();
  std::vector<std::vector<Obs>> obs(n);
  result.throws.resize(n);
  for (size_t i = 0; i < n; ++i) {
    ThrowFit& f = result.throws[i];
    f.name = names[i];
    f.points = static_cast<int>(tracks[i].size());
    obs[i] = ToObs(tracks[i], &scene.camera, options.edge_margin_px, &f.t0_us,
                   std::llround(options.entry_skip_ms * 1000));
    f.fitted_points = static_cast<int>(obs[i].size());
    if (f.fitted_points < options.min_points) {
      f.message = "skipped: " + std::to_string(f.fitted_points) + " points away from the border" +
                  ", fewer than min_points " + std::to_string(options.min_points);
      obs[i].clear();
      continue;
    }
    f.fitted = true;
    f.params = InitialThrow(obs[i], cam, c, plane_y, 0);
  }

  // the tracker's part of the model: the shared window, used when fitted or given, and the
  // per-throw hooks
  TrackerModel tracker;
  tracker.windowed = options.fit_tracker_window || options.tracker_window_ms > 0;
  tracker.hooked = options.fit_entry_hook;
  tracker.hook_tau_s = options.hook_tau_ms * 1e-3;
  double window_s = options.tracker_window_ms * 1e-3;

  // the tracker's bias field: fitted over the fitted points' box, in the basis free of camera
  // modes there; or held as given
  std::optional<BiasTerm> bias_term;
  if (options.fit_tracker_bias) {
    std::vector<Eigen::Vector2d> points;
    for (const std::vector<Obs>& o : obs)
      for (const Obs& p : o) points.emplace_back(p.u_px, p.v_px);
    EVTRAJ_CHECK(!points.empty(), "calibrate: no fitted point to fit a tracker bias field on");
    std::array<double, 4> box{1e300, -1e300, 1e300, -1e300};
    for (const Eigen::Vector2d& p : points) {
      box[0] = std::min(box[0], std::floor(p.x())), box[1] = std::max(box[1], std::ceil(p.x()));
      box[2] = std::min(box[2], std::floor(p.y())), box[3] = std::max(box[3], std::ceil(p.y()));
    }
    box[1] = std::max(box[1], box[0] + 1), box[3] = std::max(box[3], box[2] + 1);
    BiasTerm b;
    b.grid = TrackerBiasField(box, options.tracker_bias_cells_u, options.tracker_bias_cells_v);
    CameraModes modes;
    modes.cx_px = cam[11], modes.cy_px = cam[12], modes.fx_px = cam[6];
    modes.fy_px = cam[6] * c.fy_over_fx;
    modes.tangential = options.fit_principal_point;
    modes.polynomial_degree = options.tracker_bias_free_degree;
    b.basis = ModeFreeBasis(b.grid, modes, points);
    b.params = Eigen::VectorXd::Zero(b.basis.cols());
    b.free = true;
    bias_term = std::move(b);
  } else if (options.held_tracker_bias.has_value()) {
    BiasTerm b;
    b.grid = *options.held_tracker_bias;
    b.basis = Eigen::MatrixXd::Identity(b.grid.Size(), b.grid.Size());
    b.params = b.grid.coefficients();
    bias_term = std::move(b);
  }
  BiasTerm* bias = bias_term ? &*bias_term : nullptr;
  std::optional<TrackerBiasField> field;
  if (bias != nullptr) field = bias->Current();
  const TrackerBiasField* field_ptr = field ? &*field : nullptr;

  Rng rng(options.seed);
  for (int round = 0; round < options.rounds; ++round) {
    Progress progress("calibrate: round " + std::to_string(round + 1) + "/" +
                          std::to_string(options.rounds) + " per-throw fits",
                      static_cast<int64_t>(n), "throws", options.quiet);
    for (size_t i = 0; i < n; ++i) {
      ThrowFit& f = result.throws[i];
      if (f.fitted) {
        if (round > 0) f.params = InitialThrow(obs[i], cam, c, plane_y, 0);
        if (round > 0) f.hook_px = {0, 0};
        double best = FitThrow(obs[i], c, tracker, &cam, {&window_s, f.hook_px.data()}, options,
                               &f.params, bias, field_ptr);
        // restarts from other depths (a monocular fit can settle on the wrong one)
        for (int r = 0; r < options.restarts && best > options.restart_above_px; ++r) {
          std::array<double, kThrowParams> q =
              InitialThrow(obs[i], cam, c, plane_y, rng.Uniform(-0.15, 0.15));
          for (int k = 0; k < kModelBounces; ++k) q[6 + k] = rng.Uniform(0.6, 1.0);
          std::array<double, 2> hook{0, 0};
          const double rmse = FitThrow(obs[i], c, tracker, &cam, {&window_s, hook.data()}, options,
                                       &q, bias, field_ptr);
          ++f.restarts;
          if (rmse < best) best = rmse, f.params = q, f.hook_px = hook;
        }
      }
      progress.Advance();
    }
    progress.Finish();
    // with the camera held, a free bias field still needs the joint fit (camera constant there)
    const bool free_bias = bias != nullptr && bias->free;
    if (!options.fit_camera && !free_bias) break;

    // joint fit: every throw and the camera (and the bias field)
    ceres::Problem problem;
    for (size_t i = 0; i < n; ++i) {
      ThrowFit& f = result.throws[i];
      if (!f.fitted) continue;
      AddThrow(&problem, obs[i], &c, &tracker, options.huber_px, f.params.data(), cam.data(),
               {&window_s, f.hook_px.data()}, bias);
      FreeHook(&problem, tracker, f.hook_px.data());
    }
    if (problem.NumResidualBlocks() == 0) break;
    if (bias != nullptr && bias->free) {
      const Eigen::MatrixXd D = bias->grid.SecondDifferences();
      Eigen::MatrixXd A(bias->basis.rows() + D.rows(), bias->basis.cols());
      A << bias->basis / options.tracker_bias_prior_px,
          D * bias->basis / options.tracker_bias_smooth_px;
      problem.AddResidualBlock(new LinearPrior(std::move(A)), nullptr, bias->params.data());
    } else if (bias != nullptr) {
      problem.SetParameterBlockConstant(bias->params.data());
    }
    if (options.fit_tracker_window) {
      problem.SetParameterLowerBound(&window_s, 0, 0.0);
      problem.SetParameterUpperBound(&window_s, 0, kMaxTrackerWindowMs * 1e-3);
    } else {
      problem.SetParameterBlockConstant(&window_s);
    }
    if (!options.fit_camera) {
      problem.SetParameterBlockConstant(cam.data());
    } else {
      AddCameraTerms(&problem, result.camera_initial, options, &cam);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(SolverOptions(options.max_iterations, true), &problem, &summary);
    if (bias != nullptr) field = bias->Current();
    if (!options.quiet) {
      std::fprintf(stderr,
                   "calibrate: round %d/%d joint fit: cost %.6g -> %.6g in %d iterations; eye z "
                   "%.4f m, pitch %.3f deg, roll %.3f deg, fx %.2f px, tracker window %.2f ms\n",
                   round + 1, options.rounds, summary.initial_cost, summary.final_cost,
                   static_cast<int>(summary.iterations.size()), cam[2], cam[4] / kDeg,
                   cam[5] / kDeg, cam[6], 1e3 * window_s);
    }
  }
  result.camera_fitted = cam;
  result.tracker_window_ms = 1e3 * window_s;
  result.tracker_bias = field;

  // final figures
  std::vector<double> rmses;
  for (size_t i = 0; i < n; ++i) {
    ThrowFit& f = result.throws[i];
    if (!f.fitted) continue;
    Errors(obs[i], c, tracker, f.params.data(), cam.data(), window_s, f.hook_px.data(), field_ptr,
           &f.rmse_px, &f.max_error_px);
    rmses.push_back(f.rmse_px);
    const double t_end = obs[i].back().t_s;
    int before_end = 0;
    BallPosition(f.params.data(), c, t_end, &before_end);
    f.bounces_in_track = before_end;
    // bounce times: scan the model at 0.5 ms
    int prev = 0;
    for (double t = 0; t <= t_end; t += 5e-4) {
      int b = 0;
      BallPosition(f.params.data(), c, t, &b);
      if (b > prev) f.bounce_times_s.push_back(t), prev = b;
    }
    f.measured_bounces = 0;
    for (double tb : f.bounce_times_s) {
      int after = 0;
      for (const Obs& o : obs[i]) after += o.t_s > tb;
      if (after < options.min_points_after_bounce || t_end - tb < options.min_time_after_bounce_s)
        break;
      ++f.measured_bounces;
    }
    // gravity as seen: v'' of the projected model at the middle of the first arc
    const double t_arc_end = f.bounce_times_s.empty() ? t_end : f.bounce_times_s[0];
    const double tm = 0.5 * t_arc_end, h = std::min(0.02, 0.25 * t_arc_end);
    if (h > 1e-3) {
      double u[3], v[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p = BallPosition(f.params.data(), c, tm + (k - 1) * h);
        ProjectPoint(cam.data(), c, p, &u[k], &v[k]);
      }
      f.gravity_pxps2 = (v[0] - 2 * v[1] + v[2]) / (h * h);
    }
  }
  // the residual's parts (near bounces, entry, free flight)
  struct Sum {
    double squares = 0, dv = 0;
    int64_t n = 0;
  } parts[3];
  double bias_squares = 0;
  int64_t bias_points = 0;
  auto& bias_at = result.tracker_bias_at_points;
  bias_at.min_px = {1e300, 1e300}, bias_at.max_px = {-1e300, -1e300};
  for (size_t i = 0; i < n; ++i) {
    const ThrowFit& f = result.throws[i];
    if (!f.fitted) continue;
    for (const Obs& o : obs[i]) {
      double e[2];
      if (!ModelResidual(o, c, tracker, f.params.data(), cam.data(), window_s, f.hook_px.data(), e,
                         field_ptr))
        continue;
      if (field_ptr != nullptr) {
        // the field at the model point (e is model + bias - track)
        double plain[2];
        ModelResidual(o, c, tracker, f.params.data(), cam.data(), window_s, f.hook_px.data(),
                      plain);
        const Eigen::Vector2d b = field_ptr->At(plain[0] + o.u_px, plain[1] + o.v_px);
        bias_squares += b.squaredNorm(), ++bias_points;
        for (int a = 0; a < 2; ++a)
          bias_at.min_px[a] = std::min(bias_at.min_px[a], b[a]),
          bias_at.max_px[a] = std::max(bias_at.max_px[a], b[a]);
      }
      bool near = false;
      for (double tb : f.bounce_times_s) near = near || std::abs(o.t_s - tb) <= 0.02;
      Sum& s = parts[near ? 0 : (o.t_s <= 0.05 ? 1 : 2)];
      s.squares += e[0] * e[0] + e[1] * e[1];
      s.dv += e[1];
      ++s.n;
    }
  }
  const double total = parts[0].squares + parts[1].squares + parts[2].squares;
  CalibrationResult::ResidualPart* out[3] = {&result.near_bounce, &result.entry, &result.flight};
  for (int k = 0; k < 3; ++k) {
    if (parts[k].n == 0) continue;
    out[k]->points = parts[k].n;
    out[k]->rmse_px = std::sqrt(parts[k].squares / static_cast<double>(parts[k].n));
    out[k]->mean_dv_px = parts[k].dv / static_cast<double>(parts[k].n);
    out[k]->share = total > 0 ? parts[k].squares / total : 0;
  }
  if (bias_points > 0) {
    bias_at.rms_px = std::sqrt(bias_squares / static_cast<double>(bias_points));
    bias_at.free_parameters = bias->free ? static_cast<int>(bias->basis.cols()) : 0;
  } else {
    bias_at = {};
  }
  result.fitted_throws = static_cast<int>(rmses.size());
  const Distribution d = Summarize(rmses);
  result.median_rmse_px = d.median;
  result.p90_rmse_px = d.p90;
  return result;
}

double SilvermanKernelScale(int dims, int n) {
  EVTRAJ_CHECK(dims >= 1 && n >= 1, "SilvermanKernelScale: dims = ", dims, ", n = ", n,
               ", expected both >= 1");
  const double e = 1.0 / (dims + 4);
  return std::pow(4.0 / (dims + 2), e) * std::pow(static_cast<double>(n), -e);
}

SampleStats Describe(const std::vector<double>& values) {
  SampleStats s;
  s.count = static_cast<int64_t>(values.size());
  if (values.empty()) return s;
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  double ss = 0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.stddev = values.size() > 1 ? std::sqrt(ss / static_cast<double>(values.size() - 1)) : 0.0;
  s.min = *std::min_element(values.begin(), values.end());
  s.max = *std::max_element(values.begin(), values.end());
  return s;
}

FittedDistributions SummarizeFits(const scene::SceneModel& scene, const CalibrationResult& result,
                                  const CalibrationOptions& options) {
  FittedDistributions out;
  const ModelConstants& c = result.constants;
  const auto& pos = scene.throw_distribution.position_m;
  out.start_x_m = 0.5 * (pos.min.x() + pos.max.x());
  std::vector<double> e_all, l_all, grav;
  std::vector<std::vector<double>> e_by(kModelBounces), l_by(kModelBounces);
  std::array<std::vector<double>, 3> ps, vs;
  std::vector<int> bounces;
  for (const ThrowFit& f : result.throws) {
    if (!f.fitted || f.rmse_px > options.max_rmse_for_distributions_px) continue;
    ++out.throws;
    for (int k = 0; k < f.measured_bounces && k < kModelBounces; ++k) {
      e_all.push_back(f.params[6 + k]);
      l_all.push_back(f.params[6 + kModelBounces + k]);
      e_by[k].push_back(f.params[6 + k]);
      l_by[k].push_back(f.params[6 + kModelBounces + k]);
    }
    if (f.gravity_pxps2 != 0) grav.push_back(f.gravity_pxps2);
    bounces.push_back(f.bounces_in_track);
    // state where the ball crosses x = start_x (ballistic before its first point)
    const Eigen::Vector3d p0(f.params[0], f.params[1], f.params[2]);
    const Eigen::Vector3d v0(f.params[3], f.params[4], f.params[5]);
    const double t = std::abs(v0.x()) > 1e-6 ? (out.start_x_m - p0.x()) / v0.x() : 0.0;
    const double ts = std::min(t, 0.0);  // only backwards: forwards would cross bounces
    const Eigen::Vector3d p = p0 + v0 * ts - Eigen::Vector3d(0, 0, 0.5 * c.gravity_mps2 * ts * ts);
    const Eigen::Vector3d v = v0 - Eigen::Vector3d(0, 0, c.gravity_mps2 * ts);
    for (int a = 0; a < 3; ++a) ps[a].push_back(p[a]), vs[a].push_back(v[a]);
    FittedDistributions::State state{p, v, {}, {}};
    for (int k = 0; k < f.measured_bounces && k < kModelBounces; ++k) {
      state.restitution.push_back(f.params[6 + k]);
      state.tangential_loss.push_back(f.params[6 + kModelBounces + k]);
    }
    out.states.push_back(std::move(state));
  }
  out.restitution = Describe(e_all);
  out.tangential_loss = Describe(l_all);
  for (int k = 0; k < kModelBounces; ++k) {
    if (e_by[k].empty()) break;
    out.restitution_by_bounce.push_back(Describe(e_by[k]));
    out.tangential_loss_by_bounce.push_back(Describe(l_by[k]));
  }
  for (int a = 0; a < 3; ++a) {
    out.start_position_m[a] = Describe(ps[a]);
    out.start_velocity_mps[a] = Describe(vs[a]);
  }
  out.gravity_pxps2 = Describe(grav);
  if (!bounces.empty()) {
    out.min_bounces = std::max(1, *std::min_element(bounces.begin(), bounces.end()));
    out.max_bounces = std::max(out.min_bounces, *std::max_element(bounces.begin(), bounces.end()));
  }
  return out;
}

namespace {
nlohmann::ordered_json StatsJson(const SampleStats& s) {
  return {{"mean", s.mean}, {"std", s.stddev}, {"min", s.min}, {"max", s.max}, {"count", s.count}};
}

nlohmann::ordered_json CameraJson(const std::array<double, kCameraParams>& c) {
  return {{"eye_m", {c[0], c[1], c[2]}},
          {"yaw_deg", c[3] / kDeg},
          {"pitch_deg", c[4] / kDeg},
          {"roll_deg", c[5] / kDeg},
          {"fx_px", c[6]},
          {"k1", c[7]},
          {"k2", c[8]},
          {"p1", c[9]},
          {"p2", c[10]},
          {"cx_px", c[11]},
          {"cy_px", c[12]}};
}

double Round(double x, double unit) { return std::round(x / unit) * unit; }
}  // namespace

std::string CalibratedSceneJson(const std::string& scene_json, const std::string& source,
                                const CalibrationResult& result, const FittedDistributions& dist,
                                const std::string& name, bool write_fitted_throws) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(scene_json);
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": not valid JSON (", e.what(), ")");
  }
  EVTRAJ_CHECK(dist.throws > 0,
               "calibrate: no throw fitted within max_rmse_for_distributions_px;"
               " cannot write a calibrated scene");
  j["name"] = name;
  const auto& cam = result.camera_fitted;
  const Eigen::Vector3d eye(cam[0], cam[1], cam[2]);
  auto& jc = j["camera"];
  const Eigen::Vector3d eye0(jc["eye_m"][0].get<double>(), jc["eye_m"][1].get<double>(),
                             jc["eye_m"][2].get<double>());
  const Eigen::Vector3d target0(jc["target_m"][0].get<double>(), jc["target_m"][1].get<double>(),
                                jc["target_m"][2].get<double>());
  const Eigen::Matrix3d R = CameraRotation(cam.data());
  const Eigen::Vector3d target = eye + R.col(2) * (target0 - eye0).norm();
  jc["fx_px"] = Round(cam[6], 1e-3);
  jc["fy_px"] = Round(cam[6] * result.constants.fy_over_fx, 1e-3);
  jc["eye_m"] = {Round(eye.x(), 1e-5), Round(eye.y(), 1e-5), Round(eye.z(), 1e-5)};
  jc["target_m"] = {Round(target.x(), 1e-5), Round(target.y(), 1e-5), Round(target.z(), 1e-5)};
  jc["roll_deg"] = Round(cam[5] / kDeg, 1e-4);
  if (!jc.contains("distortion")) jc["distortion"] = {0.0, 0.0, 0.0, 0.0, 0.0};
  jc["distortion"][0] = Round(cam[7], 1e-5);
  jc["distortion"][1] = Round(cam[8], 1e-5);
  jc["distortion"][2] = Round(cam[9], 1e-6);
  jc["distortion"][3] = Round(cam[10], 1e-6);
  jc["cx_px"] = Round(cam[11], 1e-3);
  jc["cy_px"] = Round(cam[12], 1e-3);

  auto& jt = j["throw_distribution"];
  const double spread = std::sqrt(3.0);
  auto range = [&](const std::array<SampleStats, 3>& s, nlohmann::ordered_json& r, bool keep_x) {
    for (int a = keep_x ? 1 : 0; a < 3; ++a) {
      r["min"][a] = Round(s[a].mean - spread * s[a].stddev, 1e-4);
      r["max"][a] = Round(s[a].mean + spread * s[a].stddev, 1e-4);
    }
  };
  range(dist.start_position_m, jt["position_m"], true);
  range(dist.start_velocity_mps, jt["velocity_mps"], false);
  jt["min_bounces"] = dist.min_bounces;
  jt["max_bounces"] = dist.max_bounces;
  auto truncated = [](const SampleStats& s, double lo, double hi) {
    nlohmann::ordered_json r;
    r["mean"] = Round(std::clamp(s.mean, lo, hi), 1e-4);
    r["std"] = Round(s.stddev, 1e-4);
    // truncated at the observed range, within 3 sigma (a lone outlier does not set it)
    r["min"] = Round(std::clamp(std::max(s.min, s.mean - 3 * s.stddev), lo, hi), 1e-4);
    r["max"] = Round(std::clamp(std::min(s.max, s.mean + 3 * s.stddev), lo, hi), 1e-4);
    return r;
  };
  jt["bounce_restitution"] = truncated(dist.restitution, 0, 1);
  jt["bounce_tangential_loss"] = truncated(dist.tangential_loss, -1, 1);
  if (write_fitted_throws && !dist.states.empty()) {
    // the joint distribution: every fitted throw, resampled with a small kernel (scene.h)
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    auto coefficients = [](const std::vector<double>& x, double lo, double hi) {
      nlohmann::ordered_json a = nlohmann::ordered_json::array();
      for (double c : x) a.push_back(Round(std::clamp(c, lo, hi), 1e-4));
      return a;
    };
    for (const FittedDistributions::State& st : dist.states) {
      nlohmann::ordered_json t;
      t["position_m"] = {Round(st.position_m.x(), 1e-5), Round(st.position_m.y(), 1e-5),
                         Round(st.position_m.z(), 1e-5)};
      t["velocity_mps"] = {Round(st.velocity_mps.x(), 1e-5), Round(st.velocity_mps.y(), 1e-5),
                           Round(st.velocity_mps.z(), 1e-5)};
      t["restitution"] = coefficients(st.restitution, 0, 1);
      t["tangential_loss"] = coefficients(st.tangential_loss, -1, 1);
      list.push_back(t);
    }
    jt["fitted_throws"] = {
        {"kernel_scale",
         Round(SilvermanKernelScale(6, static_cast<int>(dist.states.size())), 1e-4)},
        {"throws", list}};
  }
  return j.dump(2) + "\n";
}

nlohmann::ordered_json ReportToJson(const CalibrationResult& result,
                                    const FittedDistributions& dist,
                                    const CalibrationOptions& options) {
  nlohmann::ordered_json j;
  j["format"] = "evtraj-calibration-report";
  j["options"] = {{"huber_px", options.huber_px},
                  {"edge_margin_px", options.edge_margin_px},
                  {"entry_skip_ms", options.entry_skip_ms},
                  {"eye_prior_sigma_m", options.eye_prior_sigma_m},
                  {"angle_prior_sigma_deg", options.angle_prior_sigma_deg},
                  {"focal_prior_sigma_frac", options.focal_prior_sigma_frac},
                  {"fit_camera", options.fit_camera},
                  {"rounds", options.rounds},
                  {"fit_tracker_window", options.fit_tracker_window},
                  {"tracker_window_ms", options.tracker_window_ms},
                  {"fit_entry_hook", options.fit_entry_hook},
                  {"fit_principal_point", options.fit_principal_point},
                  {"hook_tau_ms", options.hook_tau_ms},

                  {"seed", options.seed},
                  {"max_rmse_for_distributions_px", options.max_rmse_for_distributions_px}};
  // the optional terms' options only when used (the default report stays as it was)
  if (options.fit_tracker_bias || options.held_tracker_bias.has_value()) {
    j["options"]["fit_tracker_bias"] = options.fit_tracker_bias;
    j["options"]["tracker_bias_held"] = options.held_tracker_bias.has_value();
    j["options"]["tracker_bias_cells"] = {options.tracker_bias_cells_u,
                                          options.tracker_bias_cells_v};
    j["options"]["tracker_bias_prior_px"] = options.tracker_bias_prior_px;
    j["options"]["tracker_bias_smooth_px"] = options.tracker_bias_smooth_px;
  }
  if (options.focal_min_px > 0 || options.focal_max_px > 0)
    j["options"]["focal_bounds_px"] = {options.focal_min_px, options.focal_max_px};
  j["model"] = {{"gravity_mps2", result.constants.gravity_mps2},
                {"contact_z_m", result.constants.contact_z_m},
                {"bounces_per_throw", kModelBounces},
                {"drag", "none"},
                {"tracker_window_ms", result.tracker_window_ms}};
  nlohmann::ordered_json cam;
  cam["initial"] = CameraJson(result.camera_initial);
  cam["fitted"] = CameraJson(result.camera_fitted);
  cam["correction"] = {{"eye_z_m", result.camera_fitted[2] - result.camera_initial[2]},
                       {"pitch_deg", (result.camera_fitted[4] - result.camera_initial[4]) / kDeg},
                       {"roll_deg", (result.camera_fitted[5] - result.camera_initial[5]) / kDeg},
                       {"fx_ratio", result.camera_fitted[6] / result.camera_initial[6]},
                       {"k1", result.camera_fitted[7] - result.camera_initial[7]},
                       {"k2", result.camera_fitted[8] - result.camera_initial[8]},
                       {"p1", result.camera_fitted[9] - result.camera_initial[9]},
                       {"p2", result.camera_fitted[10] - result.camera_initial[10]},
                       {"cx_px", result.camera_fitted[11] - result.camera_initial[11]},
                       {"cy_px", result.camera_fitted[12] - result.camera_initial[12]}};
  cam["fixed"] = "eye x, y and yaw: not observable (unbounded table plane), kept at the scene's";
  j["camera"] = cam;
  auto part = [](const CalibrationResult::ResidualPart& r) {
    return nlohmann::ordered_json{{"rmse_px", r.rmse_px},
                                  {"mean_dv_px", r.mean_dv_px},
                                  {"share_of_squares", r.share},
                                  {"points", r.points}};
  };
  j["residual_parts"] = {{"near_bounce_20ms", part(result.near_bounce)},
                         {"entry_first_50ms", part(result.entry)},
                         {"free_flight", part(result.flight)}};
  if (result.tracker_bias.has_value()) {
    const auto& b = result.tracker_bias_at_points;
    nlohmann::ordered_json tb = result.tracker_bias->ToJson();
    tb["summary"] = {{"fitted", options.fit_tracker_bias},
                     {"free_parameters", b.free_parameters},
                     {"rms_at_fitted_points_px", b.rms_px},
                     {"du_range_at_fitted_points_px", {b.min_px[0], b.max_px[0]}},
                     {"dv_range_at_fitted_points_px", {b.min_px[1], b.max_px[1]}}};
    j["tracker_bias"] = tb;
  }
  j["rmse_px"] = {{"median", result.median_rmse_px},
                  {"p90", result.p90_rmse_px},
                  {"fitted_throws", result.fitted_throws},
                  {"throws", result.throws.size()}};
  nlohmann::ordered_json d;
  d["throws"] = dist.throws;
  d["restitution"] = StatsJson(dist.restitution);
  d["tangential_loss"] = StatsJson(dist.tangential_loss);
  for (size_t k = 0; k < dist.restitution_by_bounce.size(); ++k) {
    d["restitution_by_bounce"].push_back(StatsJson(dist.restitution_by_bounce[k]));
    d["tangential_loss_by_bounce"].push_back(StatsJson(dist.tangential_loss_by_bounce[k]));
  }
  d["gravity_seen_pxps2"] = StatsJson(dist.gravity_pxps2);
  d["start_x_m"] = dist.start_x_m;
  const char* axes[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    d["start_position_m"][axes[a]] = StatsJson(dist.start_position_m[a]);
    d["start_velocity_mps"][axes[a]] = StatsJson(dist.start_velocity_mps[a]);
  }
  d["bounces_in_track"] = {{"min", dist.min_bounces}, {"max", dist.max_bounces}};
  j["distributions"] = d;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const ThrowFit& f : result.throws) {
    nlohmann::ordered_json t;
    t["name"] = f.name;
    t["points"] = f.points;
    t["fitted_points"] = f.fitted_points;
    t["fitted"] = f.fitted;
    if (!f.fitted) {
      t["message"] = f.message;
      list.push_back(t);
      continue;
    }
    t["rmse_px"] = f.rmse_px;
    t["max_error_px"] = f.max_error_px;
    t["position_m"] = {f.params[0], f.params[1], f.params[2]};
    t["velocity_mps"] = {f.params[3], f.params[4], f.params[5]};
    t["bounce_times_s"] = f.bounce_times_s;
    t["measured_bounces"] = f.measured_bounces;
    std::vector<double> e, l;
    for (int k = 0; k < f.measured_bounces && k < kModelBounces; ++k) {
      e.push_back(f.params[6 + k]);
      l.push_back(f.params[6 + kModelBounces + k]);
    }
    t["restitution"] = e;
    t["tangential_loss"] = l;
    t["gravity_seen_pxps2"] = f.gravity_pxps2;
    t["restarts"] = f.restarts;
    if (options.fit_entry_hook) t["entry_hook_px"] = {f.hook_px[0], f.hook_px[1]};
    list.push_back(t);
  }
  j["throws"] = list;
  return j;
}

std::vector<std::string> ReadNameList(const std::filesystem::path& path) {
  std::ifstream in(path);
  EVTRAJ_CHECK(in.good(), path.string(), ": cannot open the list of trajectory files");
  std::vector<std::string> out;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const size_t a = line.find_first_not_of(" \t\r");
    if (a == std::string::npos || line[a] == '#') continue;
    const size_t b = line.find_last_not_of(" \t\r");
    const std::string name = line.substr(a, b - a + 1);
    EVTRAJ_CHECK(name.find_first_of(" \t/") == std::string::npos, path.string(), ":", line_no,
                 ": found '", name,
                 "', expected one file name (e.g. real_traj_00057.txt) per line");
    out.push_back(name);
  }
  return out;
}

// ---- shape statistics ----

ArcShape MeasureArcs(const Track& track) {
  ArcShape s;
  if (track.size() < 2) return s;
  s.duration_s = static_cast<double>(track.back().t_us - track.front().t_us) * 1e-6;
  const std::vector<Obs> obs = ToObs(track);
  // bounces as track_shape.h counts them: on v resampled every 10 ms
  const TrackShapeOptions o;
  std::vector<Obs> grid;
  size_t k = 0;
  for (double t = 0; t <= obs.back().t_s + 1e-12; t += o.step_us * 1e-6) {
    while (k + 1 < obs.size() && obs[k + 1].t_s < t) ++k;
    const Obs& a = obs[k];
    const Obs& b = obs[std::min(k + 1, obs.size() - 1)];
    const double w = b.t_s > a.t_s ? std::clamp((t - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0) : 0.0;
    grid.push_back({t, a.u_px + w * (b.u_px - a.u_px), a.v_px + w * (b.v_px - a.v_px)});
  }
  const auto peak = static_cast<ptrdiff_t>(o.peak_halfwidth_us / o.step_us);
  const auto prom = static_cast<ptrdiff_t>(o.prominence_halfwidth_us / o.step_us);
  const auto n = static_cast<ptrdiff_t>(grid.size());
  std::vector<double> bounce_t;
  for (ptrdiff_t i = peak; i + peak < n; ++i) {
    double mx = -1e300, before = 1e300, after = 1e300;
    for (ptrdiff_t j = i - peak; j <= i + peak; ++j) mx = std::max(mx, grid[j].v_px);
    if (grid[i].v_px < mx || (i > 0 && grid[i - 1].v_px == grid[i].v_px)) continue;
    for (ptrdiff_t j = std::max<ptrdiff_t>(0, i - prom); j <= i; ++j)
      before = std::min(before, grid[j].v_px);
    for (ptrdiff_t j = i; j < std::min(n, i + prom + 1); ++j) after = std::min(after, grid[j].v_px);
    if (grid[i].v_px - before < o.min_prominence_px || grid[i].v_px - after < o.min_prominence_px)
      continue;
    bounce_t.push_back(grid[i].t_s);
    // the bounce line: the lowest raw point within ±20 ms
    double v_max = grid[i].v_px;
    for (const Obs& p : obs)
      if (std::abs(p.t_s - grid[i].t_s) <= 0.02) v_max = std::max(v_max, p.v_px);
    s.bounce_v_px.push_back(v_max);
  }
  s.bounces = static_cast<int>(bounce_t.size());
  // arcs: [start, b0], [b0, b1], ..., [b_last, end]
  std::vector<double> edges{-1e9};
  edges.insert(edges.end(), bounce_t.begin(), bounce_t.end());
  edges.push_back(1e9);
  struct Arc {
    bool fitted = false;
    double apex_v = 0;
    bool apex_inside = false;
  };
  std::vector<Arc> arcs(edges.size() - 1);
  for (size_t a = 0; a + 1 < edges.size(); ++a) {
    std::vector<const Obs*> pts;
    for (const Obs& p : obs)
      if (p.t_s > edges[a] + 0.015 && p.t_s < edges[a + 1] - 0.015) pts.push_back(&p);
    if (pts.size() < 8 || pts.back()->t_s - pts.front()->t_s < 0.08) continue;
    Eigen::MatrixXd A(pts.size(), 3);
    Eigen::VectorXd b(pts.size());
    const double tc = pts.front()->t_s;
    for (size_t i = 0; i < pts.size(); ++i) {
      const double t = pts[i]->t_s - tc;
      A(i, 0) = 1, A(i, 1) = t, A(i, 2) = t * t;
      b(i) = pts[i]->v_px;
    }
    const Eigen::Vector3d x = A.colPivHouseholderQr().solve(b);
    s.gravity_pxps2.push_back(2 * x[2]);
    arcs[a].fitted = true;
    if (x[2] > 0) {
      const double tv = -x[1] / (2 * x[2]);
      arcs[a].apex_inside = tv > 0.01 && tv < pts.back()->t_s - tc - 0.01;
      arcs[a].apex_v = x[0] + x[1] * tv + x[2] * tv * tv;
    }
  }
  for (size_t k = 0; k < bounce_t.size(); ++k) {
    const Arc& before = arcs[k];
    const Arc& after = arcs[k + 1];
    if (!before.apex_inside || !after.apex_inside) continue;
    const double h0 = s.bounce_v_px[k] - before.apex_v, h1 = s.bounce_v_px[k] - after.apex_v;
    if (h0 > 1) s.apex_ratios.push_back(h1 / h0);
  }
  return s;
}

nlohmann::ordered_json ArcShapeStats(const std::vector<Track>& tracks) {
  std::vector<double> ratio, line, bounces, duration, gravity;
  for (const Track& t : tracks) {
    const ArcShape s = MeasureArcs(t);
    ratio.insert(ratio.end(), s.apex_ratios.begin(), s.apex_ratios.end());
    line.insert(line.end(), s.bounce_v_px.begin(), s.bounce_v_px.end());
    gravity.insert(gravity.end(), s.gravity_pxps2.begin(), s.gravity_pxps2.end());
    bounces.push_back(s.bounces);
    duration.push_back(s.duration_s);
  }
  auto dist = [](const std::vector<double>& v) {
    const Distribution d = Summarize(v);
    return nlohmann::ordered_json{{"median", d.median}, {"p10", d.p10}, {"p90", d.p90},
                                  {"mean", d.mean},     {"min", d.min}, {"max", d.max},
                                  {"count", d.count}};
  };
  nlohmann::ordered_json j;
  j["trajectories"] = tracks.size();
  j["apex_ratio"] = dist(ratio);
  j["bounce_v_px"] = dist(line);
  j["bounces"] = dist(bounces);
  j["duration_s"] = dist(duration);
  j["gravity_pxps2"] = dist(gravity);
  return j;
}

}  // namespace evtraj::calib
