// The lifted regressors of a parametrization: its sample models evaluated at the measured state.
//
// The per-step work of parallel_adaptive/identification/sample_batch.py on the same sample
// models, made by the Python LinearParametrization and handed over at construction: each
// sample's closed-loop state (a ClosedLoopKernel per sample), the task-Jacobian basis
// [J_0 … J_k] fitted over the samples, and the base-parameter regressor
// Σ_s P_sᵀ Y_SL,s G_s with the Slotine–Li regressors by polarization.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include <Eigen/SparseCore>

#include "closed_loop.hpp"

namespace parallel_adaptive {

// A tree of the regressor calls: the Slotine–Li regressor in one pass, projected, on the columns used.
//
// Polarization gives Y_SL = Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0) from two of
// Pinocchio's torque-regressor calls (Y₀ without gravity). slotine_li computes Pᵀ Y_SL in
// one forward pass: the body velocities of v and w_r are linear, so the two calls' body
// accelerations differ by S a_r + ½(V × S w + W × S v) (plus the joint bias c(u₁) − c(u₂)
// where the motion subspace moves), and their body regressors by B((V + W)/2, A) −
// B((V − W)/2, 0), which polarizing B's quadratic terms forms at once. Row j of Y holds
// S_jᵀ of the body regressors of j's subtree, moved to j's frame, so Pᵀ Y's columns of
// body b are U_bᵀ B_b, with U_b = Σ_{j supports b} X_{b←j} S_j P_j the body velocities of
// P's columns: they travel forward with V and W, and no backward pass is needed. Only the
// columns G reads are formed (tests/test_native.py compares it with the two calls).
struct RegressorTree {
  pinocchio::Model model;
  pinocchio::Data data;
  Indices angular, planar, free;  // first velocity index of each ball, planar and free-flyer joint
  explicit RegressorTree(const pinocchio::Model& tree);
  // a_r += δ(v, w_r): what polarization misses on Lie-group joints
  void correct(const Vector& v, const Vector& w_r, Vector& a_r) const;
  // the columns `used` (sorted, of the 10·(njoints − 1) of the tree's regressor) of the
  // output, projected on `projections` columns
  void use_columns(const Indices& used, int projections);
  // PtY (projections, used) = Pᵀ times the used columns of Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0),
  // with P (nv, projections)
  void slotine_li(const Vector& q, const Vector& v, const Vector& w_r, const Vector& a_r, const Matrix& P,
                  Eigen::Ref<Matrix> PtY);

  std::vector<Indices> local;  // per joint: its body's used columns among its 10
  Indices offset;              // per joint: where they start in the output
  std::vector<pinocchio::Motion> W;  // body velocities of w_r
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> U;  // body velocities of P's columns
  Vector half_sum, half_difference;  // (v ± w_r)/2, for joints with a bias
  Eigen::Matrix<double, 6, 10> body;  // B((V + W)/2, A) − B((V − W)/2, 0) of one body
  Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 10> projected;
};

class LiftedKernel {
 public:
  // samples: one kernel per sample model; basis_map (k+1, K): from the samples' J_T to the
  // basis; trees: the models of the regressor calls (one per sample; a smaller tree when
  // kept_q/kept_v are not empty); used: the tree-regressor columns that G reads; G: one
  // (K·used, r) matrix, or one per row of the regressor; adapted: T (r, n_dynamic) or empty.
  //
  // anchors (optional): k+1 models whose closed-loop states stand for the samples' (a shared
  // A_p: the uncertain lengths move only the active columns of A): the first is evaluated
  // in full, the others by ClosedLoopKernel::compute_difference with the slots `moved`
  // (one list per anchor, the first's empty); the samples' P, Ṗ are `mix` (K, k+1) of the
  // anchors', exactly, and the basis is `anchor_basis` (k+1, k+1) of the anchors' J_T.
  LiftedKernel(std::vector<std::shared_ptr<ClosedLoopKernel>> samples, Matrix basis_map,
               const std::vector<pinocchio::Model>& trees, Indices kept_q, Indices kept_v, Indices used,
               std::vector<Matrix> G, Matrix adapted, std::vector<std::shared_ptr<ClosedLoopKernel>> anchors = {},
               Matrix mix = Matrix(), Matrix anchor_basis = Matrix(), const std::vector<Indices>& moved = {},
               bool closed_form = true);

  // every sample's P, Ṗ, J_T, J̇_T at (q, v), then the basis [J_i] and its rates [J̇_i]
  Status evaluate(const VectorRef& q, const VectorRef& v);
  // Y1 (n_active, n_dynamic) for the reference (w, ẇ), at the state of the last evaluate
  const Matrix& regressor(const Vector& w, const Vector& w_dot);

  // the rigid-body passes of evaluate and regressor alone (Pinocchio's calls and the
  // one-pass Slotine–Li regressor), at the last state: the benchmarks' floor
  void pinocchio_calls();

  int n_samples() const { return static_cast<int>(samples_.size()); }
  int n_active() const { return na_; }
  int n_dynamic() const { return static_cast<int>(Y1_.cols()); }
  int task_dim() const { return task_; }
  const ClosedLoopKernel& sample(int s) const { return *samples_[static_cast<size_t>(s)]; }
  // sample s's P and Ṗ at the last evaluation (mixed from the anchors when there are)
  const Matrix& dependency(int s) const {
    return anchors_.empty() ? samples_[static_cast<size_t>(s)]->P : P_mix_[static_cast<size_t>(s)];
  }
  const Matrix& dependency_rate(int s) const {
    return anchors_.empty() ? samples_[static_cast<size_t>(s)]->Pdot : Pdot_mix_[static_cast<size_t>(s)];
  }
  int n_anchors() const { return static_cast<int>(anchors_.size()); }
  // the anchors (after the nominal one) whose differences take the closed form (their lengths
  // translate placements alone)
  int n_closed_form() const {
    if (moved_.size() < 2) return 0;
    return static_cast<int>(std::count_if(moved_.begin() + 1, moved_.end(), [](const SharedSlots& s) { return s.translations; }));
  }
  const Vector& q() const { return q_; }
  const Vector& v() const { return v_; }

  std::vector<Matrix> basis, basis_rate;  // (k+1) × (task_dim, n_active): J_i and J̇_i
  long evaluations = 0;  // how many evaluate calls: which state the buffers hold

 private:
  std::vector<std::shared_ptr<ClosedLoopKernel>> samples_, anchors_;
  Matrix basis_map_, mix_;
  std::vector<SharedSlots> moved_;  // per anchor: the slots its lengths move, their joints and rows
  std::vector<Matrix> P_mix_, Pdot_mix_;  // the samples' P, Ṗ with anchors
  std::vector<RegressorTree> trees_;
  Indices kept_q_, kept_v_, used_;
  std::vector<Eigen::SparseMatrix<double>> G_;  // column-major: most of G is zero
  Matrix adapted_;
  int na_, task_, nv_tree_;
  // buffers, sized at construction
  Vector q_, v_, q_tree_, v_tree_, w_r_, a_r_, w_r_tree_, a_r_tree_;
  Matrix P_tree_, PtY_, Yb_, Y1_;
};

}  // namespace parallel_adaptive
