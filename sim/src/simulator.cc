// The Bullet world of a scene and the recording of one throw. Bullet is private to this file.
#include "evtraj/sim/simulator.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "evtraj/core/util/error.h"
#include "evtraj/scene/camera.h"

namespace evtraj::sim {

namespace {
using scene::BallState;
using scene::Contact;
using scene::SceneModel;

// User indices of the static bodies; balls use their index (>= 0).
constexpr int kTableId = -1;
constexpr int kFloorId = -2;

btVector3 ToBt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

// Coefficient of bounce k from a per-bounce list (the last entry repeats).
double OfBounce(const std::vector<double>& values, int k) {
  return values[std::min(values.size() - 1, static_cast<size_t>(k))];
}

// Arc k's gravity for one ball: the world's plus the throw's extra vertical acceleration of the arc
// (Bullet keeps a gravity per body).
void SetArcGravity(const SceneModel& scene, const BallThrow& t, int arc, btRigidBody* body) {
  body->setGravity(
      btVector3(0, 0, -scene.physics.gravity_mps2 + OfBounce(t.arc_acceleration_mps2, arc)));
}

// A fresh Bullet world: floor plane, table box and balls, built from the scene and a throw.
class BulletWorld {
 public:
  BulletWorld(const SceneModel& scene, const ThrowState& throw_state)
      : config_(SmallPools()),
        dispatcher_(&config_),
        world_(&dispatcher_, &broadphase_, &solver_, &config_),
        floor_shape_(btVector3(0, 0, 1), 0),
        table_shape_(ToBt(scene.table.size_m / 2)) {
    world_.setGravity(btVector3(0, 0, -scene.physics.gravity_mps2));
    // Resolve penetration by split impulse (a pseudo-velocity that moves the ball out without
    // changing its velocity) at every depth. Bullet's default only splits below 4 cm and
    // otherwise adds erp * depth / dt of real velocity, which made bounces ~5% too lively.
    world_.getSolverInfo().m_splitImpulse = 1;
    world_.getSolverInfo().m_splitImpulsePenetrationThreshold = 0;

    floor_ = MakeStatic(&floor_shape_, btVector3(0, 0, 0), scene.floor.restitution,
                        scene.floor.friction, kFloorId);
    const Eigen::Vector3d table_centre =
        scene.table.top_center_m - Eigen::Vector3d(0, 0, scene.table.size_m.z() / 2);
    table_ = MakeStatic(&table_shape_, ToBt(table_centre), scene.table.restitution,
                        scene.table.friction, kTableId);

    for (size_t i = 0; i < scene.balls.size(); ++i) {
      const scene::Ball& b = scene.balls[i];
      const BallThrow& t = throw_state[i];
      ball_shapes_.push_back(std::make_unique<btSphereShape>(b.radius_m));
      btVector3 inertia(0, 0, 0);
      ball_shapes_.back()->calculateLocalInertia(b.mass_kg, inertia);
      btRigidBody::btRigidBodyConstructionInfo info(b.mass_kg, nullptr, ball_shapes_.back().get(),
                                                    inertia);
      info.m_startWorldTransform.setIdentity();
      info.m_startWorldTransform.setOrigin(ToBt(t.position_m));
      info.m_restitution = b.restitution;
      info.m_friction = b.friction;
      // per-bounce coefficients: the product with the table's gives the drawn e
      if (!t.bounce_restitution.empty())
        info.m_restitution = t.bounce_restitution[0] / scene.table.restitution;
      if (!t.bounce_tangential_loss.empty()) info.m_friction = 0;
      info.m_rollingFriction = b.rolling_friction;
      info.m_spinningFriction = b.spinning_friction;
      info.m_linearDamping = 0;
      info.m_angularDamping = 0;
      auto body = std::make_unique<btRigidBody>(info);
      body->setLinearVelocity(ToBt(t.velocity_mps));
      body->setAngularVelocity(ToBt(t.spin_radps));
      body->setActivationState(DISABLE_DEACTIVATION);
      // Continuous collision only matters if the ball moves more than its radius in one step.
      body->setCcdMotionThreshold(b.radius_m);
      body->setCcdSweptSphereRadius(0.9 * b.radius_m);
      body->setUserIndex(static_cast<int>(i));
      NoSpeculativeContacts(body.get());
      world_.addRigidBody(body.get());
      // after addRigidBody, which gives the body the world's gravity
      if (!t.arc_acceleration_mps2.empty()) SetArcGravity(scene, t, 0, body.get());
      balls_.push_back(std::move(body));
    }
    touching_table_.assign(balls_.size(), false);
    touching_floor_.assign(balls_.size(), false);
  }

