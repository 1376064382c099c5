#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/spatial.hpp>

namespace parallel_adaptive {

namespace pin = pinocchio;

// The matrices here are small: their products are taken coefficient by coefficient
// (lazyProduct), without the packing of a large matrix product.

namespace {

constexpr double kFkTolerance = 1e-12;  // assembly.FK_TOLERANCE
constexpr int kFkMaxIterations = 60;    // assembly.FK_MAX_ITERATIONS

// max |r_i|: 0 if empty, NaN if any entry is not finite (assembly.max_abs)
double max_abs(const Vector& r) {
  double largest = 0.0;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    if (!std::isfinite(r[i])) return std::numeric_limits<double>::quiet_NaN();
    largest = std::max(largest, std::abs(r[i]));
  }
  return largest;
}

// the placement of a frame from its joint's (what the frame Jacobian calls leave in data.oMf)
void place_frame(const pin::Model& model, pin::Data& data, int frame) {
  const pin::Frame& f = model.frames[static_cast<size_t>(frame)];
  data.oMf[static_cast<size_t>(frame)] = data.oMi[f.parentJoint] * f.placement;
}

// the six rows of slot s in a stack of frame Jacobians, and their three angular rows
Eigen::Block<Matrix> slot(Matrix& stack, size_t s) { return stack.middleRows(6 * static_cast<Eigen::Index>(s), 6); }
Eigen::Block<const Matrix> angular(const Matrix& stack, size_t s) {
  return stack.middleRows(6 * static_cast<Eigen::Index>(s) + 3, 3);
}

// out = scale · A⁻¹ rhs by the factors of `lu` (P A = L U), column by column: for the small
// systems here, substitution is several times cheaper than Eigen's blocked triangular solves
// (with `columns`, those columns alone)
void lu_solve(const Eigen::PartialPivLU<Matrix>& lu, const Matrix& rhs, Matrix& out, double scale,
              const Indices* columns = nullptr) {
  const Matrix& LU = lu.matrixLU();
  const auto& permutation = lu.permutationP().indices();
  const Eigen::Index n = LU.rows();
  const Eigen::Index n_columns = columns ? static_cast<Eigen::Index>(columns->size()) : rhs.cols();
  for (Eigen::Index k = 0; k < n_columns; ++k) {
    const Eigen::Index c = columns ? (*columns)[static_cast<size_t>(k)] : k;
    double* __restrict x = out.col(c).data();
    for (Eigen::Index i = 0; i < n; ++i) x[permutation[i]] = scale * rhs(i, c);
    for (Eigen::Index j = 0; j < n; ++j) {  // L, unit lower triangular, by columns
      const double xj = x[j];
      const double* __restrict column = LU.col(j).data();
      for (Eigen::Index i = j + 1; i < n; ++i) x[i] -= column[i] * xj;
    }
    for (Eigen::Index j = n - 1; j >= 0; --j) {  // U, by columns
      const double* __restrict column = LU.col(j).data();
      const double xj = x[j] / column[j];
      x[j] = xj;
      for (Eigen::Index i = 0; i < j; ++i) x[i] -= column[i] * xj;
    }
  }
}

}  // namespace

