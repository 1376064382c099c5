// The adaptive task-space laws on the lifted regressors: backstepping and adaptive Jacobian.
//
// The per-step work of parallel_adaptive/controllers/adaptive_task.py, backstepping.py and
// adaptive_jacobian.py for a task of as many coordinates as the independent ones (one
// law with the matrices of either):
//
//   q̇_r = Ĵ_e⁻¹(ν − α e),  q̈_r = Ĵ_e⁻¹(ν̇ − α ė − (dĴ_e/dt) q̇_r),  ρ = q̇_a − q̇_r
//   τ = Y1(q̇_r, q̈_r) θ̂1 − Ĵ_eᵀ(K_p e + K_v ė) − K ρ
//   dθ̂1/dt = −Γ1 Y1ᵀ ρ,   dθ̂7/dt = γ7 ∘ (B Y7)ᵀ(K_p e + K_v ė)
//
// For a task smaller than the independent coordinates (controllers/redundancy.py), Ĵ_e⁻¹ is
// Ĵ_e⁺ = Ĵ_eᵀ(Ĵ_eĴ_eᵀ)⁻¹ and the null space follows the posture ζ = −α(q_a − q_a*):
//   q̇_r = Ĵ_e⁺(ν − α e) + N ζ,  q̈_r = Ĵ_e⁺(ν̇ − α ė − (dĴ_e/dt) q̇_r) + N(ζ̇ + (dĴ_e/dt)ᵀ(Ĵ_eĴ_eᵀ)⁻¹(ν − α e − Ĵ_e ζ)).
// With redundant actuation the law's generalized force f is distributed by minimum norm,
// τ = W(WᵀW)⁻¹f with W = S_act P of the model (dynamics/actuation.py).
// For a vector task e = x − x_d, ν = ẋ_d and B = I. For a pose task (kinematics/pose.py),
// x and x_d are (p, quaternion x, y, z, w), ẋ the twist (ṗ, ω), e = (p − p_d, log3(R R_dᵀ)),
// B = blockdiag(I, W) with W = J_l⁻¹(e_R), ν = (ṗ_d, Wᵀω_d), and Ĵ_e = B Ĵ.
#pragma once

#include <memory>

#include "lifted.hpp"
#include "task_law.hpp"

namespace parallel_adaptive {

struct LawGains {
  double alpha;      // task-error gain of q̇_r [1/s]
  Matrix Kp, Kv;     // (task, task): the error weights of τ and of dθ̂7/dt
  Matrix K;          // (n_active, n_active): velocity-error gain
  Matrix Gamma1;     // (n1, n1)
  Vector gamma7;     // (k,)
};

class AdaptiveLaw : public TaskLaw {
 public:
  // allocation: the model's kernel with redundant actuation (its P gives W), else null
  AdaptiveLaw(std::shared_ptr<LiftedKernel> lifted, LawGains gains, double jacobian_tolerance, bool pose,
              std::shared_ptr<ClosedLoopKernel> allocation);

  // The law at (q, v, x, ẋ) and the reference (x_d, ẋ_d, ẍ_d), with the estimates θ = [θ̂1, θ̂7].
  Status compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                 const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot,
                 const VectorRef& theta) override;
  // e, ρ, q̇_r, q̈_r
  int signal_size() const override { return static_cast<int>(e.size() + 3 * rho.size()); }
  void write_signals(double* out) const override;

  // the posture q_a* of a redundant task (the active coordinates of the run's start)
  void set_posture(const VectorRef& q_active) { posture_ = q_active; }

  const LiftedKernel& lifted() const { return *lifted_; }
  int n_state() const { return static_cast<int>(rate.size()); }

  // results of the last compute (and tau, rate; bound = 1/‖Ĵ_e⁻¹‖_F, a lower bound of σ_min(Ĵ_e))
  Vector e, e_dot, rho, qr_dot, qr_ddot;

 private:
  // q̇_r and q̈_r of a redundant task, from u = ν − α e
  void redundant_reference(const VectorRef& q);
  // τ from the generalized force f (itself without redundant actuation)
  void allocate(const VectorRef& q);

  std::shared_ptr<LiftedKernel> lifted_;
  std::shared_ptr<ClosedLoopKernel> allocation_;
  LawGains gains_;
  double tolerance_;
  bool is_pose_;
  PoseError pose_;
  bool redundant_;
  int n1_, k_, na_, task_;
  Matrix J_, J_dot_, J_e_, J_e_dot_;
  TaskInverse inverse_;  // Ĵ_e⁻¹, or Ĵ_e⁺ for a redundant task
  // Γ1's diagonal when it is diagonal (dθ̂1/dt is then an element-wise product), else empty
  Vector gamma1_diagonal_;
  Vector v_active_, weighted_, nu_, nu_dot_, u_, rate7_, J_dot_qr_, basis_v_, basis_qr_, Y1t_rho_;
  Vector posture_, zeta_, task_buffer_, task_buffer2_, joint_buffer_, force_;
  MinimumNorm minimum_norm_;
  Indices idx_v_active_;
};

}  // namespace parallel_adaptive
