// The Bullet plant: chassis and omni wheels as rigid bodies, passive rollers through the contact
// friction directions, DC motors as torque impulses, motor dry friction as a bounded hinge motor.
#include <BulletCollision/CollisionDispatch/btSimulationIslandManager.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "omnitune/plant/plant.h"
#include "random.h"

namespace omnitune::plant {

namespace {

constexpr double kGravity = 9.81;
// Dry frictions stick (static value) below the stick speed and slide (Coulomb value) above the
// break speed; the hysteresis keeps the iterative solver's small residual creep from releasing a
// stuck wheel or roller.
constexpr double kWheelStickSpeed = 0.01;   // [rad/s] wheel relative to chassis
constexpr double kWheelBreakSpeed = 0.1;    // [rad/s]
constexpr double kRollerStickSpeed = 1e-3;  // [m/s] slip along the axle
constexpr double kRollerBreakSpeed = 5e-3;  // [m/s]
// Static deflection of a wheel's contact under its share of the weight (robots of four or more
// wheels) [m].
constexpr double kWheelDeflection = 0.002;
// Time the robot settles on its wheels at Reset before t = 0.
constexpr double kSettleTime = 0.2;
// Near rest the solver gets more iterations: the chain chassis (heavy) - wheel (light) - floor
// converges slowly, and too few iterations let a robot that should stick creep away before
// its dry frictions reach their breakaway values.
constexpr double kRestSpeed = 0.02;  // [m/s] chassis speed and yaw rate times wheel distance

// Friction of one wheel's floor contact, refreshed before every physics step.
struct ContactFriction {
  btVector3 axle_W{1, 0, 0};  // unit axle direction in the world
  double mu_roll = 0.8;       // along the rolling direction
  double mu_axle = 0.0;       // along the axle (the passive rollers)
};

// Sets the wheel contacts' friction directions (rolling direction, axle) and their own
// coefficients: Bullet gives both friction rows of a contact the same coefficient.
class OmniWheelSolver : public btSequentialImpulseConstraintSolver {
 public:
  std::vector<ContactFriction> wheels;

 protected:
  btScalar solveGroupCacheFriendlySetup(btCollisionObject** bodies, int num_bodies,
                                        btPersistentManifold** manifolds, int num_manifolds,
                                        btTypedConstraint** constraints, int num_constraints,
                                        const btContactSolverInfo& info,
                                        btIDebugDraw* debug) override {
    for (int m = 0; m < num_manifolds; ++m) {
      btPersistentManifold* manifold = manifolds[m];
      const int i = WheelIndex(manifold->getBody0(), manifold->getBody1());
      if (i < 0) continue;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        btManifoldPoint& cp = manifold->getContactPoint(p);
        const btVector3& n = cp.m_normalWorldOnB;
        btVector3 axle = wheels[static_cast<std::size_t>(i)].axle_W;
        axle -= n * n.dot(axle);
        if (axle.length2() < 1e-12) continue;
        axle.normalize();
        cp.m_lateralFrictionDir1 = axle.cross(n).normalized();
        cp.m_lateralFrictionDir2 = axle;
        cp.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
      }
    }
    const btScalar r = btSequentialImpulseConstraintSolver::solveGroupCacheFriendlySetup(
        bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
    for (int k = 0; k < m_tmpSolverContactFrictionConstraintPool.size(); ++k) {
      btSolverConstraint& fc = m_tmpSolverContactFrictionConstraintPool[k];
      const btRigidBody* a = m_tmpSolverBodyPool[fc.m_solverBodyIdA].m_originalBody;
      const btRigidBody* b = m_tmpSolverBodyPool[fc.m_solverBodyIdB].m_originalBody;
      const int i = WheelIndex(a, b);
      if (i < 0) continue;
      const ContactFriction& f = wheels[static_cast<std::size_t>(i)];
      const btVector3 dir =
          fc.m_contactNormal1.length2() > 0 ? fc.m_contactNormal1 : -fc.m_contactNormal2;
      fc.m_friction = std::fabs(dir.dot(f.axle_W)) > 0.5 ? f.mu_axle : f.mu_roll;
      fc.m_lowerLimit = -fc.m_friction;
      fc.m_upperLimit = fc.m_friction;
    }
    return r;
  }