ClosedLoopKernel::ClosedLoopKernel(const pin::Model& model, Plan plan)
    : model_(model), data_(model), plan_(std::move(plan)) {
  const int nv = model_.nv;
  const int na = static_cast<int>(plan_.idx_v_active.size());
  const size_t n_frames = plan_.frames.size();
  stacked_ = Matrix::Zero(6 * static_cast<Eigen::Index>(n_frames), nv);
  stacked_rate_ = stacked_;
  A = Matrix::Zero(plan_.n_constraints, nv);
  Adot = A;
  P_identity_ = Matrix::Zero(nv, na);
  for (int j = 0; j < na; ++j) P_identity_(plan_.idx_v_active[static_cast<size_t>(j)], j) = 1.0;
  P = P_identity_;
  Pdot = Matrix::Zero(nv, na);
  residual_ = Vector::Zero(plan_.n_constraints);
  const Eigen::Index m = plan_.n_constraints, np = static_cast<Eigen::Index>(plan_.idx_v_passive.size());
  selection_ = plan_.selection.sparseView();
  closure_selection_ = plan_.closure_selection.sparseView();
  const Eigen::Index rows = plan_.selection.rows();
  X_ = Matrix::Zero(rows, nv);
  Xd_ = Matrix::Zero(rows, nv);
  Ap_ = Matrix::Zero(m, np);
  Ap_inv_ = Matrix::Zero(np, m);
  newton_jacobian_ = Matrix::Zero(m, np);
  Ad_ = Matrix::Zero(m, na);
  Pp_ = Matrix::Zero(np, na);
  AdotP_ = Matrix::Zero(m, na);
  Pdot_p_ = Matrix::Zero(np, na);
  dA_ = dAdot_ = Matrix::Zero(m, na);
  dP = dPdot = Matrix::Zero(nv, na);
  dstack_ = dstack_rate_ = stacked_;
  dX_ = dXd_ = X_;
  dw_.setZero(3, nv);
  rotation_rows_.setZero(3, nv);
  rotation_rate_.setZero(3, nv);
  if (plan_.square && np) {
    lu_ = Eigen::PartialPivLU<Matrix>(np);
    newton_lu_ = Eigen::PartialPivLU<Matrix>(np);
    identity_ = Matrix::Identity(np, np);
  }
  step_ = Vector::Zero(np);
  dv_ = Vector::Zero(nv);
  q_next_ = Vector::Zero(model_.nq);
  if (plan_.has_task) {
    J_T = Matrix::Zero(rows - plan_.n_translation, na);
    J_T_dot = dJ_T = dJ_T_dot = J_T;
  }
}

void ClosedLoopKernel::frame_jacobians(bool rate) {
  // each slot's Jacobian straight into its rows of the stack; the calls write the columns of
  // the frame's support only, and the others stay the zeros they were made with
  const size_t n = plan_.frames.size();
  for (size_t s = 0; s < n; ++s) {
    const int frame = plan_.frames[s];
    const auto id = static_cast<pin::FrameIndex>(frame);
    pin::getFrameJacobian(model_, data_, id, pin::LOCAL_WORLD_ALIGNED, slot(stacked_, s));
    place_frame(model_, data_, frame);
    if (rate) pin::getFrameJacobianTimeVariation(model_, data_, id, pin::LOCAL_WORLD_ALIGNED, slot(stacked_rate_, s));
  }
  X_.noalias() = selection_ * stacked_;
  if (rate) Xd_.noalias() = selection_ * stacked_rate_;
}

void ClosedLoopKernel::closure_rows(const Vector* v, const SharedSlots* shared) {
  const bool rate = v != nullptr;
  for (int i = 0; i < plan_.n_translation; ++i) {
    if (shared && !shared->row_moved[static_cast<size_t>(i)]) continue;
    A.row(plan_.translation_order[static_cast<size_t>(i)]) = X_.row(i);
    if (rate) Adot.row(plan_.translation_order[static_cast<size_t>(i)]) = Xd_.row(i);
  }
  for (size_t r = 0; r < plan_.rotation_slots.size(); ++r) {
    const RotationSlot& slot = plan_.rotation_slots[r];
    if (shared && !shared->rotation_moved[r]) continue;
    const auto& R2 = data_.oMf[static_cast<size_t>(plan_.frames[static_cast<size_t>(slot.slot2)])].rotation();
    const size_t s1 = static_cast<size_t>(slot.slot1), s2 = static_cast<size_t>(slot.slot2);
    dw_ = angular(stacked_, s1) - angular(stacked_, s2);
    rotation_rows_.noalias() = R2.transpose() * dw_;
    if (rate) {
      const Eigen::Vector3d w2 = angular(stacked_, s2) * (*v);
      const Eigen::Matrix3d w2_skew = pin::skew(w2);
      // R₂ᵀ(ω̇₁ − ω̇₂ − [ω₂]× (ω₁ − ω₂)), in the buffers once their rows are used
      rotation_rate_.noalias() = w2_skew * dw_;
      dw_ = angular(stacked_rate_, s1) - angular(stacked_rate_, s2) - rotation_rate_;
      rotation_rate_.noalias() = R2.transpose() * dw_;
    }
    for (size_t k = 0; k < slot.rows.size(); ++k) {
      A.row(slot.row + static_cast<int>(k)) = rotation_rows_.row(slot.rows[k]);
      if (rate) Adot.row(slot.row + static_cast<int>(k)) = rotation_rate_.row(slot.rows[k]);
    }
  }
}

