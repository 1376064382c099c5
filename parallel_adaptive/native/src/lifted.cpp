#include "lifted.hpp"

#include <stdexcept>
#include <type_traits>

#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/multibody/visitor.hpp>

namespace parallel_adaptive {

namespace pin = pinocchio;

namespace {

using Motions = std::vector<pin::Motion>;

// Forward pass: data.v = V (of v), tree.W (of w_r), tree.U (of P's columns), data.a_gf = A,
// the difference of the two calls' body accelerations (gravity once, at the root)
struct SlotineLiForward : pin::fusion::JointUnaryVisitorBase<SlotineLiForward> {
  typedef boost::fusion::vector<RegressorTree&, const Vector&, const Vector&, const Vector&, const Vector&,
                                const Matrix&>
      ArgsType;

  template <typename JointModel>
  static void algo(const pin::JointModelBase<JointModel>& jmodel,
                   pin::JointDataBase<typename JointModel::JointDataDerived>& jdata, RegressorTree& tree,
                   const Vector& q, const Vector& v, const Vector& w, const Vector& a, const Matrix& P) {
    const pin::Model& model = tree.model;
    pin::Data& data = tree.data;
    const pin::JointIndex i = jmodel.id();
    const pin::JointIndex parent = model.parents[i];
    jmodel.calc(jdata.derived(), q, v);
    data.liMi[i] = model.jointPlacements[i] * jdata.M();
    const pin::Motion vJ(jdata.v());
    const pin::Motion wJ(jdata.S() * jmodel.jointVelocitySelector(w));
    auto& U = tree.U[i];
    U.noalias() = jdata.S().matrix() * P.middleRows(jmodel.idx_v(), jmodel.nv());
    data.v[i] = vJ;
    tree.W[i] = wJ;
    if (parent > 0) {
      data.v[i] += data.liMi[i].actInv(data.v[parent]);
      tree.W[i] += data.liMi[i].actInv(tree.W[parent]);
      pin::motionSet::se3ActionInverse<pin::ADDTO>(data.liMi[i], tree.U[parent], U);
    }
    pin::Motion& A = data.a_gf[i];
    A = jdata.S() * jmodel.jointVelocitySelector(a);
    A += 0.5 * ((data.v[i] ^ wJ) + (tree.W[i] ^ vJ));  // ½(V × S w + W × S v): v_i × S u₁ − v_i × S u₂
    A += data.liMi[i].actInv(data.a_gf[parent]);
    using Bias = typename JointModel::JointDataDerived::Bias_t;
    if constexpr (!std::is_same<Bias, pin::MotionZeroTpl<double, 0>>::value) {  // c(u₁) − c(u₂)
      jmodel.calc(jdata.derived(), q, tree.half_sum);
      const pin::Motion c1(jdata.c());
      jmodel.calc(jdata.derived(), q, tree.half_difference);
      A += c1;
      A -= pin::Motion(jdata.c());
    }
  }
};

// D = B((V + W)/2, A) − B((V − W)/2, 0), B being Pinocchio's bodyRegressor: its terms
// quadratic in the velocity polarize, each product of two entries x_i x_j becoming
// ½(V_i W_j + W_i V_j), and its terms linear in the acceleration keep A
void polarized_body_regressor(const pin::Motion& V, const pin::Motion& W, const pin::Motion& A,
                              Eigen::Matrix<double, 6, 10>& D) {
  const Eigen::Vector3d a = V.angular(), b = W.angular();
  const auto p = [&](int i, int j) { return 0.5 * (a[i] * b[j] + b[i] * a[j]); };
  D.setZero();
  // mass: the linear acceleration A_v + ½(ω_V × v_W + ω_W × v_V)
  const Eigen::Vector3d acc = A.linear() + 0.5 * (a.cross(W.linear()) + b.cross(V.linear()));
  D.block<3, 1>(0, 0) = acc;
  // first moments: [ω]×² polarized, ½(a bᵀ + b aᵀ) − (a·b) I, plus [A_ω]×; and −[acc]×
  Eigen::Matrix3d S = 0.5 * (a * b.transpose() + b * a.transpose());
  S.diagonal().array() -= a.dot(b);
  D.block<3, 3>(0, 1) = S + pin::skew(A.angular());
  D.block<3, 3>(3, 1) = pin::skew(-acc);
  // rotational inertia: ω × (I ω) polarized, plus I A_ω (Pinocchio's crossBigL and addBigL)
  auto L = D.block<3, 6>(3, 4);
  L << 0.0, -p(2, 0), -p(2, 1), p(1, 0), p(1, 1) - p(2, 2), p(2, 1),
       p(2, 0), p(2, 1), 0.0, p(2, 2) - p(0, 0), -p(1, 0), -p(2, 0),
       -p(1, 0), p(0, 0) - p(1, 1), p(1, 0), -p(2, 1), p(2, 0), 0.0;
  const Eigen::Vector3d w = A.angular();
  L(0, 0) += w[0];
  L(0, 1) += w[1];
  L(0, 3) += w[2];
  L(1, 1) += w[0];
  L(1, 2) += w[1];
  L(1, 4) += w[2];
  L(2, 3) += w[0];
  L(2, 4) += w[1];
  L(2, 5) += w[2];
}

// out = Σ_j weights(row, j) · kernels[j]'s `member` (P, Ṗ, J_T or J̇_T)
void combine(Matrix& out, const Matrix& weights, Eigen::Index row,
             const std::vector<std::shared_ptr<ClosedLoopKernel>>& kernels, Matrix ClosedLoopKernel::*member) {
  out.setZero();
  for (size_t j = 0; j < kernels.size(); ++j) out += weights(row, static_cast<Eigen::Index>(j)) * ((*kernels[j]).*member);
}

// the same of anchors given by the first one's `member` and the others' differences from it:
// Σ_j w_j X_j = (Σ_j w_j) X_0 + Σ_{j>0} w_j (X_j − X_0), on the columns where X_j − X_0 may
// be nonzero (`columns` of the anchor's shared slots)
void combine_differences(Matrix& out, const Matrix& weights, Eigen::Index row,
                         const std::vector<std::shared_ptr<ClosedLoopKernel>>& anchors, Matrix ClosedLoopKernel::*member,
                         Matrix ClosedLoopKernel::*difference, const std::vector<SharedSlots>& shared,
                         Indices SharedSlots::*columns) {
  out = weights.row(row).sum() * ((*anchors.front()).*member);
  for (size_t j = 1; j < anchors.size(); ++j) {
    const double w = weights(row, static_cast<Eigen::Index>(j));
    const Matrix& d = (*anchors[j]).*difference;
    for (const int c : shared[j].*columns) out.col(c) += w * d.col(c);
  }
}

}  // namespace

RegressorTree::RegressorTree(const pin::Model& tree) : model(tree), data(tree) {
  for (size_t j = 1; j < model.joints.size(); ++j) {
    const std::string kind = model.joints[j].shortname();
    const int start = model.joints[j].idx_v();
    if (kind == "JointModelSpherical") angular.push_back(start);
    else if (kind == "JointModelPlanar") planar.push_back(start);
    else if (kind == "JointModelFreeFlyer") free.push_back(start);
  }
}

void RegressorTree::correct(const Vector& v, const Vector& w_r, Vector& a_r) const {
  for (const int i : angular)  // ½ ω_v × ω_w
    a_r.segment<3>(i) += 0.5 * v.segment<3>(i).cross(w_r.segment<3>(i));
  for (const int i : planar) {  // (v_x, v_y, ω_z): the linear part of the motion cross product
    const double ax = v[i], ay = v[i + 1], az = v[i + 2], bx = w_r[i], by = w_r[i + 1], bz = w_r[i + 2];
    a_r[i] += 0.5 * (bz * ay - az * by);
    a_r[i + 1] += 0.5 * (az * bx - bz * ax);
  }
  for (const int i : free) {  // (linear, angular) in the joint's frame
    const Eigen::Vector3d av = v.segment<3>(i + 3), lv = v.segment<3>(i);
    const Eigen::Vector3d aw = w_r.segment<3>(i + 3), lw = w_r.segment<3>(i);
    a_r.segment<3>(i) += 0.5 * (av.cross(lw) + lv.cross(aw));
    a_r.segment<3>(i + 3) += 0.5 * av.cross(aw);
  }
}

void RegressorTree::use_columns(const Indices& used, int projections) {
  const size_t n = static_cast<size_t>(model.njoints);
  local.assign(n, Indices());
  offset.assign(n, 0);
  for (size_t c = 0; c < used.size(); ++c) {
    if (used[c] < 0 || used[c] >= 10 * (model.njoints - 1) || (c > 0 && used[c] <= used[c - 1]))
      throw std::invalid_argument("the used regressor columns must be sorted and within the tree's");
    const size_t joint = static_cast<size_t>(used[c] / 10 + 1);
    if (local[joint].empty()) offset[joint] = static_cast<int>(c);
    local[joint].push_back(used[c] % 10);
  }
  W.assign(n, pin::Motion::Zero());
  U.assign(n, Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, projections));
  half_sum = half_difference = Vector::Zero(model.nv);
}