  ~BulletWorld() {
    for (auto& b : balls_) world_.removeRigidBody(b.get());
    world_.removeRigidBody(table_.get());
    world_.removeRigidBody(floor_.get());
  }

  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  // Advances one physics step of `substeps` equal fixed substeps; notes which balls the solver
  // pushed against the table or floor during it.
  void Step(double step_s, int substeps) {
    std::fill(touching_table_.begin(), touching_table_.end(), false);
    std::fill(touching_floor_.begin(), touching_floor_.end(), false);
    for (int s = 0; s < substeps; ++s) {
      // maxSubSteps = 0: exactly one internal step of the given length, no interpolation.
      world_.stepSimulation(step_s / substeps, 0);
      NoteContacts();
    }
  }

  const btRigidBody& ball(size_t i) const { return *balls_[i]; }
  btRigidBody& mutable_ball(size_t i) { return *balls_[i]; }
  bool touching_table(size_t i) const { return touching_table_[i]; }
  bool touching_floor(size_t i) const { return touching_floor_[i]; }

 private:
  static btDefaultCollisionConstructionInfo SmallPools() {
    // A handful of bodies: small pools keep world construction cheap.
    btDefaultCollisionConstructionInfo info;
    info.m_defaultMaxPersistentManifoldPoolSize = 64;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
    return info;
  }

  // The solver acts on contact points up to this distance. Bullet's default (any distance
  // within the margin) applies restitution while the ball is still in the air, which returned
  // e * v - gap / dt instead of e * v; 0 resolves actual contacts only.
  static void NoSpeculativeContacts(btRigidBody* body) { body->setContactProcessingThreshold(0); }

  std::unique_ptr<btRigidBody> MakeStatic(btCollisionShape* shape, const btVector3& origin,
                                          double restitution, double friction, int id) {
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape);
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(origin);
    info.m_restitution = restitution;
    info.m_friction = friction;
    auto body = std::make_unique<btRigidBody>(info);
    body->setUserIndex(id);
    NoSpeculativeContacts(body.get());
    world_.addRigidBody(body.get());
    return body;
  }

  // A ball touches a surface when the solver applied a normal impulse at one of their contact
  // points (speculative points within the margin carry none).
  void NoteContacts() {
    const int n = dispatcher_.getNumManifolds();
    for (int m = 0; m < n; ++m) {
      const btPersistentManifold* manifold = dispatcher_.getManifoldByIndexInternal(m);
      int a = manifold->getBody0()->getUserIndex();
      int b = manifold->getBody1()->getUserIndex();
      if (a < 0) std::swap(a, b);
      if (a < 0 || b >= 0) continue;  // static-static or ball-ball
      bool pushed = false;
      for (int c = 0; c < manifold->getNumContacts(); ++c)
        pushed |= manifold->getContactPoint(c).getAppliedImpulse() > 0;
      if (!pushed) continue;
      if (b == kTableId) touching_table_[static_cast<size_t>(a)] = true;
      if (b == kFloorId) touching_floor_[static_cast<size_t>(a)] = true;
    }
  }

  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  btDiscreteDynamicsWorld world_;
  btStaticPlaneShape floor_shape_;
  btBoxShape table_shape_;
  std::vector<std::unique_ptr<btSphereShape>> ball_shapes_;
  std::unique_ptr<btRigidBody> floor_;
  std::unique_ptr<btRigidBody> table_;
  std::vector<std::unique_ptr<btRigidBody>> balls_;
  std::vector<bool> touching_table_;
  std::vector<bool> touching_floor_;
};

// Truncated normal by rejection (64 tries, then clamped): a fixed number of draws per outcome.
double DrawTruncated(const scene::TruncatedNormal& d, Rng& rng) {
  for (int i = 0; i < 64; ++i) {
    const double x = rng.Normal(d.mean, d.stddev);
    if (x >= d.min && x <= d.max) return x;
  }
  return std::clamp(d.mean, d.min, d.max);
}

// Per-ball bookkeeping of the stop rules and contact edges.
struct BallTrack {
  bool was_above_table = false;
  bool was_in_view = false;
  bool done = false;
  bool prev_table = false;
  bool prev_floor = false;
};
}  // namespace