void ClosedLoopKernel::pseudo_inverse() {
  Eigen::JacobiSVD<Matrix> svd(Ap_, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Vector& s = svd.singularValues();
  const double cutoff = 1e-15 * (s.size() ? s.maxCoeff() : 0.0);
  Vector inverse = Vector::Zero(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i) inverse[i] = s[i] > cutoff ? 1.0 / s[i] : 0.0;
  Ap_inv_ = svd.matrixV() * inverse.asDiagonal() * svd.matrixU().transpose();
  solve_with_lu_ = false;
}

Status ClosedLoopKernel::passive_inverse(bool check) {
  // unchecked: P_p, Ṗ_p from the LU factors (or a pseudo-inverse), σ bound and orientation
  // left as the last checked evaluation set them; checked: A_p⁻¹, its bound and det's sign
  const Eigen::Index np = static_cast<Eigen::Index>(plan_.idx_v_passive.size());
  for (Eigen::Index j = 0; j < np; ++j) Ap_.col(j) = A.col(plan_.idx_v_passive[static_cast<size_t>(j)]);
  auto sigma_min = [&]() {
    if (Ap_.rows() < Ap_.cols()) return 0.0;
    Eigen::JacobiSVD<Matrix> svd(Ap_);
    return svd.singularValues().size() ? svd.singularValues().minCoeff() : 0.0;
  };
  bool inverted = false;
  solve_with_lu_ = false;
  if (plan_.square) {
    lu_.compute(Ap_);
    const double det = lu_.determinant();
    const bool regular = det != 0.0 && std::isfinite(det);
    if (!check) {
      if (regular) {
        solve_with_lu_ = true;
      } else {
        pseudo_inverse();
      }
      return Status::ok;
    }
    orientation = det > 0.0 ? 1.0 : (det < 0.0 ? -1.0 : 0.0);
    lu_solve(lu_, identity_, Ap_inv_, 1.0);  // the inverse into its buffer: no allocation
    inverted = regular && Ap_inv_.allFinite();
    const double norm = inverted ? Ap_inv_.norm() : 0.0;
    sigma_bound = norm > 0.0 && std::isfinite(norm) ? 1.0 / norm : 0.0;
    if (sigma_bound >= plan_.singularity_tolerance) return Status::ok;
  } else if (!check) {
    pseudo_inverse();
    return Status::ok;
  }
  sigma_bound = sigma_min();
  if (sigma_bound < plan_.singularity_tolerance) return Status::singular;
  if (!inverted) pseudo_inverse();
  return Status::ok;
}

bool ClosedLoopKernel::dependency_rows(const Eigen::PartialPivLU<Matrix>* lu, bool rate) {
  // P_p = −A_p⁻¹ A_d and Ṗ_p = −A_p⁻¹ Ȧ P, by the factors `lu` or (null) by Ap_inv_
  auto solve = [&](const Matrix& rhs, Matrix& out) {
    if (lu) {
      lu_solve(*lu, rhs, out, -1.0);
    } else {
      out.noalias() = -Ap_inv_.lazyProduct(rhs);
    }
  };
  for (size_t j = 0; j < plan_.idx_v_active.size(); ++j) Ad_.col(static_cast<Eigen::Index>(j)) = A.col(plan_.idx_v_active[j]);
  solve(Ad_, Pp_);
  for (size_t i = 0; i < plan_.idx_v_passive.size(); ++i) P.row(plan_.idx_v_passive[i]) = Pp_.row(static_cast<Eigen::Index>(i));
  if (!rate) return Pp_.allFinite();
  AdotP_.noalias() = Adot.lazyProduct(P);
  solve(AdotP_, Pdot_p_);
  for (size_t i = 0; i < plan_.idx_v_passive.size(); ++i) Pdot.row(plan_.idx_v_passive[i]) = Pdot_p_.row(static_cast<Eigen::Index>(i));
  return Pp_.allFinite() && Pdot_p_.allFinite();
}

void ClosedLoopKernel::passive_rows(bool rate) {
  if (dependency_rows(solve_with_lu_ ? &lu_ : nullptr, rate) || !solve_with_lu_) return;
  pseudo_inverse();  // factors that overflow
  dependency_rows(nullptr, rate);
}

void ClosedLoopKernel::task_rows() {
  const Eigen::Index task = X_.rows() - plan_.n_translation;
  J_T.noalias() = X_.bottomRows(task).lazyProduct(P);
  J_T_dot.noalias() = Xd_.bottomRows(task).lazyProduct(P);
  J_T_dot.noalias() += X_.bottomRows(task).lazyProduct(Pdot);
}

SharedSlots ClosedLoopKernel::shared_slots(const std::vector<char>& moved, const ClosedLoopKernel* nominal) const {
  if (moved.size() != plan_.frames.size()) throw std::invalid_argument("one moved flag per frame slot");
  SharedSlots shared{moved, {}, {}, std::vector<char>(static_cast<size_t>(selection_.rows()), 0),
                     std::vector<char>(plan_.rotation_slots.size(), 0), {}, {}, {}};
  std::vector<char> support(static_cast<size_t>(model_.njoints), 0);
  for (size_t s = 0; s < moved.size(); ++s) {
    if (!moved[s]) continue;
    const pin::JointIndex joint = model_.frames[static_cast<size_t>(plan_.frames[s])].parentJoint;
    for (const pin::JointIndex j : model_.supports[joint]) support[j] = 1;
  }
  for (int j = 1; j < model_.njoints; ++j)  // a parent's index is below its children's
    if (support[static_cast<size_t>(j)]) shared.joints.push_back(j);
  for (Eigen::Index r = 0; r < selection_.outerSize(); ++r) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(selection_, r); it; ++it) {
      if (moved[static_cast<size_t>(it.col() / 6)]) {
        shared.rows.push_back(static_cast<int>(r));
        shared.row_moved[static_cast<size_t>(r)] = 1;
        break;
      }
    }
  }
  for (size_t r = 0; r < plan_.rotation_slots.size(); ++r) {
    const RotationSlot& slot = plan_.rotation_slots[r];
    if (!moved[static_cast<size_t>(slot.slot1)] && !moved[static_cast<size_t>(slot.slot2)]) continue;
    shared.rotation_moved[r] = 1;
    for (const int s : {slot.slot1, slot.slot2}) {
      if (!moved[static_cast<size_t>(s)] && std::find(shared.copied.begin(), shared.copied.end(), s) == shared.copied.end())
        shared.copied.push_back(s);
    }
    for (size_t k = 0; k < slot.rows.size(); ++k) shared.constraint_rows.push_back(slot.row + static_cast<int>(k));
  }
  for (const int r : shared.rows) {
    if (r < plan_.n_translation) shared.constraint_rows.push_back(plan_.translation_order[static_cast<size_t>(r)]);
    else shared.task_rows.push_back(r - plan_.n_translation);
  }
  const int na = static_cast<int>(plan_.idx_v_active.size());
  for (int j = 0; j < na; ++j) shared.active.push_back(j);
  shared.task_active = shared.active;
  if (nominal) compare_placements(*nominal, shared);
  return shared;
}

