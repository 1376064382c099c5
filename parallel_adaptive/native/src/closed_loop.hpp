// The closed-loop state of one configuration, and the assembly by Newton's method.
//
// The same computations as parallel_adaptive/kinematics/state.py and assembly.py,
// on the same plan (which frame Jacobians give which rows), made by the Python
// ClosedLoopModel and handed over at construction: A, Ȧ, P, Ṗ, J_T, J̇_T in one
// Pinocchio pass, the closure residual, and the passive coordinates re-solved.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <pinocchio/multibody.hpp>

namespace parallel_adaptive {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
// a read-only vector argument: a Vector or a NumPy array, not copied
using VectorRef = Eigen::Ref<const Vector>;
using Indices = std::vector<int>;

// A compiled loop closure (model.closed_loop.Closure).
struct Closure {
  int frame1, frame2;
  Indices translation_rows;  // world axes
  Indices rotation_rows;     // axes of the second frame
  int axis;                  // hinge axis of a revolute closure, or -1
};

// The rotation rows of a closure in A (model.closed_loop.ClosedLoopModel.rotation_slots).
struct RotationSlot {
  int row;
  Indices rows;
  int slot1, slot2;
};

// Everything constant about the mechanism that the per-step functions need.
struct Plan {
  std::vector<Closure> closures;
  Indices frames;            // frame ids, one slot each
  Matrix selection;          // (n_translation + task_dim, 6 n_frames)
  Indices closure_frames;    // the first slots, those of the closures
  Matrix closure_selection;  // (n_translation, 6 n_closure_frames)
  int n_translation;
  Indices translation_order;
  std::vector<RotationSlot> rotation_slots;
  Indices idx_q_active, idx_v_active, idx_v_passive, idx_v_actuated;
  int n_constraints;
  bool square, has_task;
  double singularity_tolerance;
};

// What compute_difference reads of a model whose lengths move only some frame slots
// (ClosedLoopKernel::shared_slots): those slots, the joints that support them, and the rows
// of the stacked selection X and of A that read them.
struct SharedSlots {
  std::vector<char> moved;  // per slot of the plan's frames
  Indices joints;           // the moved slots' supporting joints, parents first
  Indices rows;             // the rows of X (and Ẋ) that read a moved slot
  std::vector<char> row_moved, rotation_moved;  // per row of X, per rotation slot: reads a moved slot
  Indices copied;  // the slots not moved that a rotation slot reads with a moved one
  Indices constraint_rows;  // the rows of A that read a moved slot
  Indices task_rows;        // the task rows (of J_T) that read a moved slot
  // the active columns (0 … n_active − 1) where dA_a, dȦ_a, and so dP, dṖ, may be nonzero,
  // and those where dJ_T, dJ̇_T may be: all of them unless the closed form below tells
  Indices active, task_active;
  // When the model differs from the nominal's by translations of placements alone
  // (ClosedLoopKernel::compare_placements), the moved frames' Jacobians differ in closed
  // form: a frame f displaced by D_fk relative to the axis of column k has
  //   d(J_f)_k = [ω_k × D_fk; 0],   d(J̇_f)_k = [ω̇_k × D_fk + ω_k × Ḋ_fk; 0],
  // with D_fk the sum of the changes d_c = R_c δ_c (Ḋ = ω_c × d_c) that move f but not
  // column k's joint, R_c and ω_c the rotation and angular velocity of the body that carries
  // change c: no Pinocchio pass is needed, and the rotation rows do not change.
  bool translations = false;
  Indices carriers;                       // per change: the joint whose frame carries it (0: the world)
  std::vector<Eigen::Vector3d> changes;   // per change: δ_c, in that joint's frame
  std::vector<Indices> columns;           // per slot: the columns whose difference is needed
  std::vector<std::vector<Indices>> applies;  // per slot, per such column: the changes in D_fk
  mutable std::vector<Eigen::Vector3d> d, d_rate;  // per change: d_c and its rate, at the last evaluation
};

// Outcome of a state evaluation that may meet a singularity.
enum class Status { ok = 0, singular = 1, not_converged = 2, not_finite = 3 };

class ClosedLoopKernel {
 public:
  ClosedLoopKernel(const pinocchio::Model& model, Plan plan);