  // The solver's iterations, written for this world. Each row is solved with the arithmetic of
  // Bullet's scalar reference row solver, operation for operation, in the order of Bullet's
  // solveSingleIteration (joint rows, contact rows, friction rows), so the simulated robot is the
  // same bit for bit (SimDataset.RegeneratesBitForBit). It is faster for three reasons:
  // - the row solve is inlined (Bullet calls it through a function pointer);
  // - the multiplications by the bodies' linear and angular factors are dropped, which is exact
  //   because every factor of this world is 1;
  // - the reciprocal of each row's effective mass, for the residual, is computed once per step
  //   instead of once per row and iteration.
  // A world this loop was not written for goes to Bullet's own loop.
  btScalar solveGroupCacheFriendlyIterations(btCollisionObject** bodies, int num_bodies,
                                             btPersistentManifold** manifolds, int num_manifolds,
                                             btTypedConstraint** constraints, int num_constraints,
                                             const btContactSolverInfo& info,
                                             btIDebugDraw* debug) override {
    if (!InlineLoopApplies(info)) {
      return btSequentialImpulseConstraintSolver::solveGroupCacheFriendlyIterations(
          bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
    }
    solveGroupCacheFriendlySplitImpulseIterations(bodies, num_bodies, manifolds, num_manifolds,
                                                  constraints, num_constraints, info, debug);
    const int joints = m_tmpSolverNonContactConstraintPool.size();
    const int contacts = m_tmpSolverContactConstraintPool.size();
    const int frictions = m_tmpSolverContactFrictionConstraintPool.size();
    const int rollings = m_tmpSolverContactRollingFrictionConstraintPool.size();
    reciprocal_.resize(static_cast<std::size_t>(joints + contacts + frictions + rollings));
    double* const joint_reciprocal = reciprocal_.data();
    double* const contact_reciprocal = joint_reciprocal + joints;
    double* const friction_reciprocal = contact_reciprocal + contacts;
    double* const rolling_reciprocal = friction_reciprocal + frictions;
    const auto reciprocals = [](const btConstraintArray& rows, double* out) {
      for (int j = 0; j < rows.size(); ++j) out[j] = 1. / rows[j].m_jacDiagABInv;
    };
    reciprocals(m_tmpSolverNonContactConstraintPool, joint_reciprocal);
    reciprocals(m_tmpSolverContactConstraintPool, contact_reciprocal);
    reciprocals(m_tmpSolverContactFrictionConstraintPool, friction_reciprocal);
    reciprocals(m_tmpSolverContactRollingFrictionConstraintPool, rolling_reciprocal);

    btSolverBody* const pool = &m_tmpSolverBodyPool[0];
    const int max_iterations = m_maxOverrideNumSolverIterations > info.m_numIterations
                                   ? m_maxOverrideNumSolverIterations
                                   : info.m_numIterations;
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
      double squared = 0.0;  // largest squared residual of the iteration, as Bullet keeps it
      auto keep = [&squared](double residual) {
        const double r2 = residual * residual;
        squared = squared > r2 ? squared : r2;
      };
      for (int j = 0; j < joints; ++j) {
        const int k = m_orderNonContactConstraintPool[j];
        btSolverConstraint& c = m_tmpSolverNonContactConstraintPool[k];
        if (iteration < c.m_overrideNumSolverIterations)
          keep(SolveRow<true>(pool[c.m_solverBodyIdA], pool[c.m_solverBodyIdB], c) *
               joint_reciprocal[k]);
      }
      if (iteration < info.m_numIterations) {
        // Bullet calls each constraint's solveConstraintObsolete here: every constraint of this
        // world is a btHingeConstraint, whose version of it does nothing.
        for (int j = 0; j < contacts; ++j) {
          const int k = m_orderTmpConstraintPool[j];
          btSolverConstraint& c = m_tmpSolverContactConstraintPool[k];
          keep(SolveRow<false>(pool[c.m_solverBodyIdA], pool[c.m_solverBodyIdB], c) *
               contact_reciprocal[k]);
        }
        for (int j = 0; j < frictions; ++j) {
          const int k = m_orderFrictionConstraintPool[j];
          btSolverConstraint& c = m_tmpSolverContactFrictionConstraintPool[k];
          const double normal = m_tmpSolverContactConstraintPool[c.m_frictionIndex].m_appliedImpulse;
          if (normal > 0.0) {
            c.m_lowerLimit = -(c.m_friction * normal);
            c.m_upperLimit = c.m_friction * normal;
            keep(SolveRow<true>(pool[c.m_solverBodyIdA], pool[c.m_solverBodyIdB], c) *
                 friction_reciprocal[k]);
          }
        }
        for (int j = 0; j < rollings; ++j) {
          btSolverConstraint& c = m_tmpSolverContactRollingFrictionConstraintPool[j];
          const double normal = m_tmpSolverContactConstraintPool[c.m_frictionIndex].m_appliedImpulse;
          if (normal > 0.0) {
            double magnitude = c.m_friction * normal;
            if (magnitude > c.m_friction) magnitude = c.m_friction;
            c.m_lowerLimit = -magnitude;
            c.m_upperLimit = magnitude;
            keep(SolveRow<true>(pool[c.m_solverBodyIdA], pool[c.m_solverBodyIdB], c) *
                 rolling_reciprocal[j]);
          }
        }
      }
      m_leastSquaresResidual = squared;
      if (squared <= info.m_leastSquaresResidualThreshold || iteration >= max_iterations - 1) {
        m_analyticsData.m_numSolverCalls++;
        m_analyticsData.m_numIterationsUsed = iteration + 1;
        m_analyticsData.m_numBodies = num_bodies;
        m_analyticsData.m_numContactManifolds = num_manifolds;
        m_analyticsData.m_remainingLeastSquaresResidual = squared;
        break;
      }
    }
    return 0.0;
  }

