// What the compiled loop needs of a control law, and the pose error the laws share.
#pragma once

#include "closed_loop.hpp"

namespace parallel_adaptive {

// A control law on a task: torques, the rate of its state, and the signals it records.
class TaskLaw {
 public:
  virtual ~TaskLaw() = default;

  // The law at (q, v, x, ẋ) and the reference (x_d, ẋ_d, ẍ_d), with the state θ (empty for none);
  // a status other than ok leaves the step to the Python code, which raises the error.
  virtual Status compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                         const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot,
                         const VectorRef& theta) = 0;
  // the recorded signals, one after the other, and their total size
  virtual int signal_size() const = 0;
  virtual void write_signals(double* out) const = 0;

  int output_size() const { return static_cast<int>(tau.size() + rate.size()) + signal_size(); }
  // tau, the state's rate, then the signals, into out (output_size())
  void write_outputs(double* out) const;

  Vector tau, rate;  // results of the last compute
  double bound = 0.0;  // the bound of the last singular task Jacobian
};

// Minimum-norm torques τ = W(WᵀW)⁻¹f, W = S_act P (dynamics/actuation.py), for redundant actuation.
class MinimumNorm {
 public:
  MinimumNorm() = default;
  MinimumNorm(Indices actuated, int n_active);
  // tau (n_actuators) from the force f (n_active) with the model's P at the state
  void torques(const Matrix& P, const Vector& force, Vector& tau);

 private:
  Indices actuated_;
  Matrix W_, WtW_;
  Eigen::LLT<Matrix> llt_;
  Vector solution_;
};

// Ĵ⁻¹ of a square task Jacobian, or Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹ of a wide one, with the lower bound of
// σ_min(Ĵ) of base.inverse_task_jacobian: 1/‖Ĵ⁻¹‖_F, or (1/‖(ĴĴᵀ)⁻¹‖_F)^½.
class TaskInverse {
 public:
  TaskInverse() = default;
  TaskInverse(Eigen::Index rows, Eigen::Index cols);
  // the inverse of J into `inverse`; returns the bound (0 when J is singular)
  double compute(const Matrix& J);

  Matrix inverse;

 private:
  Matrix gram_, gram_inv_;
  Eigen::PartialPivLU<Matrix> lu_;
};

// The pose error of kinematics/pose.py: e = (p − p_d, log3(R R_dᵀ)), ė = Bẋ − ν, with
// B = blockdiag(I, W), W = J_l⁻¹(e_R), ν = (ṗ_d, Wᵀω_d), and the rates Ẇ and ν̇.
// x and x_d are (p, quaternion x, y, z, w), ẋ the twist (ṗ, ω).
struct PoseError {
  Vector e, e_dot, nu, nu_dot;  // (6,)
  Eigen::Matrix3d W, W_dot;
  PoseError();
  void compute(const VectorRef& x, const VectorRef& x_dot, const VectorRef& x_d, const VectorRef& xd_dot,
               const VectorRef& xd_ddot);
};

}  // namespace parallel_adaptive
