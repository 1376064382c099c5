// Python bindings of the compiled per-step path (parallel_adaptive.native).
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <pinocchio/serialization.hpp>

#include "closed_loop.hpp"
#include "plant.hpp"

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
}