 private:
  // The loop above holds for the solver modes this plant sets and for bodies whose linear and
  // angular factors are all 1 (none of this plant's bodies sets them).
  bool InlineLoopApplies(const btContactSolverInfo& info) const {
    if (info.m_solverMode & (SOLVER_RANDMIZE_ORDER | SOLVER_INTERLEAVE_CONTACT_AND_FRICTION_CONSTRAINTS))
      return false;
    if (m_tmpSolverBodyPool.size() == 0) return false;
    const btVector3 one(1, 1, 1);
    for (int i = 0; i < m_tmpSolverBodyPool.size(); ++i) {
      const btSolverBody& b = m_tmpSolverBodyPool[i];
      if (b.m_originalBody != nullptr && (b.m_linearFactor != one || b.m_angularFactor != one))
        return false;
    }
    return true;
  }

  // One row of projected Gauss-Seidel: Bullet's scalar reference row solve with factors of 1.
  // Returns the change of the row's impulse. kUpper: the row has an upper limit too.
  template <bool kUpper>
  static double SolveRow(btSolverBody& a, btSolverBody& b, btSolverConstraint& c) {
    const btVector3& la = a.m_deltaLinearVelocity;
    const btVector3& aa = a.m_deltaAngularVelocity;
    const btVector3& lb = b.m_deltaLinearVelocity;
    const btVector3& ab = b.m_deltaAngularVelocity;
    const btVector3& n1 = c.m_contactNormal1;
    const btVector3& r1 = c.m_relpos1CrossNormal;
    const btVector3& n2 = c.m_contactNormal2;
    const btVector3& r2 = c.m_relpos2CrossNormal;
    double delta = c.m_rhs - c.m_appliedImpulse * c.m_cfm;
    const double va = (n1.x() * la.x() + n1.y() * la.y() + n1.z() * la.z()) +
                      (r1.x() * aa.x() + r1.y() * aa.y() + r1.z() * aa.z());
    const double vb = (n2.x() * lb.x() + n2.y() * lb.y() + n2.z() * lb.z()) +
                      (r2.x() * ab.x() + r2.y() * ab.y() + r2.z() * ab.z());
    delta -= va * c.m_jacDiagABInv;
    delta -= vb * c.m_jacDiagABInv;
    const double sum = c.m_appliedImpulse + delta;
    if (sum < c.m_lowerLimit) {
      delta = c.m_lowerLimit - c.m_appliedImpulse;
      c.m_appliedImpulse = c.m_lowerLimit;
    } else if (kUpper && sum > c.m_upperLimit) {
      delta = c.m_upperLimit - c.m_appliedImpulse;
      c.m_appliedImpulse = c.m_upperLimit;
    } else {
      c.m_appliedImpulse = sum;
    }
    Apply(a, n1, c.m_angularComponentA, delta);
    Apply(b, n2, c.m_angularComponentB, delta);
    return delta;
  }