namespace {
// A start state by the smoothed bootstrap of scene::FittedThrows; returns the fitted throw picked.
const scene::FittedThrow& DrawFittedState(const scene::FittedThrows& f, Rng& rng, BallThrow* b) {
  const scene::FittedThrow& t = f.throws[rng.Below(f.throws.size())];
  Eigen::Matrix<double, 6, 1> z;
  for (int i = 0; i < 6; ++i) z[i] = rng.Normal();
  Eigen::Matrix<double, 6, 1> s;
  s << t.position_m, t.velocity_mps;
  const double h = f.kernel_scale;
  s = f.state_mean + (s - f.state_mean + h * (f.state_sqrt_cov * z)) / std::sqrt(1 + h * h);
  b->position_m = s.head<3>();
  b->velocity_mps = s.tail<3>();
  return t;
}

// Bounce k's coefficient: the picked throw's measured one (or, if it has none for k, that of a
// random fitted throw that has), smoothed as the state is and clamped to the distribution's
// bounds; the truncated normal when no fitted throw measured bounce k.
double DrawFittedBounce(const scene::FittedThrows& f, const scene::FittedThrow& picked,
                        std::vector<double> scene::FittedThrow::*values,
                        const std::vector<double>& mean, const std::vector<double>& stddev,
                        const scene::TruncatedNormal& fallback, size_t k, Rng& rng) {
  if (k >= mean.size()) return DrawTruncated(fallback, rng);
  const scene::FittedThrow* from = &picked;
  if ((picked.*values).size() <= k) {
    size_t having = 0;
    for (const scene::FittedThrow& t : f.throws) having += (t.*values).size() > k;
    size_t j = rng.Below(having);
    for (const scene::FittedThrow& t : f.throws) {
      if ((t.*values).size() <= k) continue;
      if (j-- == 0) {
        from = &t;
        break;
      }
    }
  }
  const double h = f.kernel_scale;
  const double x = mean[k] + ((from->*values)[k] - mean[k] + h * stddev[k] * rng.Normal()) /
                                 std::sqrt(1 + h * h);
  return std::clamp(x, fallback.min, fallback.max);
}
}  // namespace

namespace {

// Ball i's row at t_us: its pose and its projection into the scene's camera.
BallState StateAt(const SceneModel& scene, size_t i, int64_t t_us, const Eigen::Vector3d& position,
                  const Eigen::Vector3d& velocity, const Eigen::Quaterniond& orientation) {
  BallState s;
  s.t_us = t_us;
  s.ball = static_cast<int>(i);
  s.position_m = position;
  s.velocity_mps = velocity;
  s.orientation = orientation;
  const scene::Projection p = scene::Project(scene.camera, s.position_m);
  s.u_px = p.u_px;
  s.v_px = p.v_px;
  s.in_view = p.in_view;
  s.radius_px = scene::ApparentRadiusPx(scene.camera, s.position_m, scene.balls[i].radius_m);
  return s;
}

// The release before the physics: its steps first, the physics' rows shifted after them.
void PrependRelease(const SceneModel& scene, const ThrowState& throw_state,
                    scene::GroundTruth* truth) {
  const int64_t step_us = scene.physics.step_us;
  const BallThrow& first = throw_state.front();
  for (const BallThrow& b : throw_state)
    EVTRAJ_CHECK(b.approach_us == first.approach_us && b.hold_us == first.hold_us,
                 "SimulateThrow: the balls of a throw have different releases");
  const int64_t approach_steps = (first.approach_us + step_us / 2) / step_us;
  const int64_t steps = approach_steps + (first.hold_us + step_us / 2) / step_us;
  if (steps == 0) return;
  const size_t nb = throw_state.size();
  std::vector<BallState> rows;
  rows.reserve(static_cast<size_t>(steps) * nb + truth->rows.size());
  const double approach_s = static_cast<double>(approach_steps * step_us) * 1e-6;
  for (int64_t step = 0; step < steps; ++step) {
    // time left until the ball comes to rest at its start position (in integers: exactly 0 then)
    const double left_s =
        static_cast<double>(std::max<int64_t>(0, (approach_steps - step) * step_us)) * 1e-6;
    for (size_t i = 0; i < nb; ++i) {
      const BallThrow& b = throw_state[i];
      const Eigen::Vector3d dir =
          b.velocity_mps.norm() > 0 ? b.velocity_mps.normalized() : Eigen::Vector3d::Zero();
      // uniform deceleration from approach_speed_mps to approach_end_speed_mps over the approach
      // (at rest while held); the distance still to go is the speed integrated over the time left
      const double v1 = b.approach_end_speed_mps, dv = b.approach_speed_mps - v1;
      const bool approaching = approach_s > 0 && left_s > 0;
      const double speed = approaching ? v1 + dv * left_s / approach_s : 0.0;
      // (to rest, v1 = 0: speed * left / 2, as the scenes made before the end speed computed it)
      const double to_go = !approaching ? 0.0
                           : v1 == 0    ? speed * left_s / 2
                                        : v1 * left_s + dv * left_s * left_s / (2 * approach_s);
      rows.push_back(StateAt(scene, i, step * step_us, b.position_m - dir * to_go, dir * speed,
                             truth->rows[i].orientation));
    }
  }
  for (BallState& s : truth->rows) {
    s.t_us += steps * step_us;
    rows.push_back(s);
  }
  truth->rows = std::move(rows);
}

}  // namespace