void ClosedLoopKernel::compare_placements(const ClosedLoopKernel& nominal, SharedSlots& shared) const {
  // the changes: joint placements and the plan's frame placements whose translation alone differs
  const pin::Model& other = nominal.model_;
  if (other.njoints != model_.njoints || other.nframes != model_.nframes || other.nv != model_.nv) return;
  std::vector<int> joint_change(static_cast<size_t>(model_.njoints), -1);
  for (int j = 1; j < model_.njoints; ++j) {
    const pin::SE3 &mine = model_.jointPlacements[static_cast<size_t>(j)], &theirs = other.jointPlacements[static_cast<size_t>(j)];
    if (other.parents[static_cast<size_t>(j)] != model_.parents[static_cast<size_t>(j)] ||
        other.joints[static_cast<size_t>(j)].shortname() != model_.joints[static_cast<size_t>(j)].shortname() ||
        mine.rotation() != theirs.rotation())
      return;
    if (mine.translation() == theirs.translation()) continue;
    joint_change[static_cast<size_t>(j)] = static_cast<int>(shared.changes.size());
    shared.carriers.push_back(static_cast<int>(model_.parents[static_cast<size_t>(j)]));
    shared.changes.push_back(mine.translation() - theirs.translation());
  }
  std::vector<int> column_joint(static_cast<size_t>(model_.nv), 0);
  for (int j = 1; j < model_.njoints; ++j)
    for (int k = 0; k < model_.joints[static_cast<size_t>(j)].nv(); ++k)
      column_joint[static_cast<size_t>(model_.joints[static_cast<size_t>(j)].idx_v() + k)] = j;
  const size_t n = plan_.frames.size();
  shared.columns.assign(n, Indices());
  shared.applies.assign(n, std::vector<Indices>());
  std::vector<char> feeds_task(n, 0);
  for (Eigen::Index r = plan_.n_translation; r < selection_.outerSize(); ++r)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(selection_, r); it; ++it)
      feeds_task[static_cast<size_t>(it.col() / 6)] = 1;
  for (size_t s = 0; s < n; ++s) {
    const pin::Frame &mine = model_.frames[static_cast<size_t>(plan_.frames[s])], &theirs = other.frames[static_cast<size_t>(plan_.frames[s])];
    if (mine.parentJoint != theirs.parentJoint || mine.placement.rotation() != theirs.placement.rotation()) return;
    const bool frame_moved = mine.placement.translation() != theirs.placement.translation();
    if (!shared.moved[s]) {
      if (frame_moved) return;  // a frame not flagged that moves: not these slots' model
      continue;
    }
    // the changes that move f: its own placement's and its supporting joints'
    Indices chain;
    if (frame_moved) {
      chain.push_back(static_cast<int>(shared.changes.size()));
      shared.carriers.push_back(static_cast<int>(mine.parentJoint));
      shared.changes.push_back(mine.placement.translation() - theirs.placement.translation());
    }
    const auto& supports = model_.supports[mine.parentJoint];
    for (const pin::JointIndex j : supports)
      if (joint_change[j] >= 0) chain.push_back(joint_change[j]);
    for (const pin::JointIndex j : supports) {
      if (j == 0) continue;
      for (int k = 0; k < model_.joints[j].nv(); ++k) {
        const int column = model_.joints[j].idx_v() + k;
        const bool active = std::find(plan_.idx_v_active.begin(), plan_.idx_v_active.end(), column) != plan_.idx_v_active.end();
        if (!feeds_task[s] && !active) continue;  // the closure rows need the active columns alone
        // the changes that move f but not column k's joint
        const auto& column_supports = model_.supports[static_cast<size_t>(column_joint[static_cast<size_t>(column)])];
        Indices applies;
        for (const int c : chain) {
          const bool moves_column = std::any_of(column_supports.begin(), column_supports.end(), [&](pin::JointIndex i) {
            return joint_change[i] == c;
          });
          if (!moves_column) applies.push_back(c);
        }
        shared.columns[s].push_back(column);
        shared.applies[s].push_back(std::move(applies));
      }
    }
  }
  shared.d.assign(shared.changes.size(), Eigen::Vector3d::Zero());
  shared.d_rate = shared.d;
  shared.translations = true;
  // the rotation rows do not change: dA_a's columns are the active ones that a moved slot's
  // translation rows change, those of joints that carry it and not the changes that move it
  shared.active.clear();
  for (size_t j = 0; j < plan_.idx_v_active.size(); ++j) {
    const int column = plan_.idx_v_active[j];
    bool changes = false;
    for (size_t s = 0; s < n && !changes; ++s)
      for (size_t i = 0; i < shared.columns[s].size() && !changes; ++i)
        changes = shared.columns[s][i] == column && !shared.applies[s][i].empty();
    if (changes) shared.active.push_back(static_cast<int>(j));
  }
  if (shared.task_rows.empty()) shared.task_active = shared.active;  // dJ_T = X_T dP alone
}

