// The model-based baselines: computed torque and PD plus gravity (controllers/model_based.py).
//
//   computed torque: v̇_a = J_e⁻¹(ν̇ − k_d ė − k_p e − drift),  τ = Pᵀ RNEA(q, v, P v̇_a + Ṗ v_a)
//                    drift = B J̇_T v_a (+ [0; Ẇ ω] for a pose); a redundant task takes J_e⁺ and
//                    adds N(k_p (q_a* − q_a) − k_d v_a)
//   PD + gravity:    τ = −J_eᵀ(k_p e + k_d ė) + Pᵀ g(q)
//
// on the model's closed-loop state at the measurement, with the same errors as the adaptive
// laws (vector or pose) and minimum-norm torques with redundant actuation.
#pragma once

#include <memory>

#include "task_law.hpp"

namespace parallel_adaptive {

class ModelLaw : public TaskLaw {
 public:
  enum Kind { computed_torque = 0, pd_gravity = 1 };

  ModelLaw(std::shared_ptr<ClosedLoopKernel> model, int kind, double kp, double kd, bool pose);

  // the posture q_a* of a redundant task (the active coordinates of the run's start)
  void set_posture(const VectorRef& q_active) { posture_ = q_active; }

  // singular when the model's A_p is (its σ bound below tolerance) or its task Jacobian is
  Status compute(const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
                 const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot,
                 const VectorRef& theta) override;
  int signal_size() const override { return static_cast<int>(e.size()); }  // e
  void write_signals(double* out) const override;

  Vector e, e_dot;

 private:
  // v̇_a of the computed-torque law from its right-hand side rhs_; false at a singular J_e
  bool task_acceleration(const VectorRef& q);

  std::shared_ptr<ClosedLoopKernel> model_;
  Kind kind_;
  double kp_, kd_;
  bool is_pose_, redundant_, redundantly_actuated_;
  int na_, task_;
  PoseError pose_;
  MinimumNorm minimum_norm_;
  Matrix J_;
  TaskInverse inverse_;  // J_e⁺ of a redundant task
  Eigen::PartialPivLU<Matrix> lu_;
  Eigen::JacobiSVD<Matrix> svd_;
  Vector v_active_, rhs_, drift_, a_active_, a_, force_, posture_, null_, task_buffer_, q_vector_, v_vector_;
};

}  // namespace parallel_adaptive