  static void Apply(btSolverBody& body, const btVector3& normal, const btVector3& angular,
                    double impulse) {
    if (body.m_originalBody == nullptr) return;
    const btVector3& inv_mass = body.m_invMass;
    btVector3& lin = body.m_deltaLinearVelocity;
    btVector3& ang = body.m_deltaAngularVelocity;
    lin.setValue(lin.x() + normal.x() * inv_mass.x() * impulse,
                 lin.y() + normal.y() * inv_mass.y() * impulse,
                 lin.z() + normal.z() * inv_mass.z() * impulse);
    ang.setValue(ang.x() + angular.x() * impulse, ang.y() + angular.y() * impulse,
                 ang.z() + angular.z() * impulse);
  }

  std::vector<double> reciprocal_;  // 1 / m_jacDiagABInv of every row, refreshed every step

  static int WheelIndex(const btCollisionObject* a, const btCollisionObject* b) {
    if (a != nullptr && a->getUserIndex() >= 0) return a->getUserIndex();
    if (b != nullptr && b->getUserIndex() >= 0) return b->getUserIndex();
    return -1;
  }
};

// The dynamics world without the work this world does not need. Before the collision detection,
// Bullet predicts every body's next transform twice: for the motion states' interpolation and the
// bodies' bounding boxes, and for continuous collision detection. This world has no motion state,
// turns continuous detection off and sets no body's CCD threshold, and its wheels' boxes overlap
// the floor plane's whatever the prediction; integrateTransforms computes the transform that is
// used. So only the damping (of damped bodies) and the hit fraction are kept, and the simulated
// robot is the same bit for bit (SimDataset.RegeneratesBitForBit).
class RobotWorld final : public btDiscreteDynamicsWorld {
 public:
  RobotWorld(btDispatcher* dispatcher, btBroadphaseInterface* broadphase,
             btConstraintSolver* solver, btCollisionConfiguration* config)
      : btDiscreteDynamicsWorld(dispatcher, broadphase, solver, config) {
    getDispatchInfo().m_useContinuous = false;
  }

 protected:
  // Bullet's damping multiplies the velocities by (1 - damping)^dt: by 1 exactly for this world's
  // undamped bodies (none asks for Bullet's additional damping either), so it is skipped for them.
  void predictUnconstraintMotion(btScalar dt) override {
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      if (body->isStaticOrKinematicObject()) continue;
      if (body->getLinearDamping() != 0 || body->getAngularDamping() != 0) body->applyDamping(dt);
    }
  }

  void createPredictiveContacts(btScalar dt) override {
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      if (m_nonStaticRigidBodies[i]->getCcdSquareMotionThreshold() != 0) {
        btDiscreteDynamicsWorld::createPredictiveContacts(dt);
        return;
      }
    }
    releasePredictiveContacts();
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i)
      m_nonStaticRigidBodies[i]->setHitFraction(1.0);
  }
};