ThrowState DrawThrow(const SceneModel& scene, Rng& rng) {
  const scene::ThrowDistribution& d = scene.throw_distribution;
  auto draw = [&rng](const scene::Range3& r) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = rng.Uniform(r.min[i], r.max[i]);
    return v;
  };
  ThrowState out(scene.balls.size());
  // the fitted throw each ball drew from (its bounces follow it)
  std::vector<const scene::FittedThrow*> picked(out.size(), nullptr);
  for (size_t i = 0; i < out.size(); ++i) {
    BallThrow& b = out[i];
    if (d.has_fitted_throws) {
      picked[i] = &DrawFittedState(d.fitted_throws, rng, &b);
    } else {
      b.position_m = draw(d.position_m);
      b.velocity_mps = draw(d.velocity_mps);
    }
    b.spin_radps = draw(d.spin_radps);
  }
  const scene::FittedThrows& f = d.fitted_throws;
  for (size_t i = 0; i < out.size(); ++i) {
    BallThrow& b = out[i];
    if (d.has_bounce_restitution) {
      for (int k = 0; k < kDrawnBounces; ++k)
        b.bounce_restitution.push_back(
            picked[i] != nullptr ? DrawFittedBounce(f, *picked[i], &scene::FittedThrow::restitution,
                                                    f.restitution_mean, f.restitution_std,
                                                    d.bounce_restitution, k, rng)
                                 : DrawTruncated(d.bounce_restitution, rng));
    }
    if (d.has_bounce_tangential_loss) {
      for (int k = 0; k < kDrawnBounces; ++k)
        b.bounce_tangential_loss.push_back(
            picked[i] != nullptr
                ? DrawFittedBounce(f, *picked[i], &scene::FittedThrow::tangential_loss, f.loss_mean,
                                   f.loss_std, d.bounce_tangential_loss, k, rng)
                : DrawTruncated(d.bounce_tangential_loss, rng));
    }
  }
  if (d.has_release) {
    const auto& r = d.release;
    const bool held = rng.Uniform() < r.probability;
    const double hold_ms = std::exp(rng.Uniform(std::log(r.hold_min_ms), std::log(r.hold_max_ms)));
    for (BallThrow& b : out) {
      b.approach_us = std::llround(r.approach_ms * 1000);
      b.hold_us = held ? std::llround(hold_ms * 1000) : 0;
      b.approach_speed_mps = r.approach_speed_fraction * b.velocity_mps.norm();
      b.approach_end_speed_mps = r.approach_end_speed_fraction * b.velocity_mps.norm();
    }
  }
  if (d.has_arc_acceleration)
    for (BallThrow& b : out)
      for (int k = 0; k <= kDrawnBounces; ++k)
        b.arc_acceleration_mps2.push_back(DrawTruncated(d.arc_acceleration_mps2, rng));
  return out;
}

