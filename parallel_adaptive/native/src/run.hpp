// A whole closed-loop run in C++: the adaptive law sampled and held, the plant stepped, the run recorded.
//
// The loop of parallel_adaptive/simulation/loop.py and stepper.py for a compiled law and the
// default plant, with the reference sampled beforehand at the control instants. It returns
// to Python once, at the end or at the step where the run stopped.
#pragma once

#include <functional>
#include <memory>

#include "task_law.hpp"
#include "plant.hpp"

namespace parallel_adaptive {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// rows read in place: a C-contiguous NumPy array is not copied
using RowsRef = Eigen::Ref<const RowMatrix>;

// Why a run stopped (simulation.loop's statuses, with the cause).
enum class RunStatus {
  completed = 0,
  law_failed = 1,         // the law could not be evaluated (a singular Jacobian, a singular model)
  parallel_singular = 2,  // σ_min(A_p) of a measured state below tolerance (bound in `bound`)
  orientation_lost = 3,   // det(A_p) changed sign during a step
  not_converged = 4,      // the passive coordinates could not be solved after a step
  torque_not_finite = 5,
  velocity_not_finite = 6
};

struct RunSettings {
  double dt = 1e-3, control_period = 1e-3;
  int n_steps = 0, hold = 1, record_every = 1;
  Vector limit;         // per actuator, or empty
  Vector lower, upper;  // the estimates' box, or empty
  double fault_time = 0.0;  // from this time on the torques are scaled by fault_gains (empty: no fault)
  Vector fault_gains;
  // the sensor noise the law sees, one row per control instant (no rows: none): the tangent
  // noise of q (applied with integrate), and the noise added to v, x and ẋ
  RowMatrix noise_q, noise_v, noise_x, noise_x_dot;
  // ẋ estimated from the seen x (controllers/measurement.py): the filter's time constant
  // (negative: the law sees the measured ẋ) and the angle rows, differenced modulo 2π
  double filter_time_constant = -1.0;
  Indices filter_angles;
};

// Everything a run recorded, one row per recorded sample (simulation.results.SimulationResult).
struct Records {
  Vector t;
  RowMatrix q, v, x, x_dot, tau, x_desired, estimates, signals;  // signals: the law's, one after the other
  int count = 0;
};

class ClosedLoopRun {
 public:
  // task_codes: per task coordinate, 0/1/2 for x/y/z, 3/4/5 for roll/pitch/yaw of the frame ee_frame;
  // empty for a pose task, whose x is (p, quaternion x, y, z, w)
  ClosedLoopRun(std::shared_ptr<ProjectedPlant> plant, std::shared_ptr<ClosedLoopKernel> measured,
                std::shared_ptr<TaskLaw> law, int ee_frame, Indices task_codes);

  // The run from (q0, v_a0) with the estimates theta0 and the reference at the control instants
  // (rows: one per control instant, in order); returns why it stopped, at step `step`.
  RunStatus run(const Vector& q0, const Vector& v_active0, const Vector& theta0, const RowsRef& x_d,
                const RowsRef& xd_dot, const RowsRef& xd_ddot, const RunSettings& settings);

  Records records;
  bool started = false;  // whether run was called (the bindings run it once)
  // called after each recorded sample with the index of the last control instant (the caller's
  // on_sample); an exception it throws ends the run and propagates
  std::function<void(int control)> on_record;
  // called every kPollSteps plant steps (the caller's check for an interrupt); may throw likewise
  std::function<void()> on_poll;
  static constexpr int kPollSteps = 1000;
  int step = 0;
  int controls = 0;  // the law's evaluations that were applied
  double bound = 0.0;
  Vector q, v, theta;  // the state where the run stopped, and the estimates
  Vector q_last, tau;  // the last assembled configuration (before a failed step), the held torques
  const Vector& x() const { return x_; }          // the measured task values and rates at this step
  const Vector& x_dot() const { return x_dot_; }
  int iterations = 0;  // Newton's iterations and residual of the last re-assembly
  double residual = 0.0;

 private:
  Status measure(const Vector& v_active);
  // the filter's estimate of ẋ from the seen x at time t (FilteredTaskVelocity._filtered)
  void filter(const RunSettings& settings, double t, const Vector& x);
  void record(const RunSettings& settings, int control);

  std::shared_ptr<ProjectedPlant> plant_;
  std::shared_ptr<ClosedLoopKernel> measured_;
  std::shared_ptr<TaskLaw> law_;
  int ee_frame_;
  Indices task_codes_;
  Vector x_, x_dot_, xd_, xd_dot_, xd_ddot_, v_active_, estimates_;
  Vector q_seen_, v_seen_, x_seen_, x_dot_seen_, dq_;  // the measurement the law sees
  Vector estimate_, last_x_, difference_;  // the filter's state
  double last_t_ = 0.0;
  bool has_last_ = false;
  Vector& tau_ = tau;
};

}  // namespace parallel_adaptive
