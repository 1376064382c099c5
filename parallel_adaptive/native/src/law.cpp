#include "law.hpp"

#include <cmath>

namespace parallel_adaptive {

AdaptiveLaw::AdaptiveLaw(std::shared_ptr<LiftedKernel> lifted, LawGains gains, double jacobian_tolerance)
    : lifted_(std::move(lifted)), gains_(std::move(gains)), tolerance_(jacobian_tolerance) {
  na_ = lifted_->n_active();
  task_ = lifted_->task_dim();
  n1_ = lifted_->n_dynamic();
  k_ = static_cast<int>(lifted_->basis.size()) - 1;
  idx_v_active_ = lifted_->sample(0).plan().idx_v_active;
  J_ = J_dot_ = Matrix::Zero(task_, na_);
  J_inv_ = Matrix::Zero(na_, task_);
  lu_ = Eigen::PartialPivLU<Matrix>(task_);
  tau = rho = qr_dot = qr_ddot = v_active_ = Vector::Zero(na_);
  e = e_dot = weighted_ = u_ = J_dot_qr_ = basis_v_ = basis_qr_ = Vector::Zero(task_);
  rate = Vector::Zero(n1_ + k_);
  rate7_ = Vector::Zero(k_);
  Y1t_rho_ = Vector::Zero(n1_);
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
  e = x - x_d;
  e_dot = x_dot - xd_dot;
  lu_.compute(J_);
  J_inv_ = lu_.inverse();
  const double norm = J_inv_.norm();
  bound = std::isfinite(norm) && norm > 0.0 ? 1.0 / norm : 0.0;
  if (!(bound >= tolerance_)) return Status::singular;
  u_ = xd_dot - gains_.alpha * e;
  qr_dot.noalias() = J_inv_ * u_;
  // dθ̂7/dt = γ7 ∘ Y7ᵀ(K_p e + K_v ė), row i of Y7ᵀ being J_i v_a
  weighted_.noalias() = gains_.Kp * e;
  weighted_.noalias() += gains_.Kv * e_dot;
  // (dĴ/dt) q̇_r = (J̇_0 + Σ θ̂7_i J̇_i) q̇_r + Σ (dθ̂7_i/dt) J_i q̇_r
  J_dot_qr_.noalias() = J_dot_ * qr_dot;
  for (int i = 0; i < k_; ++i) {
    const Matrix& Ji = lifted.basis[static_cast<size_t>(i + 1)];
    basis_v_.noalias() = Ji * v_active_;
    basis_qr_.noalias() = Ji * qr_dot;
    rate7_[i] = gains_.gamma7[i] * basis_v_.dot(weighted_);
    J_dot_qr_ += rate7_[i] * basis_qr_;
  }
  u_ = xd_ddot - gains_.alpha * e_dot - J_dot_qr_;
  qr_ddot.noalias() = J_inv_ * u_;
  rho = v_active_ - qr_dot;
  const Matrix& Y1 = lifted.regressor(qr_dot, qr_ddot);
  tau.noalias() = Y1 * theta.head(n1_);
  tau.noalias() -= J_.transpose() * weighted_;
  tau.noalias() -= gains_.K * rho;
  Y1t_rho_.noalias() = Y1.transpose() * rho;
  rate.head(n1_).noalias() = -gains_.Gamma1 * Y1t_rho_;
  rate.tail(k_) = rate7_;
  return Status::ok;
}

void AdaptiveLaw::write_outputs(double* out) const {
  for (const Vector* part : {&tau, &rate, &e, &rho, &qr_dot, &qr_ddot}) {
    Eigen::Map<Vector>(out, part->size()) = *part;
    out += part->size();
  }
}

}  // namespace parallel_adaptive
