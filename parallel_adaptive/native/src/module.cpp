// Python bindings of the compiled per-step path (parallel_adaptive.native).
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <pinocchio/serialization.hpp>

#include "closed_loop.hpp"
#include "lifted.hpp"
#include "law.hpp"
#include "model_law.hpp"
#include "plant.hpp"
#include "run.hpp"

namespace nb = nanobind;
using namespace parallel_adaptive;

namespace {

pinocchio::Model model_from_text(const std::string& text) {
  pinocchio::Model model;
  model.loadFromString(text);
  return model;
}

using ClosureTuple = std::tuple<int, int, Indices, Indices, int>;
using SlotTuple = std::tuple<int, Indices, int, int>;

std::shared_ptr<ClosedLoopKernel> make_kernel(
    const std::string& model_text, const std::vector<ClosureTuple>& closures, const Indices& frames,
    const Matrix& selection, const Indices& closure_frames, const Matrix& closure_selection, int n_translation,
    const Indices& translation_order, const std::vector<SlotTuple>& rotation_slots, const Indices& idx_q_active,
    const Indices& idx_v_active, const Indices& idx_v_passive, const Indices& idx_v_actuated, int n_constraints,
    bool square, bool has_task, double singularity_tolerance) {
  Plan plan;
  for (const auto& [f1, f2, translation, rotation, axis] : closures)
    plan.closures.push_back(Closure{f1, f2, translation, rotation, axis});
  plan.frames = frames;
  plan.selection = selection;
  plan.closure_frames = closure_frames;
  plan.closure_selection = closure_selection;
  plan.n_translation = n_translation;
  plan.translation_order = translation_order;
  for (const auto& [row, rows, s1, s2] : rotation_slots) plan.rotation_slots.push_back(RotationSlot{row, rows, s1, s2});
  plan.idx_q_active = idx_q_active;
  plan.idx_v_active = idx_v_active;
  plan.idx_v_passive = idx_v_passive;
  plan.idx_v_actuated = idx_v_actuated;
  plan.n_constraints = n_constraints;
  plan.square = square;
  plan.has_task = has_task;
  plan.singularity_tolerance = singularity_tolerance;
  return std::make_shared<ClosedLoopKernel>(model_from_text(model_text), std::move(plan));
}

std::shared_ptr<LiftedKernel> make_lifted(std::vector<std::shared_ptr<ClosedLoopKernel>> samples,
                                          const Matrix& basis_map, const std::vector<std::string>& tree_texts,
                                          const Indices& kept_q, const Indices& kept_v, const Indices& used,
                                          const std::vector<Matrix>& G, const Matrix& adapted,
                                          std::vector<std::shared_ptr<ClosedLoopKernel>> anchors, const Matrix& mix,
                                          const Matrix& anchor_basis, const std::vector<Indices>& moved,
                                          bool closed_form) {
  std::vector<pinocchio::Model> trees;
  for (const std::string& text : tree_texts) trees.push_back(model_from_text(text));
  return std::make_shared<LiftedKernel>(std::move(samples), basis_map, trees, kept_q, kept_v, used, G, adapted,
                                        std::move(anchors), mix, anchor_basis, moved, closed_form);
}

// [P | Ṗ] of every sample, stacked (K nv, 2 n_active)
Matrix dependency(const LiftedKernel& k) {
  const Eigen::Index nv = k.sample(0).P.rows(), na = k.n_active();
  Matrix out(k.n_samples() * nv, 2 * na);
  for (int s = 0; s < k.n_samples(); ++s) {
    out.block(s * nv, 0, nv, na) = k.dependency(s);
    out.block(s * nv, na, nv, na) = k.dependency_rate(s);
  }
  return out;
}

// [J_i, J̇_i] for i = 0 … k, stacked ((k+1) 2 task, n_active)
Matrix bases(const LiftedKernel& k) {
  const Eigen::Index task = k.task_dim(), na = k.n_active();
  Matrix out(static_cast<Eigen::Index>(k.basis.size()) * 2 * task, na);
  for (size_t i = 0; i < k.basis.size(); ++i) {
    out.middleRows(static_cast<Eigen::Index>(2 * i) * task, task) = k.basis[i];
    out.middleRows(static_cast<Eigen::Index>(2 * i + 1) * task, task) = k.basis_rate[i];
  }
  return out;
}

}  // namespace

