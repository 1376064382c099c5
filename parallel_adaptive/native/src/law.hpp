// The adaptive task-space laws on the lifted regressors: backstepping and adaptive Jacobian.
//
// The per-step work of parallel_adaptive/controllers/adaptive_task.py, backstepping.py and
// adaptive_jacobian.py for a task of as many coordinates as the independent ones (one
// law with the matrices of either):
//
//   e = x − x_d,  q̇_r = Ĵ⁻¹(ẋ_d − α e),  q̈_r = Ĵ⁻¹(ẍ_d − α ė − (dĴ/dt) q̇_r),  ρ = q̇_a − q̇_r
//   τ = Y1(q̇_r, q̈_r) θ̂1 − Ĵᵀ(K_p e + K_v ė) − K ρ
//   dθ̂1/dt = −Γ1 Y1ᵀ ρ,   dθ̂7/dt = γ7 ∘ Y7ᵀ(K_p e + K_v ė)
#pragma once

#include <memory>

#include "lifted.hpp"

namespace parallel_adaptive {

struct LawGains {
  double alpha;      // task-error gain of q̇_r [1/s]
  Matrix Kp, Kv;     // (task, task): the error weights of τ and of dθ̂7/dt
  Matrix K;          // (n_active, n_active): velocity-error gain
  Matrix Gamma1;     // (n1, n1)
  Vector gamma7;     // (k,)
};

class AdaptiveLaw {
 public:
  AdaptiveLaw(std::shared_ptr<LiftedKernel> lifted, LawGains gains, double jacobian_tolerance);

  // The law at (q, v, x, ẋ) and the reference (x_d, ẋ_d, ẍ_d), with the estimates θ = [θ̂1, θ̂7].
  Status compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                 const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot, const VectorRef& theta);

  const LiftedKernel& lifted() const { return *lifted_; }
  int n_state() const { return static_cast<int>(rate.size()); }
  // the sizes of tau, rate, e, rho, q̇_r, q̈_r, the order of write_outputs
  int output_size() const { return static_cast<int>(tau.size() + rate.size() + e.size() + 3 * rho.size()); }
  // tau, rate, e, rho, q̇_r and q̈_r one after the other, into out (output_size())
  void write_outputs(double* out) const;

  // results of the last compute
  Vector tau, rate, e, e_dot, rho, qr_dot, qr_ddot;
  double bound = 0.0;  // 1/‖Ĵ⁻¹‖_F, a lower bound of σ_min(Ĵ)

 private:
  std::shared_ptr<LiftedKernel> lifted_;
  LawGains gains_;
  double tolerance_;
  int n1_, k_, na_, task_;
  Matrix J_, J_dot_, J_inv_;
  Eigen::PartialPivLU<Matrix> lu_;
  Vector v_active_, weighted_, u_, rate7_, J_dot_qr_, basis_v_, basis_qr_, Y1t_rho_;
  Indices idx_v_active_;
};

}  // namespace parallel_adaptive