void ClosedLoopKernel::moved_jacobians(const Vector& q, const Vector& v, const SharedSlots& shared) {
  // computeJointJacobiansTimeVariation's step on the supporting joints only: the moved
  // slots' Jacobians read nothing else
  using Pass = pin::impl::JointJacobiansTimeVariationForwardStep<double, 0, pin::JointCollectionDefaultTpl, Vector, Vector>;
  const Pass::ArgsType args(model_, data_, q, v);
  for (const int j : shared.joints) Pass::run(model_.joints[static_cast<size_t>(j)], data_.joints[static_cast<size_t>(j)], args);
  for (size_t s = 0; s < plan_.frames.size(); ++s) {
    if (!shared.moved[s]) continue;
    const int frame = plan_.frames[s];
    const auto id = static_cast<pin::FrameIndex>(frame);
    pin::getFrameJacobian(model_, data_, id, pin::LOCAL_WORLD_ALIGNED, slot(stacked_, s));
    place_frame(model_, data_, frame);
    pin::getFrameJacobianTimeVariation(model_, data_, id, pin::LOCAL_WORLD_ALIGNED, slot(stacked_rate_, s));
  }
}

void ClosedLoopKernel::translated_rows(const ClosedLoopKernel& nominal, const SharedSlots& shared) {
  const pin::Data& data = nominal.data_;  // the nominal's joint pass: rotations and angular velocities
  for (size_t c = 0; c < shared.changes.size(); ++c) {
    const size_t carrier = static_cast<size_t>(shared.carriers[c]);
    if (carrier == 0) {
      shared.d[c] = shared.changes[c];
      shared.d_rate[c].setZero();
    } else {
      shared.d[c].noalias() = data.oMi[carrier].rotation() * shared.changes[c];
      shared.d_rate[c] = data.ov[carrier].angular().cross(shared.d[c]);
    }
  }
  for (size_t s = 0; s < plan_.frames.size(); ++s) {
    const Indices& columns = shared.columns[s];
    const Eigen::Index row = 6 * static_cast<Eigen::Index>(s);
    for (size_t i = 0; i < columns.size(); ++i) {
      Eigen::Vector3d D = Eigen::Vector3d::Zero(), D_rate = Eigen::Vector3d::Zero();
      for (const int c : shared.applies[s][i]) {
        D += shared.d[static_cast<size_t>(c)];
        D_rate += shared.d_rate[static_cast<size_t>(c)];
      }
      const Eigen::Index k = columns[i];
      const Eigen::Vector3d w = nominal.stacked_.block<3, 1>(row + 3, k), w_rate = nominal.stacked_rate_.block<3, 1>(row + 3, k);
      dstack_.block<3, 1>(row, k) = w.cross(D);
      dstack_rate_.block<3, 1>(row, k) = w_rate.cross(D) + w.cross(D_rate);
    }
  }
  for (const int r : shared.rows) {
    dX_.row(r).setZero();
    dXd_.row(r).setZero();
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(selection_, r); it; ++it) {
      if (!shared.moved[static_cast<size_t>(it.col() / 6)]) continue;  // unchanged
      dX_.row(r) += it.value() * dstack_.row(it.col());
      dXd_.row(r) += it.value() * dstack_rate_.row(it.col());
    }
  }
}

