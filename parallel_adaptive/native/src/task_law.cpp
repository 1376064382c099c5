#include "task_law.hpp"

#include <cmath>

#include <pinocchio/spatial.hpp>

namespace parallel_adaptive {

namespace {

constexpr double kSeriesAngle = 0.25;  // pose.SERIES_ANGLE

// c(θ) and c'(θ)/θ of W = I − ½[e]× + c [e]ײ (pose._coefficients)
void log_coefficients(double angle, double& c, double& d) {
  const double s = angle * angle;
  if (angle < kSeriesAngle) {
    c = 1.0 / 12.0 + s * (1.0 / 720.0 + s * (1.0 / 30240.0 + s / 1209600.0));
    d = 1.0 / 360.0 + s * (1.0 / 7560.0 + s * (1.0 / 201600.0 + s / 5987520.0));
    return;
  }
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

void TaskLaw::write_outputs(double* out) const {
  Eigen::Map<Vector>(out, tau.size()) = tau;
  out += tau.size();
  Eigen::Map<Vector>(out, rate.size()) = rate;
  write_signals(out + rate.size());
}

MinimumNorm::MinimumNorm(Indices actuated, int n_active)
    : actuated_(std::move(actuated)), W_(Matrix::Zero(static_cast<Eigen::Index>(actuated_.size()), n_active)),
      WtW_(Matrix::Zero(n_active, n_active)), llt_(n_active), solution_(Vector::Zero(n_active)) {}

void MinimumNorm::torques(const Matrix& P, const Vector& force, Vector& tau) {
  for (size_t i = 0; i < actuated_.size(); ++i) W_.row(static_cast<Eigen::Index>(i)) = P.row(actuated_[i]);
  WtW_.noalias() = W_.transpose() * W_;  // I + W_rᵀW_r: positive definite
  llt_.compute(WtW_);
  solution_ = llt_.solve(force);
  tau.noalias() = W_ * solution_;
}

TaskInverse::TaskInverse(Eigen::Index rows, Eigen::Index cols)
    : inverse(Matrix::Zero(cols, rows)), gram_(Matrix::Zero(rows, rows)), gram_inv_(gram_), lu_(rows) {}

double TaskInverse::compute(const Matrix& J) {
  double norm;
  if (J.rows() < J.cols()) {
    gram_.noalias() = J * J.transpose();
    lu_.compute(gram_);
    gram_inv_ = lu_.inverse();
    inverse.noalias() = J.transpose() * gram_inv_;
    norm = gram_inv_.norm();
    return std::isfinite(norm) && norm > 0.0 ? std::sqrt(1.0 / norm) : 0.0;
  }
  lu_.compute(J);
  inverse = lu_.inverse();
  norm = inverse.norm();
  return std::isfinite(norm) && norm > 0.0 ? 1.0 / norm : 0.0;
}

PoseError::PoseError() : e(Vector::Zero(6)), e_dot(Vector::Zero(6)), nu(Vector::Zero(6)), nu_dot(Vector::Zero(6)) {
  W.setIdentity();
  W_dot.setZero();
}

void PoseError::compute(const VectorRef& x, const VectorRef& x_dot, const VectorRef& x_d, const VectorRef& xd_dot,
                        const VectorRef& xd_ddot) {
  const Eigen::Matrix3d R = rotation(x), R_d = rotation(x_d);
  e.head<3>() = x.head<3>() - x_d.head<3>();
  const Eigen::Vector3d e_R = pinocchio::log3(Eigen::Matrix3d(R * R_d.transpose()));
  e.tail<3>() = e_R;
  double c, d;
  log_coefficients(e_R.norm(), c, d);
  const Eigen::Matrix3d S = pinocchio::skew(e_R);
  W = Eigen::Matrix3d::Identity() - 0.5 * S + c * S * S;
  const Eigen::Vector3d omega_d = xd_dot.tail<3>();
  nu.head<3>() = xd_dot.head<3>();
  nu.tail<3>() = W.transpose() * omega_d;
  e_dot.head<3>() = x_dot.head<3>() - xd_dot.head<3>();
  e_dot.tail<3>() = W * x_dot.tail<3>() - nu.tail<3>();
  const Eigen::Vector3d e_R_dot = e_dot.tail<3>();
  const Eigen::Matrix3d Sd = pinocchio::skew(e_R_dot);
  W_dot = -0.5 * Sd + (d * e_R.dot(e_R_dot)) * S * S + c * (S * Sd + Sd * S);
  nu_dot.head<3>() = xd_ddot.head<3>();
  nu_dot.tail<3>() = W_dot.transpose() * omega_d + W.transpose() * xd_ddot.tail<3>();
}

}  // namespace parallel_adaptive