void RegressorTree::slotine_li(const Vector& q, const Vector& v, const Vector& w_r, const Vector& a_r, const Matrix& P,
                               Eigen::Ref<Matrix> PtY) {
  data.v[0].setZero();
  W[0].setZero();
  data.a_gf[0] = -model.gravity;
  half_sum = 0.5 * (v + w_r);
  half_difference = 0.5 * (v - w_r);
  SlotineLiForward::ArgsType forward(*this, q, v, w_r, a_r, P);
  for (pin::JointIndex i = 1; i < static_cast<pin::JointIndex>(model.njoints); ++i)
    SlotineLiForward::run(model.joints[i], data.joints[i], forward);
  for (pin::JointIndex i = 1; i < static_cast<pin::JointIndex>(model.njoints); ++i) {
    const Indices& columns = local[i];
    if (columns.empty()) continue;
    polarized_body_regressor(data.v[i], W[i], data.a_gf[i], body);
    projected.resize(6, static_cast<Eigen::Index>(columns.size()));
    for (size_t c = 0; c < columns.size(); ++c) projected.col(static_cast<Eigen::Index>(c)) = body.col(columns[c]);
    PtY.middleCols(offset[i], projected.cols()).noalias() = U[i].transpose() * projected;
  }
}

LiftedKernel::LiftedKernel(std::vector<std::shared_ptr<ClosedLoopKernel>> samples, Matrix basis_map,
                           const std::vector<pin::Model>& trees, Indices kept_q, Indices kept_v, Indices used,
                           std::vector<Matrix> G, Matrix adapted, std::vector<std::shared_ptr<ClosedLoopKernel>> anchors,
                           Matrix mix, Matrix anchor_basis, const std::vector<Indices>& moved, bool closed_form)
    : samples_(std::move(samples)), anchors_(std::move(anchors)), basis_map_(std::move(basis_map)),
      mix_(std::move(mix)), kept_q_(std::move(kept_q)), kept_v_(std::move(kept_v)), used_(std::move(used)),
      adapted_(std::move(adapted)) {
  if (!anchors_.empty()) {
    const Eigen::Index n = static_cast<Eigen::Index>(anchors_.size());
    if (mix_.rows() != static_cast<Eigen::Index>(samples_.size()) || mix_.cols() != n || anchor_basis.rows() != n ||
        anchor_basis.cols() != n || moved.size() != anchors_.size())
      throw std::invalid_argument("anchors need a mix (K, k+1), a basis map (k+1, k+1) and moved slots per anchor");
    basis_map_ = std::move(anchor_basis);
    const size_t n_frames = anchors_.front()->plan().frames.size();
    for (size_t a = 0; a < moved.size(); ++a) {
      std::vector<char> flags(n_frames, 0);
      for (const int s : moved[a]) {
        if (s < 0 || static_cast<size_t>(s) >= n_frames) throw std::invalid_argument("a moved slot is not a frame slot");
        flags[static_cast<size_t>(s)] = 1;
      }
      moved_.push_back(anchors_[a]->shared_slots(flags, closed_form ? anchors_.front().get() : nullptr));
    }
    P_mix_.assign(samples_.size(), anchors_.front()->P);
    Pdot_mix_.assign(samples_.size(), anchors_.front()->Pdot);
  }
  for (const Matrix& g : G) G_.push_back(g.sparseView());
  const ClosedLoopKernel& first = *samples_.front();
  const int nv = first.model().nv;
  na_ = static_cast<int>(first.plan().idx_v_active.size());
  task_ = first.plan().has_task ? static_cast<int>(first.J_T.rows()) : 0;
  for (const pin::Model& tree : trees) {
    trees_.emplace_back(tree);
    trees_.back().use_columns(used_, na_);
  }
  nv_tree_ = trees_.empty() ? nv : trees_.front().model.nv;
  basis.assign(static_cast<size_t>(basis_map_.rows()), Matrix::Zero(task_, na_));
  basis_rate = basis;
  q_ = Vector::Zero(first.model().nq);
  v_ = Vector::Zero(nv);
  w_r_ = Vector::Zero(nv);
  a_r_ = Vector::Zero(nv);
  q_tree_ = Vector::Zero(trees_.empty() ? 0 : trees_.front().model.nq);
  v_tree_ = w_r_tree_ = a_r_tree_ = Vector::Zero(nv_tree_);
  P_tree_ = Matrix::Zero(nv_tree_, na_);
  PtY_ = Matrix::Zero(na_, static_cast<Eigen::Index>(samples_.size() * used_.size()));
  const Eigen::Index r = G_.empty() ? 0 : G_.front().cols();
  Yb_ = Matrix::Zero(na_, r);
  Y1_ = Matrix::Zero(na_, adapted_.size() ? adapted_.cols() : r);
}