void ClosedLoopKernel::compute_difference(const Vector& q, const Vector& v, const ClosedLoopKernel& nominal,
                                          const SharedSlots& shared) {
  const Eigen::Index task = plan_.has_task ? J_T.rows() : 0;
  if (!nominal.solve_with_lu_ || shared.moved.size() != plan_.frames.size()) {
    compute_state(q, v, false);  // no factors to share: in full
    dP = P - nominal.P;
    dPdot = Pdot - nominal.Pdot;
    if (task) {
      dJ_T = J_T - nominal.J_T;
      dJ_T_dot = J_T_dot - nominal.J_T_dot;
    }
    return;
  }
  const Eigen::Index na = static_cast<Eigen::Index>(plan_.idx_v_active.size());
  dA_.setZero();
  dAdot_.setZero();
  if (shared.translations) {
    // the rows' changes in closed form; the rotation rows do not change
    translated_rows(nominal, shared);
    for (const int r : shared.rows) {
      if (r >= plan_.n_translation) continue;
      const int row = plan_.translation_order[static_cast<size_t>(r)];
      for (const int j : shared.active) {
        const int column = plan_.idx_v_active[static_cast<size_t>(j)];
        dA_(row, j) = dX_(r, column);
        dAdot_(row, j) = dXd_(r, column);
      }
    }
  } else {
    // this model's rows of X, Ẋ that read a moved slot, by its own joint pass (the others are the nominal's)
    moved_jacobians(q, v, shared);
    for (const int r : shared.rows) {
      X_.row(r).setZero();
      Xd_.row(r).setZero();
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(selection_, r); it; ++it) {
        const bool own = shared.moved[static_cast<size_t>(it.col() / 6)];
        X_.row(r) += it.value() * (own ? stacked_ : nominal.stacked_).row(it.col());
        Xd_.row(r) += it.value() * (own ? stacked_rate_ : nominal.stacked_rate_).row(it.col());
      }
      dX_.row(r) = X_.row(r) - nominal.X_.row(r);
      dXd_.row(r) = Xd_.row(r) - nominal.Xd_.row(r);
    }
    if (plan_.n_constraints) {
      for (const int s : shared.copied) {  // what the rotation rows read of the slots not moved
        const size_t k = static_cast<size_t>(s);
        slot(stacked_, k) = nominal.stacked_.middleRows(6 * static_cast<Eigen::Index>(s), 6);
        slot(stacked_rate_, k) = nominal.stacked_rate_.middleRows(6 * static_cast<Eigen::Index>(s), 6);
        const size_t frame = static_cast<size_t>(plan_.frames[k]);
        data_.oMf[frame] = nominal.data_.oMf[frame];
      }
      closure_rows(&v, &shared);  // the rows of A, Ȧ that read a moved slot
      for (const int r : shared.constraint_rows) {
        for (Eigen::Index j = 0; j < na; ++j) {
          const int column = plan_.idx_v_active[static_cast<size_t>(j)];
          dA_(r, j) = A(r, column) - nominal.A(r, column);
          dAdot_(r, j) = Adot(r, column) - nominal.Adot(r, column);
        }
      }
    }
  }
  // column by column on the columns dA_a, dȦ_a may change: dP, dṖ are zero in the others
  dP.setZero();
  dPdot.setZero();
  if (plan_.n_constraints) {
    const Indices& columns = shared.active;
    lu_solve(nominal.lu_, dA_, Pp_, -1.0, &columns);  // dP_p = −A_p⁻¹ dA_a
    for (const int j : columns)
      for (size_t i = 0; i < plan_.idx_v_passive.size(); ++i) dP(plan_.idx_v_passive[i], j) = Pp_(static_cast<Eigen::Index>(i), j);
    for (const int j : columns) {  // Ȧ_p dP_p: dP's active rows are zero
      AdotP_.col(j).noalias() = nominal.Adot.lazyProduct(dP.col(j));
      AdotP_.col(j) += dAdot_.col(j);
    }
    lu_solve(nominal.lu_, AdotP_, Pdot_p_, -1.0, &columns);
    for (const int j : columns)
      for (size_t i = 0; i < plan_.idx_v_passive.size(); ++i)
        dPdot(plan_.idx_v_passive[i], j) = Pdot_p_(static_cast<Eigen::Index>(i), j);
  }
  P = nominal.P + dP;
  Pdot = nominal.Pdot + dPdot;
  if (!task) return;
  const auto X_task = nominal.X_.bottomRows(task), Xd_task = nominal.Xd_.bottomRows(task);
  dJ_T.setZero();
  dJ_T_dot.setZero();
  for (const int j : shared.active) {
    dJ_T.col(j).noalias() = X_task.lazyProduct(dP.col(j));
    dJ_T_dot.col(j).noalias() = X_task.lazyProduct(dPdot.col(j));
    dJ_T_dot.col(j).noalias() += Xd_task.lazyProduct(dP.col(j));
  }
  for (const int r : shared.task_rows) {  // dX_T (P + dP) and dX_T (Ṗ + dṖ) + dẊ_T (P + dP)
    const Eigen::Index row = plan_.n_translation + r;
    dJ_T.row(r).noalias() += dX_.row(row).lazyProduct(P);
    dJ_T_dot.row(r).noalias() += dX_.row(row).lazyProduct(Pdot);
    dJ_T_dot.row(r).noalias() += dXd_.row(row).lazyProduct(P);
  }
}