class BulletPlant final : public Plant {
 public:
  BulletPlant(const RobotDescription& robot, std::uint64_t seed) : robot_(robot) {
    robot_.Validate();
    const std::size_t n = robot_.wheels.size();
    Random rng(MixSeed(seed));
    auto factor = [&]() {
      return robot_.friction_spread > 0
                 ? std::clamp(1.0 + robot_.friction_spread * rng.Normal(), 0.5, 1.5)
                 : 1.0;
    };
    motor_factor_.resize(n);
    roller_factor_.resize(n);
    for (std::size_t i = 0; i < n; ++i) motor_factor_[i] = factor();
    for (std::size_t i = 0; i < n; ++i) roller_factor_[i] = factor();
    ticks_per_rad_ = robot_.TicksPerWheelRev() / (2.0 * control::kPi);
    diverged_ = robot_.DivergedWheelSpeed();
    Reset(Pose2{});
  }

  void Reset(const Pose2& pose) override {
    Build(pose);
    const int settle = static_cast<int>(std::lround(kSettleTime / robot_.physics_step));
    const control::WheelVector zero = control::WheelVector::Zero(num_wheels());
    for (int k = 0; k < settle; ++k) PhysicsStep(zero);
    state_ = PlantState{};
    state_.wheel_speed = control::WheelVector::Zero(num_wheels());
    state_.wheel_angle = control::WheelVector::Zero(num_wheels());
    state_.voltage = zero;
    theta_ = 0.0;
    UpdateWheelsAndHeading(/*integrate=*/false);
    UpdatePose();
    state_.wheel_angle.setZero();
    state_.encoder_ticks.fill(0);
    state_.t = 0.0;
  }

  void Step(const control::WheelVector& voltages, double duration) override {
    const int steps = std::max(1, static_cast<int>(std::lround(duration / robot_.physics_step)));
    control::WheelVector v = voltages.head(num_wheels());
    for (int i = 0; i < v.size(); ++i)
      v[i] = std::clamp(v[i], -robot_.supply_voltage, robot_.supply_voltage);
    for (int k = 0; k < steps; ++k) {
      PhysicsStep(v);
      UpdateWheelsAndHeading(/*integrate=*/true);
      state_.voltage = v;
    }
    UpdatePose();
  }

  const PlantState& state() const override { return state_; }
  const RobotDescription& robot() const override { return robot_; }

 private:
  struct Wheel {
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<btRigidBody> body;
    std::unique_ptr<btHingeConstraint> hinge;
    btVector3 axis_R;  // measured-positive rotation axis in the chassis frame
    double radius = 0.0;
    // Angle [rad] about the floor normal from the axle to the direction the floor roller rolls
    // freely: 0 for omni wheels (rollers across the rim), gamma - 90 deg for mecanum wheels.
    double free_rotation = 0.0;
  };

  // Takes the bodies and joints out of the world, in reverse order of their dependencies.
  void TearDown() {
    if (!world_) return;
    for (auto& w : wheels_) {
      world_->removeConstraint(w.hinge.get());
      world_->removeRigidBody(w.body.get());
    }
    world_->removeRigidBody(chassis_.get());
    world_->removeRigidBody(ground_.get());
  }

