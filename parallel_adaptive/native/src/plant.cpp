#include "plant.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

namespace parallel_adaptive {

namespace pin = pinocchio;

ProjectedPlant::ProjectedPlant(const pin::Model& dynamics, std::shared_ptr<ClosedLoopKernel> kinematics)
    : model_(dynamics), data_(dynamics), kinematics_(std::move(kinematics)),
      settings_(1e-13, 1e-13, 1e-9, 30) {
  const Plan& plan = kinematics_->plan();
  for (const Closure& c : plan.closures) {
    const pin::Frame& f1 = model_.frames[static_cast<size_t>(c.frame1)];
    const pin::Frame& f2 = model_.frames[static_cast<size_t>(c.frame2)];
    const auto kind = c.rotation_rows.empty() ? pin::CONTACT_3D : pin::CONTACT_6D;
    constraints_.emplace_back(kind, model_, f1.parentJoint, f1.placement, f2.parentJoint, f2.placement,
                              pin::LOCAL_WORLD_ALIGNED);
    constraint_datas_.emplace_back(constraints_.back());
  }
  free_ = constraints_.empty();
  if (!free_) pin::initConstraintDynamics(model_, data_, constraints_, constraint_datas_);
  tau_ = Vector::Zero(model_.nv);
  for (int i = 0; i < 4; ++i) {
    a_[i] = Vector::Zero(model_.nv);
    v_[i] = Vector::Zero(model_.nv);
  }
  q_stage_ = Vector::Zero(model_.nq);
  dq_ = Vector::Zero(model_.nv);
  velocity_ = Vector::Zero(model_.nv);
}

const Vector& ProjectedPlant::acceleration(const Vector& q, const Vector& v, const Vector& tau) {
  if (free_) return pin::aba(model_, data_, q, v, tau);
  return pin::constraintDynamics(model_, data_, q, v, tau, constraints_, constraint_datas_, settings_);
}

Status ProjectedPlant::step(Vector& q, const Vector& v, const Vector& tau_actuated, double dt, Vector& v_active) {
  const Plan& plan = kinematics_->plan();
  tau_.setZero();
  for (size_t i = 0; i < plan.idx_v_actuated.size(); ++i) tau_[plan.idx_v_actuated[i]] = tau_actuated[static_cast<Eigen::Index>(i)];
  const double h = 0.5 * dt;
  // the stages (q + c v_i, v + c a_i) in the buffers sized at construction
  const double steps[3] = {h, h, dt};
  v_[0] = v;
  a_[0] = acceleration(q, v_[0], tau_);
  for (int i = 1; i < 4; ++i) {
    v_[i] = v + steps[i - 1] * a_[i - 1];
    dq_ = steps[i - 1] * v_[i - 1];
    pin::integrate(model_, q, dq_, q_stage_);
    a_[i] = acceleration(q_stage_, v_[i], tau_);
  }
  const double w = dt / 6.0;
  dq_ = w * (v_[0] + 2.0 * v_[1] + 2.0 * v_[2] + v_[3]);
  velocity_ = v + w * (a_[0] + 2.0 * a_[1] + 2.0 * a_[2] + a_[3]);
  pin::integrate(model_, q, dq_, q_stage_);
  q = q_stage_;
  const Status status = kinematics_->solve_passive(q);
  v_active.resize(static_cast<Eigen::Index>(plan.idx_v_active.size()));
  for (size_t i = 0; i < plan.idx_v_active.size(); ++i) v_active[static_cast<Eigen::Index>(i)] = velocity_[plan.idx_v_active[i]];
  return status;
}

}  // namespace parallel_adaptive
