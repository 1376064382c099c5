// The default plant's RK4 step: the tree with the closures as bilateral constraints
// (pinocchio::constraintDynamics), then the passive coordinates re-solved and the
// velocity projected, v = P v_a (simulation/plant.py, ClosedLoopPlant.step_projected).
#pragma once

#include <memory>
#include <vector>

#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/constraints.hpp>

#include "closed_loop.hpp"

namespace parallel_adaptive {

class ProjectedPlant {
 public:
  // `dynamics`: the tree the accelerations are computed on (the robot's, or with an
  // armature on locked coordinates); `kinematics`: the closed-loop kernel of the robot.
  ProjectedPlant(const pinocchio::Model& dynamics, std::shared_ptr<ClosedLoopKernel> kinematics);

  // One RK4 step of length dt with the actuator torques held; q is replaced by the
  // new configuration, and the new active velocity is returned in v_active.
  Status step(Vector& q, const Vector& v, const Vector& tau_actuated, double dt, Vector& v_active);

  // The tree's acceleration at (q, v) under the tree torques tau (nv).
  const Vector& acceleration(const Vector& q, const Vector& v, const Vector& tau);

  ClosedLoopKernel& kinematics() { return *kinematics_; }

 private:
  pinocchio::Model model_;
  pinocchio::Data data_;
  std::shared_ptr<ClosedLoopKernel> kinematics_;
  using ConstraintModel = pinocchio::RigidConstraintModelTpl<double, 0>;
  using ConstraintData = pinocchio::RigidConstraintDataTpl<double, 0>;
  std::vector<ConstraintModel, Eigen::aligned_allocator<ConstraintModel>> constraints_;
  std::vector<ConstraintData, Eigen::aligned_allocator<ConstraintData>> constraint_datas_;
  pinocchio::ProximalSettingsTpl<double> settings_;
  bool free_;
  // buffers sized at construction: a step allocates nothing but its result
  Vector tau_, a_[4], v_[4], q_stage_, dq_, velocity_;
};

}  // namespace parallel_adaptive