Status LiftedKernel::evaluate(const VectorRef& q, const VectorRef& v) {
  ++evaluations;
  q_ = q;
  v_ = v;
  if (anchors_.empty()) {
    for (auto& sample : samples_) {
      const Status status = sample->compute_state(q_, v_, false);
      if (status != Status::ok) return status;
    }
  } else {
    const ClosedLoopKernel& nominal = *anchors_.front();
    const Status status = anchors_.front()->compute_state(q_, v_, false);
    if (status != Status::ok) return status;
    for (size_t a = 1; a < anchors_.size(); ++a) anchors_[a]->compute_difference(q_, v_, nominal, moved_[a]);
    // P and Ṗ are affine in the lengths when A_p is shared: each sample's is its mix of the anchors'
    for (size_t s = 0; s < samples_.size(); ++s) {
      const Eigen::Index row = static_cast<Eigen::Index>(s);
      combine_differences(P_mix_[s], mix_, row, anchors_, &ClosedLoopKernel::P, &ClosedLoopKernel::dP, moved_,
                          &SharedSlots::active);
      combine_differences(Pdot_mix_[s], mix_, row, anchors_, &ClosedLoopKernel::Pdot, &ClosedLoopKernel::dPdot, moved_,
                          &SharedSlots::active);
    }
  }
  if (!task_) return Status::ok;
  for (Eigen::Index i = 0; i < basis_map_.rows(); ++i) {
    const size_t k = static_cast<size_t>(i);
    if (anchors_.empty()) {
      combine(basis[k], basis_map_, i, samples_, &ClosedLoopKernel::J_T);
      combine(basis_rate[k], basis_map_, i, samples_, &ClosedLoopKernel::J_T_dot);
    } else {
      combine_differences(basis[k], basis_map_, i, anchors_, &ClosedLoopKernel::J_T, &ClosedLoopKernel::dJ_T, moved_,
                          &SharedSlots::task_active);
      combine_differences(basis_rate[k], basis_map_, i, anchors_, &ClosedLoopKernel::J_T_dot,
                          &ClosedLoopKernel::dJ_T_dot, moved_, &SharedSlots::task_active);
    }
  }
  return Status::ok;
}