  // A, Ȧ, P, Ṗ and, with a task, J_T, J̇_T at (q, v) (state.compute_state).
  Status compute_state(const Vector& q, const Vector& v, bool check);
  // A, P and J_T at q (state.compute_positions).
  Status compute_positions(const Vector& q, bool check);
  // The closure errors at q (state.closure_residual after framesForwardKinematics).
  const Vector& closure_residual(const Vector& q);
  // RNEA τ(q, v, a) and the gravity torques g(q) of the tree, on the kernel's data
  const Vector& rnea(const Vector& q, const Vector& v, const Vector& a);
  const Vector& gravity(const Vector& q);
  // The differences dP, dṖ, dJ_T, dJ̇_T of this model's state from `nominal`'s (evaluated
  // unchecked at the same state), for a model whose lengths differ from the nominal's only
  // where they move the frames of the slots in `shared` (from shared_slots), and leave A_p
  // and Ȧ_p unchanged (a shared passive block). Only the moved slots' supporting joints are
  // passed through and only the rows that read them formed; with dA_a, dȦ_a those rows'
  // changes,
  //   dP_p = −A_p⁻¹ dA_a,   dṖ_p = −A_p⁻¹ (dȦ_a + Ȧ_p dP_p),
  //   dJ_T = X_T dP + dX_T (P + dP),   dJ̇_T = X_T dṖ + Ẋ_T dP + dX_T (Ṗ + dṖ) + dẊ_T (P + dP),
  // exactly, by the nominal's factors of A_p. Without such factors (a singular or
  // non-square A_p) the model is evaluated in full and the differences taken.
  void compute_difference(const Vector& q, const Vector& v, const ClosedLoopKernel& nominal,
                          const SharedSlots& shared);
  // the slots flagged in `moved` (one flag per slot), their joints and rows, and with
  // `nominal` the changes of placements when they are translations alone
  SharedSlots shared_slots(const std::vector<char>& moved, const ClosedLoopKernel* nominal = nullptr) const;
  // the Pinocchio calls of compute_state alone (for the benchmarks' floor)
  void pinocchio_calls(const Vector& q, const Vector& v);
  // those of compute_difference: the moved slots' joints and frame Jacobians
  void pinocchio_calls_moved(const Vector& q, const Vector& v, const SharedSlots& shared);
  // Newton on the passive coordinates (assembly.solve_passive, no singularity check).
  Status solve_passive(Vector& q, double max_step = 0.5);

  const pinocchio::Model& model() const { return model_; }
  const Plan& plan() const { return plan_; }
  // a frame's placement as the last evaluation left it (the plan's frames are placed)
  const pinocchio::SE3& frame_placement(int frame) const { return data_.oMf[static_cast<size_t>(frame)]; }

  // results of the last evaluation
  Matrix A, Adot, P, Pdot, J_T, J_T_dot;
  // results of the last compute_difference
  Matrix dP, dPdot, dJ_T, dJ_T_dot;
  // sigma_bound: 1/‖A_p⁻¹‖_F, a lower bound of σ_min(A_p), and orientation: the sign of
  // det(A_p), both set by the evaluations that check (the others leave them)
  double sigma_bound = 0.0, orientation = 0.0;
  int iterations = 0;
  double residual_norm = 0.0;

 private:
  void frame_jacobians(bool rate);
  // the time-variation pass of computeJointJacobiansTimeVariation on `joints` alone, and
  // the moved slots' frame Jacobians and rates
  void moved_jacobians(const Vector& q, const Vector& v, const SharedSlots& shared);
  // the changes of the moved slots' Jacobians and of the rows that read them, in closed form
  void translated_rows(const ClosedLoopKernel& nominal, const SharedSlots& shared);
  // the changes of placements that are translations alone, into `shared`
  void compare_placements(const ClosedLoopKernel& nominal, SharedSlots& shared) const;
  // A (and with v, Ȧ) from X and the stacked rotations; with `shared`, the rows that read a
  // moved slot alone
  void closure_rows(const Vector* v, const SharedSlots* shared = nullptr);
  Status passive_inverse(bool check);
  void pseudo_inverse();        // Ap_inv_ by SVD (a singular or non-square A_p); allocates
  bool solve_with_lu_ = false;  // P_p, Ṗ_p from lu_ (unchecked, square, regular) rather than Ap_inv_
  void constraint_rows_passive();
  // P_p (and with `rate` Ṗ_p) from A, Ȧ into P, Ṗ, by the factors `lu` of A_p or (null)
  // Ap_inv_; false if they are not finite
  bool dependency_rows(const Eigen::PartialPivLU<Matrix>* lu, bool rate);
  // dependency_rows after passive_inverse: by lu_ when it stands for the inverse, and by
  // the pseudo-inverse when its factors overflow
  void passive_rows(bool rate);
  // J_T = X_task P, J̇_T = Ẋ_task P + X_task Ṗ
  void task_rows();

  pinocchio::Model model_;
  pinocchio::Data data_;
  Plan plan_;
  // the plan's selections, sparse: each row reads one or two rows of the frame Jacobians
  Eigen::SparseMatrix<double, Eigen::RowMajor> selection_, closure_selection_;
  // every buffer is sized once, at construction: an evaluation allocates nothing on the
  // regular path (a singular A_p's SVD and a non-square one's pseudo-inverse do)
  Matrix stacked_, stacked_rate_;  // the frame Jacobians and their rates, slot by slot (6 n_frames, nv)
  Matrix X_, Xd_, Ap_, Ap_inv_, P_identity_, newton_jacobian_, identity_;  // identity_: (n_passive, n_passive)
  Matrix Ad_, Pp_, AdotP_, Pdot_p_;            // (m, n_active), (n_passive, n_active), ...
  Matrix dA_, dAdot_;                          // (m, n_active): compute_difference's changed rows
  Matrix dstack_, dstack_rate_, dX_, dXd_;     // the moved slots' and rows' changes
  Eigen::Matrix<double, 3, Eigen::Dynamic> dw_, rotation_rows_, rotation_rate_;  // (3, nv)
  Eigen::PartialPivLU<Matrix> lu_, newton_lu_;
  Vector residual_, step_, dv_, q_next_;
};

}  // namespace parallel_adaptive