void ClosedLoopKernel::pinocchio_calls_moved(const Vector& q, const Vector& v, const SharedSlots& shared) {
  moved_jacobians(q, v, shared);
}

Status ClosedLoopKernel::compute_state(const Vector& q, const Vector& v, bool check) {
  pin::computeJointJacobiansTimeVariation(model_, data_, q, v);
  frame_jacobians(true);
  P = P_identity_;
  Pdot.setZero();
  if (plan_.n_constraints) {
    closure_rows(&v);
    const Status status = passive_inverse(check);
    if (status != Status::ok) return status;
    passive_rows(true);
  }
  if (plan_.has_task) task_rows();
  return Status::ok;
}

const Vector& ClosedLoopKernel::rnea(const Vector& q, const Vector& v, const Vector& a) {
  return pin::rnea(model_, data_, q, v, a);
}

const Vector& ClosedLoopKernel::gravity(const Vector& q) { return pin::computeGeneralizedGravity(model_, data_, q); }

void ClosedLoopKernel::pinocchio_calls(const Vector& q, const Vector& v) {
  pin::computeJointJacobiansTimeVariation(model_, data_, q, v);
  for (size_t s = 0; s < plan_.frames.size(); ++s) {
    const auto frame = static_cast<pin::FrameIndex>(plan_.frames[s]);
    pin::getFrameJacobian(model_, data_, frame, pin::LOCAL_WORLD_ALIGNED, slot(stacked_, s));
    pin::getFrameJacobianTimeVariation(model_, data_, frame, pin::LOCAL_WORLD_ALIGNED, slot(stacked_rate_, s));
  }
}

