#include "run.hpp"

#include <cmath>

#include <pinocchio/algorithm/joint-configuration.hpp>

namespace parallel_adaptive {

ClosedLoopRun::ClosedLoopRun(std::shared_ptr<ProjectedPlant> plant, std::shared_ptr<ClosedLoopKernel> measured,
                             std::shared_ptr<TaskLaw> law, int ee_frame, Indices task_codes)
    : plant_(std::move(plant)), measured_(std::move(measured)), law_(std::move(law)), ee_frame_(ee_frame),
      task_codes_(std::move(task_codes)) {
  const bool pose = task_codes_.empty();
  const int task = static_cast<int>(measured_->J_T.rows());
  x_ = xd_ = Vector::Zero(pose ? 7 : task);
  x_dot_ = xd_dot_ = xd_ddot_ = Vector::Zero(task);
  const Plan& plan = measured_->plan();
  v_active_ = Vector::Zero(static_cast<Eigen::Index>(plan.idx_v_active.size()));
  tau_ = Vector::Zero(static_cast<Eigen::Index>(plan.idx_v_actuated.size()));
  v = Vector::Zero(measured_->model().nv);
  q_seen_ = Vector::Zero(measured_->model().nq);
  v_seen_ = dq_ = Vector::Zero(measured_->model().nv);
  x_seen_ = last_x_ = difference_ = x_;
  x_dot_seen_ = estimate_ = x_dot_;
}

void ClosedLoopRun::filter(const RunSettings& settings, double t, const Vector& x) {
  if (has_last_ && t > last_t_) {
    const double step = t - last_t_;
    difference_ = x - last_x_;
    for (const int i : settings.filter_angles) {  // NumPy's remainder(d + π, 2π) − π
      const double period = 2.0 * M_PI;
      double mod = std::fmod(difference_[i] + M_PI, period);
      if (mod != 0.0 && mod < 0.0) mod += period;
      if (mod == 0.0) mod = std::copysign(0.0, period);
      difference_[i] = mod - M_PI;
    }
    const double tau = settings.filter_time_constant;
    const double a = tau > 0.0 ? std::exp(-step / tau) : 0.0;
    estimate_ = a * estimate_ + (1.0 - a) * (difference_ / step);
  }
  if (!has_last_ || t > last_t_) {
    last_t_ = t;
    last_x_ = x;
    has_last_ = true;
  }
}

// v = P v_a, ẋ = J_T v_a and x at q, with σ_min(A_p) checked (ClosedLoopPlant.measure)
Status ClosedLoopRun::measure(const Vector& v_active) {
  const Status status = measured_->compute_positions(q, true);
  bound = measured_->sigma_bound;
  if (status != Status::ok) return status;
  v.noalias() = measured_->P * v_active;
  x_dot_.noalias() = measured_->J_T * v_active;
  const pinocchio::SE3& placement = measured_->frame_placement(ee_frame_);
  const auto& R = placement.rotation();
  if (task_codes_.empty()) {  // a pose: (p, quaternion x, y, z, w)
    x_.head<3>() = placement.translation();
    x_.tail<4>() = Eigen::Quaterniond(R).coeffs();
    return Status::ok;
  }
  for (size_t i = 0; i < task_codes_.size(); ++i) {
    const int code = task_codes_[i];
    double value;
    if (code < 3) value = placement.translation()[code];
    else if (code == 3) value = std::atan2(R(2, 1), R(1, 1));
    else if (code == 4) value = std::atan2(R(0, 2), R(0, 0));
    else value = std::atan2(R(1, 0), R(0, 0));
    x_[static_cast<Eigen::Index>(i)] = value;
  }
  return Status::ok;
}

void ClosedLoopRun::record(const RunSettings& settings, int control) {
  Records& r = records;
  const int i = r.count++;
  r.t[i] = step * settings.dt;
  r.q.row(i) = q;
  r.v.row(i) = v;
  r.x.row(i) = x_;
  r.x_dot.row(i) = x_dot_;
  r.tau.row(i) = tau_;
  if (control >= 0) {
    r.estimates.row(i) = estimates_;
    law_->write_signals(r.signals.row(i).data());
    if (r.signals.cols() > law_->signal_size())  // the filter's estimate, recorded as x_dot_filtered
      r.signals.row(i).tail(estimate_.size()) = estimate_.transpose();
  }
}

namespace {

// the value, or the value plus its noise at a control instant, in buffer
const Vector* noisy(const Vector& value, const RowMatrix& noise, int control, Vector& buffer) {
  if (!noise.rows()) return &value;
  buffer = value + noise.row(control).transpose();
  return &buffer;
}

}  // namespace

RunStatus ClosedLoopRun::run(const Vector& q0, const Vector& v_active0, const Vector& theta0, const RowsRef& x_d,
                             const RowsRef& xd_dot, const RowsRef& xd_ddot, const RunSettings& settings) {
  TaskLaw& law = *law_;
  const int n_records = settings.n_steps / settings.record_every + 1;
  const Eigen::Index values = x_.size(), task = x_dot_.size();
  const Eigen::Index nq = q0.size(), nv = measured_->model().nv;
  const Eigen::Index n_tau = tau_.size(), n_state = theta0.size();
  // sized for the whole run, not written beforehand: a row's pages are touched when it is
  // recorded, so a run that stops early holds what it recorded
  records.t.resize(n_records);
  records.q.resize(n_records, nq);
  records.v.resize(n_records, nv);
  records.x.resize(n_records, values);
  records.x_desired.resize(n_records, values);
  records.x_dot.resize(n_records, task);
  records.tau.resize(n_records, n_tau);
  records.estimates.resize(n_records, n_state);
  const bool filtered = settings.filter_time_constant >= 0.0;
  records.signals.resize(n_records, law.signal_size() + (filtered ? task : 0));
  estimate_.setZero();
  records.count = 0;
  q = q0;
  theta = theta0;
  v_active_ = v_active0;
  tau_.setZero();
  step = 0;
  controls = 0;
  Status status = measure(v_active_);
  if (status != Status::ok) return RunStatus::parallel_singular;
  const double orientation = measured_->orientation;
  // the filter starts at rest on the true first measurement (its reset's, before any noise)
  last_t_ = 0.0;
  last_x_ = x_;
  has_last_ = true;
  const bool clip = settings.limit.size() > 0, project = settings.lower.size() > 0;
  int control = -1;  // the index of the last control instant
  while (true) {
    if (step % settings.hold == 0 || step == settings.n_steps) {
      ++control;
      estimates_ = theta;
      xd_ = x_d.row(control).transpose();
      xd_dot_ = xd_dot.row(control).transpose();
      xd_ddot_ = xd_ddot.row(control).transpose();
      // the measurement the law sees: the true one, or with this instant's sensor noise
      const Vector* q_seen = &q;
      if (settings.noise_q.rows()) {
        dq_ = settings.noise_q.row(control).transpose();
        pinocchio::integrate(measured_->model(), q, dq_, q_seen_);
        q_seen = &q_seen_;
      }
      const Vector* v_seen = noisy(v, settings.noise_v, control, v_seen_);
      const Vector* x_seen = noisy(x_, settings.noise_x, control, x_seen_);
      const Vector* x_dot_seen = noisy(x_dot_, settings.noise_x_dot, control, x_dot_seen_);
      if (settings.filter_time_constant >= 0.0) {  // the law sees the estimate of ẋ from the seen x
        filter(settings, step * settings.dt, *x_seen);
        x_dot_seen = &estimate_;
      }
      status = law.compute(*q_seen, *v_seen, *x_seen, *x_dot_seen, xd_, xd_dot_, xd_ddot_, theta);
      if (status != Status::ok) {  // the Python code of the law raises its error at this state
        bound = law.bound;
        return RunStatus::law_failed;
      }
      ++controls;
      // the estimates advance over the period (zero-order hold), then into their box
      theta += settings.control_period * law.rate;
      if (project) theta = theta.cwiseMax(settings.lower).cwiseMin(settings.upper);
      const bool fault = settings.fault_gains.size() > 0 && step * settings.dt >= settings.fault_time;
      for (Eigen::Index j = 0; j < n_tau; ++j) {
        const double value = fault ? settings.fault_gains[j] * law.tau[j] : law.tau[j];
        tau_[j] = clip ? std::min(std::max(value, -settings.limit[j]), settings.limit[j]) : value;
      }
    }
    if (step % settings.record_every == 0) {
      record(settings, control);
      records.x_desired.row(records.count - 1) = x_d.row(control);
      if (on_record) on_record(control);
    }
    if (step == settings.n_steps) return RunStatus::completed;
    if (on_poll && step % kPollSteps == 0) on_poll();
    if (!tau_.allFinite()) return RunStatus::torque_not_finite;
    q_last = q;
    status = plant_->step(q, v, tau_, settings.dt, v_active_);
    iterations = plant_->kinematics().iterations;
    residual = plant_->kinematics().residual_norm;
    if (status != Status::ok) return RunStatus::not_converged;
    if (!v_active_.allFinite()) return RunStatus::velocity_not_finite;
    ++step;
    status = measure(v_active_);
    if (status != Status::ok) return RunStatus::parallel_singular;
    if (measured_->orientation != orientation) return RunStatus::orientation_lost;
  }
}

}  // namespace parallel_adaptive