void LiftedKernel::pinocchio_calls() {
  if (anchors_.empty()) {
    for (auto& sample : samples_) sample->pinocchio_calls(q_, v_);
  } else {
    anchors_.front()->pinocchio_calls(q_, v_);
    for (size_t a = 1; a < anchors_.size(); ++a)  // the closed form makes no pass of its own
      if (!moved_[a].translations) anchors_[a]->pinocchio_calls_moved(q_, v_, moved_[a]);
  }
  const Vector& q = kept_v_.empty() ? q_ : q_tree_;
  const Eigen::Index n_used = static_cast<Eigen::Index>(used_.size());
  for (size_t s = 0; s < trees_.size(); ++s)
    trees_[s].slotine_li(q, kept_v_.empty() ? v_ : v_tree_, w_r_tree_, a_r_tree_,
                         kept_v_.empty() ? dependency(static_cast<int>(s)) : P_tree_,
                         PtY_.middleCols(static_cast<Eigen::Index>(s) * n_used, n_used));
}

const Matrix& LiftedKernel::regressor(const Vector& w, const Vector& w_dot) {
  const bool reduced = !kept_v_.empty();
  const Eigen::Index n_used = static_cast<Eigen::Index>(used_.size());
  if (reduced) {
    for (size_t i = 0; i < kept_q_.size(); ++i) q_tree_[static_cast<Eigen::Index>(i)] = q_[kept_q_[i]];
    for (size_t i = 0; i < kept_v_.size(); ++i) v_tree_[static_cast<Eigen::Index>(i)] = v_[kept_v_[i]];
  }
  const Vector& q = reduced ? q_tree_ : q_;
  const Vector& v = reduced ? v_tree_ : v_;
  for (size_t s = 0; s < samples_.size(); ++s) {
    const Matrix& P_s = dependency(static_cast<int>(s));
    const Matrix& Pdot_s = dependency_rate(static_cast<int>(s));
    RegressorTree& tree = trees_[s];
    // w_r = P w, a_r = P ẇ + Ṗ w, in the regressor tree's coordinates
    const Matrix* P = &P_s;
    if (reduced) {
      w_r_.noalias() = P_s * w;
      a_r_.noalias() = P_s * w_dot;
      a_r_.noalias() += Pdot_s * w;
      for (size_t i = 0; i < kept_v_.size(); ++i) {
        const Eigen::Index j = static_cast<Eigen::Index>(i);
        w_r_tree_[j] = w_r_[kept_v_[i]];
        a_r_tree_[j] = a_r_[kept_v_[i]];
        P_tree_.row(j) = P_s.row(kept_v_[i]);
      }
      P = &P_tree_;
    } else {
      w_r_tree_.noalias() = P_s * w;
      a_r_tree_.noalias() = P_s * w_dot;
      a_r_tree_.noalias() += Pdot_s * w;
    }
    tree.correct(v, w_r_tree_, a_r_tree_);
    // Pᵀ(Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0)) = Pᵀ(M a_r + C(q, v) w_r + g)
    tree.slotine_li(q, v, w_r_tree_, a_r_tree_, *P, PtY_.middleCols(static_cast<Eigen::Index>(s) * n_used, n_used));
  }
  // Yb = Σ_s P_sᵀ Y_s G_s: row i times its G (the same one for every row, or its own)
  for (Eigen::Index i = 0; i < na_; ++i) {
    const Eigen::SparseMatrix<double>& G = G_[G_.size() == 1 ? 0 : static_cast<size_t>(i)];
    for (Eigen::Index j = 0; j < G.outerSize(); ++j) {
      double sum = 0.0;
      for (Eigen::SparseMatrix<double>::InnerIterator it(G, j); it; ++it) sum += PtY_(i, it.index()) * it.value();
      Yb_(i, j) = sum;
    }
  }
  if (adapted_.size()) {
    Y1_.noalias() = Yb_ * adapted_;
  } else {
    Y1_ = Yb_;
  }
  return Y1_;
}

}  // namespace parallel_adaptive