  void Build(const Pose2& pose) {
    TearDown();
    wheels_.clear();
    wheel_stuck_.assign(robot_.wheels.size(), true);
    roller_stuck_.assign(robot_.wheels.size(), true);
    world_.reset();
    solver_.reset();
    broadphase_.reset();
    dispatcher_.reset();
    config_.reset();

    // Pools sized for this world (a floor and three wheels), not Bullet's default 4096 manifolds
    // and algorithms, whose allocation and clearing were a third of every Reset's cost.
    btDefaultCollisionConstructionInfo pools;
    pools.m_defaultMaxPersistentManifoldPoolSize = 16;
    pools.m_defaultMaxCollisionAlgorithmPoolSize = 16;
    config_ = std::make_unique<btDefaultCollisionConfiguration>(pools);
    dispatcher_ = std::make_unique<btCollisionDispatcher>(config_.get());
    broadphase_ = std::make_unique<btSimpleBroadphase>(8);
    solver_ = std::make_unique<OmniWheelSolver>();
    world_ = std::make_unique<RobotWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                          config_.get());
    world_->setGravity(btVector3(0, 0, -kGravity));
    world_->getSimulationIslandManager()->setSplitIslands(false);
    btContactSolverInfo& info = world_->getSolverInfo();
    info.m_numIterations = robot_.solver_iterations;
    info.m_solverMode |=
        SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;
    info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;
    // Full warm start: a robot at rest then keeps its static friction impulses from step to step.
    info.m_warmstartingFactor = 1.0;

    constexpr int kGroundGroup = 1, kWheelGroup = 2, kChassisGroup = 4;

