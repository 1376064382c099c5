#include "law.hpp"

#include <cmath>

namespace parallel_adaptive {

AdaptiveLaw::AdaptiveLaw(std::shared_ptr<LiftedKernel> lifted, LawGains gains, double jacobian_tolerance, bool pose,
                         std::shared_ptr<ClosedLoopKernel> allocation)
    : lifted_(std::move(lifted)), allocation_(std::move(allocation)), gains_(std::move(gains)),
      tolerance_(jacobian_tolerance), is_pose_(pose) {
  na_ = lifted_->n_active();
  task_ = lifted_->task_dim();
  n1_ = lifted_->n_dynamic();
  k_ = static_cast<int>(lifted_->basis.size()) - 1;
  idx_v_active_ = lifted_->sample(0).plan().idx_v_active;
  redundant_ = task_ < na_;
  J_ = J_dot_ = J_e_ = J_e_dot_ = Matrix::Zero(task_, na_);
  inverse_ = TaskInverse(task_, na_);
  posture_ = zeta_ = joint_buffer_ = Vector::Zero(na_);
  task_buffer_ = task_buffer2_ = Vector::Zero(task_);
  rho = qr_dot = qr_ddot = v_active_ = force_ = Vector::Zero(na_);
  tau = Vector::Zero(na_);
  if (allocation_) {
    const Indices& actuated = allocation_->plan().idx_v_actuated;
    tau = Vector::Zero(static_cast<Eigen::Index>(actuated.size()));
    minimum_norm_ = MinimumNorm(actuated, na_);
  }
  e = e_dot = weighted_ = nu_ = nu_dot_ = u_ = J_dot_qr_ = basis_v_ = basis_qr_ = Vector::Zero(task_);
  rate = Vector::Zero(n1_ + k_);
  rate7_ = Vector::Zero(k_);
  Y1t_rho_ = Vector::Zero(n1_);
  const Matrix& G = gains_.Gamma1;
  if (G.size() && G.rows() == G.cols() && (G - Matrix(G.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0)
    gamma1_diagonal_ = G.diagonal();
}

Status AdaptiveLaw::compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                            const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot,
                            const VectorRef& theta) {
  LiftedKernel& lifted = *lifted_;
  const Status status = lifted.evaluate(q, v);
  if (status != Status::ok) return status;
  for (int i = 0; i < na_; ++i) v_active_[i] = v[idx_v_active_[static_cast<size_t>(i)]];
  // Ĵ = J_0 + Σ θ̂7_i J_i and J̇_0 + Σ θ̂7_i J̇_i
  J_ = lifted.basis[0];
  J_dot_ = lifted.basis_rate[0];
  for (int i = 0; i < k_; ++i) {
    const double c = theta[n1_ + i];
    J_ += c * lifted.basis[static_cast<size_t>(i + 1)];
    J_dot_ += c * lifted.basis_rate[static_cast<size_t>(i + 1)];
  }
  J_e_ = J_;
  if (is_pose_) {
    pose_.compute(x, x_dot, x_d, xd_dot, xd_ddot);
    e = pose_.e;
    e_dot = pose_.e_dot;
    nu_ = pose_.nu;
    nu_dot_ = pose_.nu_dot;
    J_e_.bottomRows<3>() = pose_.W * J_.bottomRows<3>();
  } else {
    e = x - x_d;
    e_dot = x_dot - xd_dot;
    nu_ = xd_dot;
    nu_dot_ = xd_ddot;
  }
  bound = inverse_.compute(J_e_);
  if (!(bound >= tolerance_)) return Status::singular;
  u_ = nu_ - gains_.alpha * e;
  // dθ̂7/dt = γ7 ∘ (B Y7)ᵀ(K_p e + K_v ė), row i of Y7ᵀ being J_i v_a
  weighted_.noalias() = gains_.Kp * e;
  weighted_.noalias() += gains_.Kv * e_dot;
  for (int i = 0; i < k_; ++i) {
    basis_v_.noalias() = lifted.basis[static_cast<size_t>(i + 1)] * v_active_;
    if (is_pose_) basis_v_.tail<3>() = (pose_.W * basis_v_.tail<3>()).eval();
    rate7_[i] = gains_.gamma7[i] * basis_v_.dot(weighted_);
  }
  if (redundant_) {
    redundant_reference(q);
  } else {
    qr_dot.noalias() = inverse_.inverse * u_;
    // (dĴ/dt) q̇_r = (J̇_0 + Σ θ̂7_i J̇_i) q̇_r + Σ (dθ̂7_i/dt) J_i q̇_r
    J_dot_qr_.noalias() = J_dot_ * qr_dot;
    for (int i = 0; i < k_; ++i) {
      basis_qr_.noalias() = lifted.basis[static_cast<size_t>(i + 1)] * qr_dot;
      J_dot_qr_ += rate7_[i] * basis_qr_;
    }
    if (is_pose_) {  // d(B Ĵ)/dt q̇_r = B (dĴ/dt) q̇_r + [0; Ẇ Ĵ_ω q̇_r]
      const Eigen::Vector3d angular = J_.bottomRows<3>() * qr_dot;
      J_dot_qr_.tail<3>() = (pose_.W * J_dot_qr_.tail<3>() + pose_.W_dot * angular).eval();
    }
    u_ = nu_dot_ - gains_.alpha * e_dot - J_dot_qr_;
    qr_ddot.noalias() = inverse_.inverse * u_;
  }
  rho = v_active_ - qr_dot;
  const Matrix& Y1 = lifted.regressor(qr_dot, qr_ddot);
  force_.noalias() = Y1 * theta.head(n1_);
  force_.noalias() -= J_e_.transpose() * weighted_;
  force_.noalias() -= gains_.K * rho;
  allocate(q);
  Y1t_rho_.noalias() = Y1.transpose() * rho;
  if (gamma1_diagonal_.size()) {
    rate.head(n1_) = -gamma1_diagonal_.cwiseProduct(Y1t_rho_);
  } else {
    rate.head(n1_).noalias() = -gains_.Gamma1 * Y1t_rho_;
  }
  rate.tail(k_) = rate7_;
  return Status::ok;
}

void AdaptiveLaw::redundant_reference(const VectorRef& q) {
  const LiftedKernel& lifted = *lifted_;
  const Indices& idx_q = lifted.sample(0).plan().idx_q_active;
  // dĴ_e/dt = B (J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i) (+ [0; Ẇ Ĵ_ω] for a pose)
  J_e_dot_ = J_dot_;
  for (int i = 0; i < k_; ++i) J_e_dot_ += rate7_[i] * lifted.basis[static_cast<size_t>(i + 1)];
  if (is_pose_) J_e_dot_.bottomRows<3>() = (pose_.W * J_e_dot_.bottomRows<3>() + pose_.W_dot * J_.bottomRows<3>()).eval();
  // ζ = −α(q_a − q_a*), ζ̇ = −α v_a;  q̇_r = Ĵ⁺u + ζ − Ĵ⁺(Ĵζ)
  for (int i = 0; i < na_; ++i) zeta_[i] = -gains_.alpha * (q[idx_q[static_cast<size_t>(i)]] - posture_[i]);
  task_buffer_.noalias() = J_e_ * zeta_;
  qr_dot.noalias() = inverse_.inverse * u_;
  qr_dot += zeta_;
  qr_dot.noalias() -= inverse_.inverse * task_buffer_;
  // w = ζ̇ + (dĴ/dt)ᵀ Ĵ⁺ᵀ Ĵ⁺ (u − Ĵζ), and q̈_r = Ĵ⁺(u̇ − (dĴ/dt) q̇_r) + w − Ĵ⁺(Ĵ w)
  task_buffer_ = u_ - task_buffer_;
  joint_buffer_.noalias() = inverse_.inverse * task_buffer_;
  task_buffer2_.noalias() = inverse_.inverse.transpose() * joint_buffer_;
  joint_buffer_.noalias() = J_e_dot_.transpose() * task_buffer2_;
  joint_buffer_ -= gains_.alpha * v_active_;
  task_buffer_.noalias() = J_e_ * joint_buffer_;
  qr_ddot = joint_buffer_;
  qr_ddot.noalias() -= inverse_.inverse * task_buffer_;
  task_buffer_ = nu_dot_ - gains_.alpha * e_dot;
  task_buffer_.noalias() -= J_e_dot_ * qr_dot;
  qr_ddot.noalias() += inverse_.inverse * task_buffer_;
}

void AdaptiveLaw::allocate(const VectorRef& q) {
  if (!allocation_) {
    tau = force_;
    return;
  }
  allocation_->compute_positions(q, false);
  minimum_norm_.torques(allocation_->P, force_, tau);
}

void AdaptiveLaw::write_signals(double* out) const {
  for (const Vector* part : {&e, &rho, &qr_dot, &qr_ddot}) {
    Eigen::Map<Vector>(out, part->size()) = *part;
    out += part->size();
  }
}

}  // namespace parallel_adaptive