NB_MODULE(kernels, m) {
  m.doc() = "The compiled per-step path of parallel_adaptive (closed-loop state, assembly, plant step).";

  nb::class_<ClosedLoopKernel>(m, "ClosedLoopKernel")
      .def(nb::new_(&make_kernel), nb::arg("model_text"), nb::arg("closures"), nb::arg("frames"),
           nb::arg("selection"), nb::arg("closure_frames"), nb::arg("closure_selection"), nb::arg("n_translation"),
           nb::arg("translation_order"), nb::arg("rotation_slots"), nb::arg("idx_q_active"), nb::arg("idx_v_active"),
           nb::arg("idx_v_passive"), nb::arg("idx_v_actuated"), nb::arg("n_constraints"), nb::arg("square"),
           nb::arg("has_task"), nb::arg("singularity_tolerance"))
      .def("compute_state",
           [](ClosedLoopKernel& k, const Vector& q, const Vector& v, bool check) {
             return static_cast<int>(k.compute_state(q, v, check));
           },
           nb::arg("q"), nb::arg("v"), nb::arg("check") = false)
      .def("compute_positions",
           [](ClosedLoopKernel& k, const Vector& q, bool check) { return static_cast<int>(k.compute_positions(q, check)); },
           nb::arg("q"), nb::arg("check") = false)
      .def("closure_residual", [](ClosedLoopKernel& k, const Vector& q) { return Vector(k.closure_residual(q)); })
      .def("solve_passive",
           [](ClosedLoopKernel& k, const Vector& q) {
             Vector solution = q;
             const Status status = k.solve_passive(solution);
             return std::make_tuple(static_cast<int>(status), solution, k.iterations, k.residual_norm);
           })
      .def_ro("A", &ClosedLoopKernel::A)
      .def_ro("Adot", &ClosedLoopKernel::Adot)
      .def_ro("P", &ClosedLoopKernel::P)
      .def_ro("Pdot", &ClosedLoopKernel::Pdot)
      .def_ro("J_T", &ClosedLoopKernel::J_T)
      .def_ro("J_T_dot", &ClosedLoopKernel::J_T_dot)
      .def_ro("sigma_bound", &ClosedLoopKernel::sigma_bound)
      .def_ro("orientation", &ClosedLoopKernel::orientation);

  nb::class_<ProjectedPlant>(m, "ProjectedPlant")
      .def(nb::new_([](const std::string& dynamics_text, std::shared_ptr<ClosedLoopKernel> kinematics) {
             return std::make_shared<ProjectedPlant>(model_from_text(dynamics_text), std::move(kinematics));
           }),
           nb::arg("dynamics_text"), nb::arg("kinematics"))
      .def("step",
           [](ProjectedPlant& p, const Vector& q, const Vector& v, const Vector& tau, double dt) {
             Vector q_new = q, v_active;
             const Status status = p.step(q_new, v, tau, dt, v_active);
             return std::make_tuple(static_cast<int>(status), q_new, v_active, p.kinematics().iterations,
                                    p.kinematics().residual_norm);
           },
           nb::arg("q"), nb::arg("v"), nb::arg("tau"), nb::arg("dt"))
      .def("acceleration",
           [](ProjectedPlant& p, const Vector& q, const Vector& v, const Vector& tau) { return Vector(p.acceleration(q, v, tau)); });

  m.def("slotine_li_regressor",
        [](const std::string& model_text, const Vector& q, const Vector& v, const Vector& w_r, const Vector& a_r,
           const Indices& used, const Matrix& P) {
          RegressorTree tree(model_from_text(model_text));
          if (q.size() != tree.model.nq || v.size() != tree.model.nv || w_r.size() != tree.model.nv ||
              a_r.size() != tree.model.nv)
            throw std::invalid_argument("q needs the model's nq entries, v, w_r and a_r its nv");
          if (P.rows() != tree.model.nv) throw std::invalid_argument("P needs the model's nv rows");
          tree.use_columns(used, static_cast<int>(P.cols()));
          Matrix PtY = Matrix::Zero(P.cols(), static_cast<Eigen::Index>(used.size()));
          tree.slotine_li(q, v, w_r, a_r, P, PtY);
          return PtY;
        },
        nb::arg("model_text"), nb::arg("q"), nb::arg("v"), nb::arg("w_r"), nb::arg("a_r"), nb::arg("used"),
        nb::arg("P"),
        "Pᵀ times the columns `used` (sorted) of Y(q, (v + w_r)/2, a_r) − Y₀(q, (v − w_r)/2, 0) in one "
        "pass: the Slotine–Li regressor of the lifted kernel, before its Lie-group correction of a_r");

  nb::class_<LiftedKernel>(m, "LiftedKernel")
      .def(nb::new_(&make_lifted), nb::arg("samples"), nb::arg("basis_map"), nb::arg("tree_texts"), nb::arg("kept_q"),
           nb::arg("kept_v"), nb::arg("used"), nb::arg("G"), nb::arg("adapted"),
           nb::arg("anchors") = std::vector<std::shared_ptr<ClosedLoopKernel>>(), nb::arg("mix") = Matrix(),
           nb::arg("anchor_basis") = Matrix(), nb::arg("moved") = std::vector<Indices>(), nb::arg("closed_form") = true)
      .def("evaluate", [](LiftedKernel& k, const VectorRef& q, const VectorRef& v) { return static_cast<int>(k.evaluate(q, v)); },
           nb::arg("q"), nb::arg("v"))
      .def("regressor", [](LiftedKernel& k, const Vector& w, const Vector& w_dot) { return Matrix(k.regressor(w, w_dot)); },
           nb::arg("w"), nb::arg("w_dot"))
      .def("pinocchio_calls", &LiftedKernel::pinocchio_calls)
      .def("dependency", &dependency)
      .def("bases", &bases)
      .def_prop_ro("n_samples", &LiftedKernel::n_samples)
      .def_prop_ro("n_anchors", &LiftedKernel::n_anchors)
      .def_prop_ro("n_closed_form", &LiftedKernel::n_closed_form)
      .def_ro("evaluations", &LiftedKernel::evaluations);

  nb::class_<TaskLaw>(m, "TaskLaw")
      .def("compute",
           [](TaskLaw& law, const VectorRef& q, const VectorRef& v, const VectorRef& x, const VectorRef& x_dot,
              const VectorRef& x_d, const VectorRef& xd_dot, const VectorRef& xd_ddot, const VectorRef& theta,
              nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu> out) {
             if (static_cast<int>(out.shape(0)) != law.output_size())
               throw std::invalid_argument("out must hold output_size values");
             const Status status = law.compute(q, v, x, x_dot, x_d, xd_dot, xd_ddot, theta);
             if (status == Status::ok) law.write_outputs(out.data());
             return static_cast<int>(status);
           },
           nb::arg("q"), nb::arg("v"), nb::arg("x"), nb::arg("x_dot"), nb::arg("x_d"), nb::arg("xd_dot"),
           nb::arg("xd_ddot"), nb::arg("theta"), nb::arg("out"))
      .def_prop_ro("output_size", &TaskLaw::output_size)
      .def_ro("bound", &TaskLaw::bound);

  nb::class_<AdaptiveLaw, TaskLaw>(m, "AdaptiveLaw")
      .def(nb::new_([](std::shared_ptr<LiftedKernel> lifted, double alpha, const Matrix& Kp, const Matrix& Kv,
                       const Matrix& K, const Matrix& Gamma1, const Vector& gamma7, double tolerance, bool pose,
                       std::shared_ptr<ClosedLoopKernel> allocation) {
             return std::make_shared<AdaptiveLaw>(std::move(lifted), LawGains{alpha, Kp, Kv, K, Gamma1, gamma7}, tolerance,
                                                  pose, std::move(allocation));
           }),
           nb::arg("lifted"), nb::arg("alpha"), nb::arg("Kp"), nb::arg("Kv"), nb::arg("K"), nb::arg("Gamma1"),
           nb::arg("gamma7"), nb::arg("jacobian_tolerance"), nb::arg("pose"), nb::arg("allocation").none())
      .def("set_posture", &AdaptiveLaw::set_posture, nb::arg("q_active"));

  nb::class_<ModelLaw, TaskLaw>(m, "ModelLaw")
      .def(nb::new_([](std::shared_ptr<ClosedLoopKernel> model, int kind, double kp, double kd, bool pose) {
             return std::make_shared<ModelLaw>(std::move(model), kind, kp, kd, pose);
           }),
           nb::arg("model"), nb::arg("kind"), nb::arg("kp"), nb::arg("kd"), nb::arg("pose"))
      .def("set_posture", &ModelLaw::set_posture, nb::arg("q_active"));

  nb::class_<ClosedLoopRun>(m, "ClosedLoopRun")
      .def(nb::new_([](std::shared_ptr<ProjectedPlant> plant, std::shared_ptr<ClosedLoopKernel> measured,
                       std::shared_ptr<TaskLaw> law, int ee_frame, const Indices& task_codes) {
             return std::make_shared<ClosedLoopRun>(std::move(plant), std::move(measured), std::move(law), ee_frame,
                                                    task_codes);
           }),
           nb::arg("plant"), nb::arg("measured"), nb::arg("law"), nb::arg("ee_frame"), nb::arg("task_codes"))
      .def("run",
           [](ClosedLoopRun& r, const Vector& q0, const Vector& v_active0, const Vector& theta0, const RowsRef& x_d,
              const RowsRef& xd_dot, const RowsRef& xd_ddot, double dt, double control_period, int n_steps, int hold,
              int record_every, const Vector& limit, const Vector& lower, const Vector& upper, double fault_time,
              const Vector& fault_gains, const RowMatrix& noise_q, const RowMatrix& noise_v, const RowMatrix& noise_x,
              const RowMatrix& noise_x_dot, double filter_time_constant, const Indices& filter_angles,
              nb::object on_sample) {
             // the records are handed over as views, which a second run would overwrite
             if (r.started) throw std::runtime_error("a ClosedLoopRun runs once; make another for the next run");
             r.started = true;
             RunSettings settings{dt,          control_period, n_steps,     hold,    record_every,
                                  limit,       lower,          upper,       fault_time, fault_gains,
                                  noise_q,     noise_v,        noise_x,     noise_x_dot, filter_time_constant,
                                  filter_angles};
             r.on_record = nullptr;
             if (!on_sample.is_none()) {  // on_sample(step, control, q, v, x, x_dot), with the interpreter held
               r.on_record = [&r, on_sample](int control) {
                 nb::gil_scoped_acquire acquire;
                 on_sample(r.step, control, Vector(r.q), Vector(r.v), Vector(r.x()), Vector(r.x_dot()));
               };
             }
             r.on_poll = [] {  // Ctrl-C and other signals reach the run within a thousand steps
               nb::gil_scoped_acquire acquire;
               if (PyErr_CheckSignals() != 0) throw nb::python_error();
             };
             nb::gil_scoped_release release;
             const RunStatus status = r.run(q0, v_active0, theta0, x_d, xd_dot, xd_ddot, settings);
             r.on_record = nullptr;
             return static_cast<int>(status);
           },
           nb::arg("q0"), nb::arg("v_active0"), nb::arg("theta0"), nb::arg("x_d"), nb::arg("xd_dot"), nb::arg("xd_ddot"),
           nb::arg("dt"), nb::arg("control_period"), nb::arg("n_steps"), nb::arg("hold"), nb::arg("record_every"),
           nb::arg("limit"), nb::arg("lower"), nb::arg("upper"), nb::arg("fault_time"), nb::arg("fault_gains"),
           nb::arg("noise_q"), nb::arg("noise_v"), nb::arg("noise_x"), nb::arg("noise_x_dot"),
           nb::arg("filter_time_constant"), nb::arg("filter_angles"), nb::arg("on_sample").none())
      .def_ro("step", &ClosedLoopRun::step)
      .def_ro("controls", &ClosedLoopRun::controls)
      .def_ro("bound", &ClosedLoopRun::bound)
      .def_ro("q", &ClosedLoopRun::q)
      .def_ro("theta", &ClosedLoopRun::theta)
      .def_ro("v", &ClosedLoopRun::v)
      .def_ro("q_last", &ClosedLoopRun::q_last)
      .def_ro("tau", &ClosedLoopRun::tau)
      .def_ro("iterations", &ClosedLoopRun::iterations)
      .def_ro("residual", &ClosedLoopRun::residual)
      .def_prop_ro("records", [](ClosedLoopRun& r) {
        // views of the run's records (which the run object keeps alive), not copies: a long
        // run's records are the size of its result, which takes them as its arrays
        Records& d = r.records;
        const size_t n = static_cast<size_t>(d.count);
        const nb::handle owner = nb::find(&r);
        using View = nb::ndarray<nb::numpy, double>;
        const auto rows = [&](RowMatrix& m) {
          const size_t shape[2] = {n, static_cast<size_t>(m.cols())};
          if (!n || !m.cols()) return nb::cast(RowMatrix(m.topRows(static_cast<Eigen::Index>(n))));
          return nb::cast(View(m.data(), 2, shape, owner));
        };
        nb::dict out;
        const size_t length[1] = {n};
        out["t"] = n ? nb::cast(View(d.t.data(), 1, length, owner)) : nb::cast(Vector(0));
        out["q"] = rows(d.q);
        out["v"] = rows(d.v);
        out["x"] = rows(d.x);
        out["x_dot"] = rows(d.x_dot);
        out["tau"] = rows(d.tau);
        out["x_desired"] = rows(d.x_desired);
        out["estimates"] = rows(d.estimates);
        out["signals"] = rows(d.signals);
        return out;
      });
}