SimulatedThrow SimulateThrow(const SceneModel& scene, const ThrowState& throw_state,
                             const StopRules& rules) {
  EVTRAJ_CHECK(throw_state.size() == scene.balls.size(), "SimulateThrow: throw has ",
               throw_state.size(), " balls, expected the scene's ", scene.balls.size());
  const size_t nb = scene.balls.size();
  BulletWorld world(scene, throw_state);
  const auto& table = scene.table;
  const double top_z = table.top_center_m.z();
  const Eigen::Vector2d half = table.size_m.head<2>() / 2;

  SimulatedThrow out;
  out.truth.num_balls = static_cast<int>(nb);
  out.table_bounces.assign(nb, 0);
  out.table_bounces_in_view.assign(nb, 0);
  const int64_t step_us = scene.physics.step_us;
  const int64_t max_steps = scene.physics.max_duration_us / step_us;
  out.truth.rows.reserve(static_cast<size_t>(std::min<int64_t>(max_steps + 1, 4096)) * nb);
  std::vector<BallTrack> tracks(nb);

  for (int64_t step = 0;; ++step) {
    if (step > 0) world.Step(static_cast<double>(step_us) * 1e-6, scene.physics.substeps);
    bool all_done = true;
    for (size_t i = 0; i < nb; ++i) {
      // per-bounce coefficients: the bounce that began in this step loses its tangential share,
      // and the next bounce gets its restitution
      const BallThrow& bt = throw_state[i];
      if (world.touching_table(i) && !tracks[i].prev_table) {
        btRigidBody& mb = world.mutable_ball(i);
        const int k = out.table_bounces[i];
        if (!bt.bounce_tangential_loss.empty()) {
          const btVector3 v = mb.getLinearVelocity();
          const double keep = 1.0 - OfBounce(bt.bounce_tangential_loss, k);
          mb.setLinearVelocity(btVector3(v.x() * keep, v.y() * keep, v.z()));
        }
        if (!bt.bounce_restitution.empty())
          mb.setRestitution(OfBounce(bt.bounce_restitution, k + 1) / scene.table.restitution);
        if (!bt.arc_acceleration_mps2.empty()) SetArcGravity(scene, bt, k + 1, &mb);
      }
      const btRigidBody& body = world.ball(i);
      const btTransform& T = body.getWorldTransform();
      const btQuaternion q = T.getRotation();
      BallState s =
          StateAt(scene, i, step * step_us, FromBt(T.getOrigin()), FromBt(body.getLinearVelocity()),
                  Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()));

      // contacts begin on the step after one without the solver pushing
      BallTrack& tr = tracks[i];
      const bool on_table = world.touching_table(i), on_floor = world.touching_floor(i);
      if (on_table && !tr.prev_table) {
        s.contact = Contact::kTable;
        ++out.table_bounces[i];
        if (s.in_view) ++out.table_bounces_in_view[i];
      } else if (on_floor && !tr.prev_floor) {
        s.contact = Contact::kFloor;
      }
      tr.prev_table = on_table;
      tr.prev_floor = on_floor;

      // stop rules
      const Eigen::Vector2d d = s.position_m.head<2>() - table.top_center_m.head<2>();
      const bool over_table = std::abs(d.x()) <= half.x() && std::abs(d.y()) <= half.y();
      if (over_table && s.position_m.z() >= top_z) tr.was_above_table = true;
      if (rules.off_table && ((tr.was_above_table && !over_table) || s.position_m.z() < top_z))
        tr.done = true;
      if (rules.out_of_view && tr.was_in_view && !s.in_view) tr.done = true;
      if (s.in_view) tr.was_in_view = true;
      all_done = all_done && tr.done;
      out.truth.rows.push_back(s);
    }
    if (all_done || step >= max_steps) break;
  }
  PrependRelease(scene, throw_state, &out.truth);
  return out;
}

bool IsAccepted(const SceneModel& scene, const SimulatedThrow& result) {
  const auto& d = scene.throw_distribution;
  for (int n : result.table_bounces_in_view)
    if (n < d.min_bounces || n > d.max_bounces) return false;
  return true;
}

Trajectory SimulateTrajectory(const SceneModel& scene, uint64_t global_seed, int64_t index) {
  const int max_attempts = scene.throw_distribution.max_attempts;
  for (int k = 0; k < max_attempts; ++k) {
    const uint64_t seed =
        DeriveSeed(global_seed, static_cast<uint64_t>(index), static_cast<uint64_t>(k));
    Rng rng(seed);
    SimulatedThrow result = SimulateThrow(scene, DrawThrow(scene, rng));
    if (IsAccepted(scene, result)) return {std::move(result), seed, k};
  }
  Fail("trajectory ", index, " (seed ", global_seed, "): none of ", max_attempts,
       " throws bounced ", scene.throw_distribution.min_bounces, "-",
       scene.throw_distribution.max_bounces,
       " times on the table in view; widen /throw_distribution or raise max_attempts");
}

}  // namespace evtraj::sim