    ground_shape_ = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0);
    ground_ = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(0.0, nullptr, ground_shape_.get()));
    ground_->setFriction(1.0);
    ground_->setRestitution(0.0);
    ground_->setUserIndex(-1);
    world_->addRigidBody(ground_.get(), kGroundGroup, kWheelGroup);

    const double h = robot_.com_height;
    btTransform chassis_pose;
    chassis_pose.setIdentity();
    chassis_pose.setOrigin(btVector3(pose.x, pose.y, h));
    chassis_pose.setRotation(btQuaternion(btVector3(0, 0, 1), pose.theta));
    chassis_shape_ = std::make_unique<btSphereShape>(0.05);
    const btVector3 chassis_inertia(robot_.chassis_tilt_inertia, robot_.chassis_tilt_inertia,
                                    robot_.chassis_yaw_inertia);
    btRigidBody::btRigidBodyConstructionInfo ci(robot_.chassis_mass, nullptr, chassis_shape_.get(),
                                                chassis_inertia);
    ci.m_startWorldTransform = chassis_pose;
    chassis_ = std::make_unique<btRigidBody>(ci);
    chassis_->setUserIndex(-1);
    chassis_->setActivationState(DISABLE_DEACTIVATION);
    world_->addRigidBody(chassis_.get(), kChassisGroup, 0);

    const std::size_t n = robot_.wheels.size();
    solver_->wheels.assign(n, ContactFriction{});
    wheels_.resize(n);
    const double axle_inertia = robot_.AxleInertia();
    const control::OmniKinematicsParams kinematics = robot_.KinematicsParams();
    for (std::size_t i = 0; i < n; ++i) {
      const control::WheelLayout& g = robot_.wheels;
      const control::OmniWheel& spec = kinematics.wheels[i];
      Wheel& w = wheels_[i];
      const double a = g.wheel_angles_deg[i] * control::kPi / 180.0;
      w.radius = g.wheel_diameter[i] / 2.0;
      const btVector3 radial(std::cos(a), std::sin(a), 0.0);
      // The axle is the rolling direction turned by +90 deg: the radial direction of an omni wheel.
      const double axle_angle = spec.DriveAngle() + control::kPi / 2.0;
      const btVector3 axle = spec.IsOmni() ? radial : btVector3(std::cos(axle_angle), std::sin(axle_angle), 0.0);
      w.axis_R = g.wheel_signs[i] * axle;
      w.free_rotation = spec.IsOmni() ? 0.0 : spec.roller_angle - control::kPi / 2.0;
      const btVector3 pivot_R = g.wheel_distance[i] * radial + btVector3(0, 0, w.radius - h);
      // Wheel frame: local x along the measured-positive axle, local z up.
      const btVector3 x = w.axis_R, z(0, 0, 1), y = z.cross(x);
      btMatrix3x3 basis_R(x.x(), y.x(), z.x(), x.y(), y.y(), z.y(), x.z(), y.z(), z.z());
      btTransform wheel_R(basis_R, pivot_R);
      const btTransform wheel_W = chassis_pose * wheel_R;
      w.shape = std::make_unique<btSphereShape>(w.radius);
      const double lateral = std::max(axle_inertia / 2.0, 1e-6);
      btRigidBody::btRigidBodyConstructionInfo wi(robot_.wheel_mass, nullptr, w.shape.get(),
                                                  btVector3(axle_inertia, lateral, lateral));
      wi.m_startWorldTransform = wheel_W;
      wi.m_friction = robot_.floor_friction;
      wi.m_restitution = 0.0;
      w.body = std::make_unique<btRigidBody>(wi);
      if (n > 3) {
        // More than three wheels on a rigid plane is a table with four legs: the solver may put
        // the weight on one diagonal and leave the other wheels without grip. A compliant
        // contact (tyre and suspension, 2 mm under its share of the weight, about critically
        // damped) shares the load as a real chassis does.
        const double wheels = static_cast<double>(n);
        const double share = (robot_.chassis_mass + wheels * robot_.wheel_mass) * kGravity / wheels;
        const double stiffness = share / kWheelDeflection;
        const double damping = 2.0 * std::sqrt(stiffness * share / kGravity);
        w.body->setContactStiffnessAndDamping(stiffness, damping);
      }
      w.body->setUserIndex(static_cast<int>(i));
      w.body->setActivationState(DISABLE_DEACTIVATION);
      world_->addRigidBody(w.body.get(), kWheelGroup, kGroundGroup);
      w.hinge = std::make_unique<btHingeConstraint>(*chassis_, *w.body, pivot_R, btVector3(0, 0, 0),
                                                    w.axis_R, btVector3(1, 0, 0));
      world_->addConstraint(w.hinge.get(), /*disableCollisionsBetweenLinkedBodies=*/true);
    }
  }

  double RelativeSpeed(std::size_t i) const {
    const btVector3 axis_W = chassis_->getWorldTransform().getBasis() * wheels_[i].axis_R;
    return (wheels_[i].body->getAngularVelocity() - chassis_->getAngularVelocity()).dot(axis_W);
  }

  void PhysicsStep(const control::WheelVector& volts) {
    const double dt = robot_.physics_step;
    const MotorParams& m = robot_.motor;
    const double N = robot_.gear_ratio;
    const btMatrix3x3& chassis_basis = chassis_->getWorldTransform().getBasis();
    for (std::size_t i = 0; i < wheels_.size(); ++i) {
      Wheel& w = wheels_[i];
      const btVector3 axis_W = chassis_basis * w.axis_R;
      const double speed = RelativeSpeed(i);
      const double current =
          (volts[static_cast<int>(i)] - m.back_emf_constant * N * speed) / m.resistance;
      const double torque = N * (m.torque_constant * current - m.viscous_friction * N * speed);
      w.body->applyTorqueImpulse(axis_W * (torque * dt));
      chassis_->applyTorqueImpulse(-axis_W * (torque * dt));
      const double abs_speed = std::fabs(speed);
      if (abs_speed < kWheelStickSpeed) wheel_stuck_[i] = true;
      if (abs_speed > kWheelBreakSpeed) wheel_stuck_[i] = false;
      const double dry =
          (wheel_stuck_[i] ? m.static_friction : m.coulomb_friction) * motor_factor_[i] * N;
      w.hinge->enableAngularMotor(true, 0.0, dry * dt);

      // Roller slip along the axle at the contact point (bottom of the wheel).
      const btVector3 contact = w.body->getCenterOfMassPosition() - btVector3(0, 0, w.radius);
      const btVector3 slip_v =
          w.body->getVelocityInLocalPoint(contact - w.body->getCenterOfMassPosition());
      btVector3 axle = axis_W;
      axle.setZ(0);
      axle.normalize();
      if (w.free_rotation != 0.0) axle = axle.rotate(btVector3(0, 0, 1), w.free_rotation);
      ContactFriction& f = solver_->wheels[i];
      f.axle_W = axle;
      f.mu_roll = robot_.floor_friction;
      const double slip = std::fabs(slip_v.dot(axle));
      if (slip < kRollerStickSpeed) roller_stuck_[i] = true;
      if (slip > kRollerBreakSpeed) roller_stuck_[i] = false;
      f.mu_axle = (roller_stuck_[i] ? robot_.roller_static_friction : robot_.roller_friction) *
                  roller_factor_[i];
    }
    const btVector3 v = chassis_->getLinearVelocity();
    const double speed = std::hypot(v.x(), v.y()) +
                         std::fabs(chassis_->getAngularVelocity().z()) * robot_.wheels.wheel_distance[0];
    world_->getSolverInfo().m_numIterations =
        speed < kRestSpeed ? std::max(robot_.solver_iterations, robot_.rest_solver_iterations)
                           : robot_.solver_iterations;
    world_->stepSimulation(dt, 0);
  }

  // After every physics step: the unwrapped heading (which must follow every step), the wheel
  // speeds, angles and encoder counts, the time.
  void UpdateWheelsAndHeading(bool integrate) {
    const double dt = robot_.physics_step;
    const btMatrix3x3& b = chassis_->getWorldTransform().getBasis();
    yaw_ = std::atan2(b[1][0], b[0][0]);
    double d = yaw_ - std::remainder(theta_, 2.0 * control::kPi);
    d = std::remainder(d, 2.0 * control::kPi);
    theta_ += d;
    for (std::size_t i = 0; i < wheels_.size(); ++i) {
      const int k = static_cast<int>(i);
      const double speed = RelativeSpeed(i);
      state_.wheel_speed[k] = speed;
      if (!(std::fabs(speed) <= diverged_)) ThrowDiverged(robot_, state_.t, k, speed);
      if (integrate) {
        state_.wheel_angle[k] += speed * dt;
        state_.encoder_ticks[i] =
            static_cast<std::int64_t>(std::floor(state_.wheel_angle[k] * ticks_per_rad_));
      }
    }
    if (integrate) state_.t += dt;
  }

  // Once the steps of a Step are done: the pose and the body velocity, which depend on the last
  // step alone.
  void UpdatePose() {
    const btTransform& tf = chassis_->getWorldTransform();
    state_.pose_W = {tf.getOrigin().x(), tf.getOrigin().y(), theta_};
    state_.height = tf.getOrigin().z();
    const btVector3 v = chassis_->getLinearVelocity();
    const double c = std::cos(yaw_), s = std::sin(yaw_);
    state_.velocity_R = {c * v.x() + s * v.y(), -s * v.x() + c * v.y(),
                         chassis_->getAngularVelocity().z()};
  }

  RobotDescription robot_;
  std::vector<double> motor_factor_, roller_factor_;
  std::vector<bool> wheel_stuck_, roller_stuck_;
  double ticks_per_rad_ = 0.0;
  double diverged_ = 0.0;  // RobotDescription::DivergedWheelSpeed [rad/s]
  double theta_ = 0.0;  // unwrapped heading [rad]
  double yaw_ = 0.0;    // heading in (-pi, pi] after the last physics step [rad]
  PlantState state_;

  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<OmniWheelSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::unique_ptr<btCollisionShape> ground_shape_, chassis_shape_;
  std::unique_ptr<btRigidBody> ground_;
  std::unique_ptr<btRigidBody> chassis_;
  std::vector<Wheel> wheels_;

 public:
  ~BulletPlant() override { TearDown(); }
};

}  // namespace

}  // namespace omnitune::plant

// The module's one entry point (libomnitune_physics.so, reached through MakeBulletPlant in
// bullet_module.cc): a new plant owned by the caller, or an exception if the description does
// not validate.
extern "C" __attribute__((visibility("default"))) omnitune::plant::Plant* omnitune_make_bullet_plant(
    const omnitune::plant::RobotDescription* robot, std::uint64_t seed) {
  return new omnitune::plant::BulletPlant(*robot, seed);
}
