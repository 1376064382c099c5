#include "model_law.hpp"

#include <cmath>

namespace parallel_adaptive {

namespace {

constexpr double kTaskTolerance = 1e-9;  // the task Jacobian's tolerance of model_based.ComputedTorque

}  // namespace

ModelLaw::ModelLaw(std::shared_ptr<ClosedLoopKernel> model, int kind, double kp, double kd, bool pose)
    : model_(std::move(model)), kind_(static_cast<Kind>(kind)), kp_(kp), kd_(kd), is_pose_(pose) {
  const Plan& plan = model_->plan();
  na_ = static_cast<int>(plan.idx_v_active.size());
  task_ = static_cast<int>(model_->J_T.rows());
  redundant_ = task_ < na_;
  redundantly_actuated_ = plan.idx_v_actuated.size() > plan.idx_v_active.size();
  const Eigen::Index nv = model_->model().nv;
  tau = Vector::Zero(static_cast<Eigen::Index>(plan.idx_v_actuated.size()));
  rate = Vector::Zero(0);
  if (redundantly_actuated_) minimum_norm_ = MinimumNorm(plan.idx_v_actuated, na_);
  e = e_dot = rhs_ = drift_ = task_buffer_ = Vector::Zero(task_);
  v_active_ = a_active_ = force_ = posture_ = null_ = Vector::Zero(na_);
  a_ = v_vector_ = Vector::Zero(nv);
  q_vector_ = Vector::Zero(model_->model().nq);
  J_ = Matrix::Zero(task_, na_);
  inverse_ = TaskInverse(task_, na_);
  lu_ = Eigen::PartialPivLU<Matrix>(na_);
  svd_ = Eigen::JacobiSVD<Matrix>(task_, na_);
}

bool ModelLaw::task_acceleration(const VectorRef& q) {
  if (!redundant_) {  // σ_min(J_e) by an SVD, then a solve (base.solve_task_jacobian)
    svd_.compute(J_);
    bound = svd_.singularValues().size() ? svd_.singularValues().minCoeff() : 0.0;
    if (!(bound >= kTaskTolerance)) return false;
    lu_.compute(J_);
    a_active_ = lu_.solve(rhs_);
    return true;
  }
  // J_e⁺ with the Gram bound (base.inverse_task_jacobian), and the posture in the null space
  bound = inverse_.compute(J_);
  if (!(bound >= kTaskTolerance)) return false;
  const Indices& idx_q = model_->plan().idx_q_active;
  for (int i = 0; i < na_; ++i)
    null_[i] = -kp_ * (q[idx_q[static_cast<size_t>(i)]] - posture_[i]) - kd_ * v_active_[i];
  a_active_.noalias() = inverse_.inverse * rhs_;
  a_active_ += null_;
  task_buffer_.noalias() = J_ * null_;
  a_active_.noalias() -= inverse_.inverse * task_buffer_;
  return true;
}

Status ModelLaw::compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                         const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot, const VectorRef&) {
  ClosedLoopKernel& model = *model_;
  q_vector_ = q;
  v_vector_ = v;
  Status status = model.compute_state(q_vector_, v_vector_, true);
  if (status != Status::ok) return status;
  const Plan& plan = model.plan();
  for (int i = 0; i < na_; ++i) v_active_[i] = v[plan.idx_v_active[static_cast<size_t>(i)]];
  J_ = model.J_T;
  const bool computed_torque = kind_ == computed_torque;
  if (computed_torque) drift_.noalias() = model.J_T_dot * v_active_;
  if (is_pose_) {
    pose_.compute(x, x_dot, x_d, xd_dot, xd_ddot);
    e = pose_.e;
    e_dot = pose_.e_dot;
    J_.bottomRows<3>() = pose_.W * model.J_T.bottomRows<3>();
    if (computed_torque) {  // ë = Ḃẋ + B(J_T v̇_a + J̇_T v_a) − ν̇_d
      drift_.tail<3>() = (pose_.W * drift_.tail<3>() + pose_.W_dot * x_dot.tail<3>()).eval();
      rhs_ = pose_.nu_dot - kd_ * e_dot - kp_ * e - drift_;
    }
  } else {
    e = x - x_d;
    e_dot = x_dot - xd_dot;
    if (computed_torque) rhs_ = xd_ddot - kd_ * e_dot - kp_ * e - drift_;
  }
  if (computed_torque) {
    if (!task_acceleration(q)) return Status::singular;
    // τ = M1 v̇_a + C1 v_a + G1 = Pᵀ(M a + c + g) with a = P v̇_a + Ṗ v_a: one RNEA
    a_.noalias() = model.P * a_active_;
    a_.noalias() += model.Pdot * v_active_;
    force_.noalias() = model.P.transpose() * model.rnea(q_vector_, v_vector_, a_);
  } else {
    rhs_ = kp_ * e + kd_ * e_dot;
    force_.noalias() = model.P.transpose() * model.gravity(q_vector_);
    force_.noalias() -= J_.transpose() * rhs_;
  }
  if (redundantly_actuated_) {
    minimum_norm_.torques(model.P, force_, tau);
  } else {
    tau = force_;
  }
  return Status::ok;
}

void ModelLaw::write_signals(double* out) const { Eigen::Map<Vector>(out, e.size()) = e; }

}  // namespace parallel_adaptive
