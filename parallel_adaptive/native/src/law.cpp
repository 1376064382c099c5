#include "law.hpp"

#include <cmath>

#include <pinocchio/spatial.hpp>

namespace parallel_adaptive {

namespace {

constexpr double kSeriesAngle = 0.25;  // pose.SERIES_ANGLE

// c(θ) and c'(θ)/θ of W = I − ½[e]× + c [e]ײ (pose._coefficients)
void log_coefficients(double angle, double& c, double& d) {
  if (angle < kSeriesAngle) {
    const double s = angle * angle;
    c = 1.0 / 12.0 + s * (1.0 / 720.0 + s * (1.0 / 30240.0 + s / 1209600.0));
    d = 1.0 / 360.0 + s * (1.0 / 7560.0 + s * (1.0 / 201600.0 + s / 5987520.0));
    return;
  }
  const double s = angle * angle;
  const double cot = 1.0 / std::tan(0.5 * angle);
  c = 1.0 / s - cot / (2.0 * angle);
  const double cos = std::cos(angle);
  d = -2.0 / (s * s) + 0.5 / s + cot / (2.0 * s * angle) + cos / (2.0 * s * (1.0 - cos));
}

// the rotation of a pose vector (p, quaternion x, y, z, w), its quaternion normalized
Eigen::Matrix3d rotation(const VectorRef& x) {
  return Eigen::Quaterniond(x[6], x[3], x[4], x[5]).normalized().toRotationMatrix();
}

}  // namespace

AdaptiveLaw::AdaptiveLaw(std::shared_ptr<LiftedKernel> lifted, LawGains gains, double jacobian_tolerance, bool pose,
                         std::shared_ptr<ClosedLoopKernel> allocation)
    : lifted_(std::move(lifted)), allocation_(std::move(allocation)), gains_(std::move(gains)),
      tolerance_(jacobian_tolerance), pose_(pose) {
  na_ = lifted_->n_active();
  task_ = lifted_->task_dim();
  n1_ = lifted_->n_dynamic();
  k_ = static_cast<int>(lifted_->basis.size()) - 1;
  idx_v_active_ = lifted_->sample(0).plan().idx_v_active;
  redundant_ = task_ < na_;
  J_ = J_dot_ = J_e_ = J_e_dot_ = Matrix::Zero(task_, na_);
  J_inv_ = Matrix::Zero(na_, task_);
  gram_ = gram_inv_ = Matrix::Zero(task_, task_);
  lu_ = Eigen::PartialPivLU<Matrix>(task_);
  posture_ = zeta_ = joint_buffer_ = Vector::Zero(na_);
  task_buffer_ = task_buffer2_ = Vector::Zero(task_);
  rho = qr_dot = qr_ddot = v_active_ = force_ = force_solution_ = Vector::Zero(na_);
  const Eigen::Index n_actuators =
      allocation_ ? static_cast<Eigen::Index>(allocation_->plan().idx_v_actuated.size()) : na_;
  tau = Vector::Zero(n_actuators);
  W_act_ = Matrix::Zero(n_actuators, na_);
  WtW_ = Matrix::Zero(na_, na_);
  llt_ = Eigen::LLT<Matrix>(na_);
  e = e_dot = weighted_ = nu_ = nu_dot_ = u_ = J_dot_qr_ = basis_v_ = basis_qr_ = Vector::Zero(task_);
  rate = Vector::Zero(n1_ + k_);
  rate7_ = Vector::Zero(k_);
  Y1t_rho_ = Vector::Zero(n1_);
  W_.setIdentity();
  W_dot_.setZero();
}

void AdaptiveLaw::pose_error(const VectorRef& x, const VectorRef& x_dot, const VectorRef& x_d,
                             const VectorRef& xd_dot, const VectorRef& xd_ddot) {
  const Eigen::Matrix3d R = rotation(x), R_d = rotation(x_d);
  e.head<3>() = x.head<3>() - x_d.head<3>();
  const Eigen::Vector3d e_R = pinocchio::log3(Eigen::Matrix3d(R * R_d.transpose()));
  e.tail<3>() = e_R;
  double c, d;
  log_coefficients(e_R.norm(), c, d);
  const Eigen::Matrix3d S = pinocchio::skew(e_R);
  W_ = Eigen::Matrix3d::Identity() - 0.5 * S + c * S * S;
  const Eigen::Vector3d omega_d = xd_dot.tail<3>();
  nu_.head<3>() = xd_dot.head<3>();
  nu_.tail<3>() = W_.transpose() * omega_d;
  e_dot.head<3>() = x_dot.head<3>() - xd_dot.head<3>();
  e_dot.tail<3>() = W_ * x_dot.tail<3>() - nu_.tail<3>();
  const Eigen::Vector3d e_R_dot = e_dot.tail<3>();
  const Eigen::Matrix3d Sd = pinocchio::skew(e_R_dot);
  W_dot_ = -0.5 * Sd + (d * e_R.dot(e_R_dot)) * S * S + c * (S * Sd + Sd * S);
  nu_dot_.head<3>() = xd_ddot.head<3>();
  nu_dot_.tail<3>() = W_dot_.transpose() * omega_d + W_.transpose() * xd_ddot.tail<3>();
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
  if (pose_) {
    pose_error(x, x_dot, x_d, xd_dot, xd_ddot);
    J_e_.bottomRows<3>() = W_ * J_.bottomRows<3>();
  } else {
    e = x - x_d;
    e_dot = x_dot - xd_dot;
    nu_ = xd_dot;
    nu_dot_ = xd_ddot;
  }
  if (!invert()) return Status::singular;
  u_ = nu_ - gains_.alpha * e;
  // dθ̂7/dt = γ7 ∘ (B Y7)ᵀ(K_p e + K_v ė), row i of Y7ᵀ being J_i v_a
  weighted_.noalias() = gains_.Kp * e;
  weighted_.noalias() += gains_.Kv * e_dot;
  for (int i = 0; i < k_; ++i) {
    basis_v_.noalias() = lifted.basis[static_cast<size_t>(i + 1)] * v_active_;
    if (pose_) basis_v_.tail<3>() = (W_ * basis_v_.tail<3>()).eval();
    rate7_[i] = gains_.gamma7[i] * basis_v_.dot(weighted_);
  }
  if (redundant_) {
    redundant_reference(q);
  } else {
    qr_dot.noalias() = J_inv_ * u_;
    // (dĴ/dt) q̇_r = (J̇_0 + Σ θ̂7_i J̇_i) q̇_r + Σ (dθ̂7_i/dt) J_i q̇_r
    J_dot_qr_.noalias() = J_dot_ * qr_dot;
    for (int i = 0; i < k_; ++i) {
      basis_qr_.noalias() = lifted.basis[static_cast<size_t>(i + 1)] * qr_dot;
      J_dot_qr_ += rate7_[i] * basis_qr_;
    }
    if (pose_) {  // d(B Ĵ)/dt q̇_r = B (dĴ/dt) q̇_r + [0; Ẇ Ĵ_ω q̇_r]
      const Eigen::Vector3d angular = J_.bottomRows<3>() * qr_dot;
      J_dot_qr_.tail<3>() = (W_ * J_dot_qr_.tail<3>() + W_dot_ * angular).eval();
    }
    u_ = nu_dot_ - gains_.alpha * e_dot - J_dot_qr_;
    qr_ddot.noalias() = J_inv_ * u_;
  }
  rho = v_active_ - qr_dot;
  const Matrix& Y1 = lifted.regressor(qr_dot, qr_ddot);
  force_.noalias() = Y1 * theta.head(n1_);
  force_.noalias() -= J_e_.transpose() * weighted_;
  force_.noalias() -= gains_.K * rho;
  allocate(q);
  Y1t_rho_.noalias() = Y1.transpose() * rho;
  rate.head(n1_).noalias() = -gains_.Gamma1 * Y1t_rho_;
  rate.tail(k_) = rate7_;
  return Status::ok;
}

bool AdaptiveLaw::invert() {
  if (redundant_) {  // Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹, with (1/‖(ĴĴᵀ)⁻¹‖_F)^½ ≤ σ_min(Ĵ)
    gram_.noalias() = J_e_ * J_e_.transpose();
    lu_.compute(gram_);
    gram_inv_ = lu_.inverse();
    J_inv_.noalias() = J_e_.transpose() * gram_inv_;
    const double norm = gram_inv_.norm();
    bound = std::isfinite(norm) && norm > 0.0 ? std::sqrt(1.0 / norm) : 0.0;
  } else {
    lu_.compute(J_e_);
    J_inv_ = lu_.inverse();
    const double norm = J_inv_.norm();
    bound = std::isfinite(norm) && norm > 0.0 ? 1.0 / norm : 0.0;
  }
  return bound >= tolerance_;
}

void AdaptiveLaw::redundant_reference(const VectorRef& q) {
  const LiftedKernel& lifted = *lifted_;
  const Indices& idx_q = lifted.sample(0).plan().idx_q_active;
  // dĴ_e/dt = B (J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i) (+ [0; Ẇ Ĵ_ω] for a pose)
  J_e_dot_ = J_dot_;
  for (int i = 0; i < k_; ++i) J_e_dot_ += rate7_[i] * lifted.basis[static_cast<size_t>(i + 1)];
  if (pose_) J_e_dot_.bottomRows<3>() = (W_ * J_e_dot_.bottomRows<3>() + W_dot_ * J_.bottomRows<3>()).eval();
  // ζ = −α(q_a − q_a*), ζ̇ = −α v_a;  q̇_r = Ĵ⁺u + ζ − Ĵ⁺(Ĵζ)
  for (int i = 0; i < na_; ++i) zeta_[i] = -gains_.alpha * (q[idx_q[static_cast<size_t>(i)]] - posture_[i]);
  task_buffer_.noalias() = J_e_ * zeta_;
  qr_dot.noalias() = J_inv_ * u_;
  qr_dot += zeta_;
  qr_dot.noalias() -= J_inv_ * task_buffer_;
  // w = ζ̇ + (dĴ/dt)ᵀ Ĵ⁺ᵀ Ĵ⁺ (u − Ĵζ), and q̈_r = Ĵ⁺(u̇ − (dĴ/dt) q̇_r) + w − Ĵ⁺(Ĵ w)
  task_buffer_ = u_ - task_buffer_;
  joint_buffer_.noalias() = J_inv_ * task_buffer_;
  task_buffer2_.noalias() = J_inv_.transpose() * joint_buffer_;
  joint_buffer_.noalias() = J_e_dot_.transpose() * task_buffer2_;
  joint_buffer_ -= gains_.alpha * v_active_;
  task_buffer_.noalias() = J_e_ * joint_buffer_;
  qr_ddot = joint_buffer_;
  qr_ddot.noalias() -= J_inv_ * task_buffer_;
  task_buffer_ = nu_dot_ - gains_.alpha * e_dot;
  task_buffer_.noalias() -= J_e_dot_ * qr_dot;
  qr_ddot.noalias() += J_inv_ * task_buffer_;
}

void AdaptiveLaw::allocate(const VectorRef& q) {
  if (!allocation_) {
    tau = force_;
    return;
  }
  allocation_->compute_positions(q, false);
  const Indices& actuated = allocation_->plan().idx_v_actuated;
  for (size_t i = 0; i < actuated.size(); ++i) W_act_.row(static_cast<Eigen::Index>(i)) = allocation_->P.row(actuated[i]);
  WtW_.noalias() = W_act_.transpose() * W_act_;  // I + W_rᵀW_r: positive definite
  llt_.compute(WtW_);
  force_solution_ = llt_.solve(force_);
  tau.noalias() = W_act_ * force_solution_;
}

void AdaptiveLaw::write_outputs(double* out) const {
  for (const Vector* part : {&tau, &rate, &e, &rho, &qr_dot, &qr_ddot}) {
    Eigen::Map<Vector>(out, part->size()) = *part;
    out += part->size();
  }
}

}  // namespace parallel_adaptive