Status ClosedLoopKernel::compute_positions(const Vector& q, bool check) {
  pin::computeJointJacobians(model_, data_, q);
  frame_jacobians(false);
  P = P_identity_;
  if (plan_.n_constraints) {
    closure_rows(nullptr);
    const Status status = passive_inverse(check);
    if (status != Status::ok) return status;
    passive_rows(false);
  }
  if (plan_.has_task) J_T.noalias() = X_.bottomRows(X_.rows() - plan_.n_translation).lazyProduct(P);
  return Status::ok;
}

const Vector& ClosedLoopKernel::closure_residual(const Vector& q) {
  pin::framesForwardKinematics(model_, data_, q);
  Eigen::Index row = 0;
  for (const Closure& c : plan_.closures) {
    const pin::SE3& M1 = data_.oMf[static_cast<size_t>(c.frame1)];
    const pin::SE3& M2 = data_.oMf[static_cast<size_t>(c.frame2)];
    const Eigen::Vector3d t = M1.translation() - M2.translation();
    for (int r : c.translation_rows) residual_[row++] = t[r];
    if (c.rotation_rows.empty()) continue;
    const Eigen::Matrix3d R = M2.rotation().transpose() * M1.rotation();
    Eigen::Vector3d error;
    if (c.axis < 0) {
      error = pin::log3(R);
    } else {
      Eigen::Vector3d a = Eigen::Vector3d::Zero();
      a[c.axis] = 1.0;
      error = a.cross(R * a);
    }
    for (int r : c.rotation_rows) residual_[row++] = error[r];
  }
  return residual_;
}

void ClosedLoopKernel::constraint_rows_passive() {
  // A from the closure frames' Jacobians (state.constraint_rows), passive columns
  const size_t n = plan_.closure_frames.size();
  for (size_t s = 0; s < n; ++s) {  // the closure frames are the first slots
    pin::getFrameJacobian(model_, data_, static_cast<pin::FrameIndex>(plan_.closure_frames[s]),
                          pin::LOCAL_WORLD_ALIGNED, slot(stacked_, s));
    place_frame(model_, data_, plan_.closure_frames[s]);
  }
  X_.topRows(plan_.n_translation).noalias() = closure_selection_ * stacked_.topRows(6 * static_cast<Eigen::Index>(n));
  closure_rows(nullptr);
  const Eigen::Index np = static_cast<Eigen::Index>(plan_.idx_v_passive.size());
  for (Eigen::Index j = 0; j < np; ++j) newton_jacobian_.col(j) = A.col(plan_.idx_v_passive[static_cast<size_t>(j)]);
}

Status ClosedLoopKernel::solve_passive(Vector& q, double max_step) {
  iterations = 0;
  residual_norm = 0.0;
  if (!plan_.n_constraints) return Status::ok;
  double value = std::numeric_limits<double>::infinity();
  dv_ = Vector::Zero(model_.nv);
  for (int iteration = 1; iteration <= kFkMaxIterations; ++iteration) {
    iterations = iteration;
    const Vector& r = closure_residual(q);
    value = max_abs(r);
    residual_norm = value;
    if (value <= kFkTolerance) return Status::ok;
    if (!std::isfinite(value)) return Status::not_finite;
    pin::computeJointJacobians(model_, data_, q);
    constraint_rows_passive();
    const Matrix& J = newton_jacobian_;
    bool solved = false;
    if (J.rows() == J.cols()) {
      newton_lu_.compute(J);
      const double det = newton_lu_.determinant();
      if (det != 0.0 && std::isfinite(det)) {
        step_.noalias() = -newton_lu_.solve(r);
        solved = step_.allFinite();
      }
    }
    if (!solved) step_ = J.completeOrthogonalDecomposition().solve(-r);
    const double largest = max_abs(step_);
    if (largest > max_step) step_ *= max_step / largest;
    dv_.setZero();
    for (size_t j = 0; j < plan_.idx_v_passive.size(); ++j) dv_[plan_.idx_v_passive[j]] = step_[static_cast<Eigen::Index>(j)];
    pin::integrate(model_, q, dv_, q_next_);
    q = q_next_;
  }
  return std::isfinite(value) ? Status::not_converged : Status::not_finite;
}

}  // namespace parallel_adaptive
