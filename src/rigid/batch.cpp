#include "rigid/batch.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/errors.hpp"

namespace splatsim::rigid {

namespace {
// Offsets of per-instance slices start on a 64-byte line (8 doubles).
std::size_t pad8(std::size_t x) { return (x + 7) / 8 * 8; }

void check_model(const ArticulationModel& m, int k) {
  const std::string who = "rigid batch: model " + std::to_string(k) + " (" + m.name + ")";
  int q = 0, d = 0;
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    if (L.parent >= i || L.parent < -1)
      throw InputError(who + ": link " + std::to_string(i) + " has parent " + std::to_string(L.parent) +
                       " (links must be in topological order)");
    if (L.nq != joint_nq(L.type) || L.nv != joint_nv(L.type) || L.qadr != q || L.dadr != d)
      throw InputError(who + ": link " + std::to_string(i) + " has inconsistent qpos/dof addresses "
                       "(finalize_addresses not run)");
    q += L.nq;
    d += L.nv;
  }
  if (q != m.nq || d != m.nv || static_cast<int>(m.qpos0.size()) != m.nq)
    throw InputError(who + ": nq/nv/qpos0 do not match its links");
}
}  // namespace

const char* batch_status_name(BatchStatus s) {
  switch (s) {
    case BatchStatus::Ok: return "ok";
    case BatchStatus::NotPositiveDefinite: return "mass matrix not positive definite";
    case BatchStatus::NonFinite: return "non-finite state";
  }
  return "unknown";
}

void batch_bad_index(long i, long n) {
  throw InputError("rigid batch: index " + std::to_string(i) + " out of range [0, " + std::to_string(n) + ")");
}

void batch_check_size(const char* what, std::size_t got, int want) {
  if (got != static_cast<std::size_t>(want))
    throw InputError(std::string("rigid batch: ") + what + " has " + std::to_string(got) + " entries, model needs " +
                     std::to_string(want));
}

BatchLayout make_batch_layout(const std::vector<const ArticulationModel*>& models, const std::vector<int>& counts) {
  if (models.size() != counts.size())
    throw InputError("rigid batch: " + std::to_string(models.size()) + " models but " + std::to_string(counts.size()) +
                     " counts");
  BatchLayout b;
  std::size_t q = 0, v = 0, fx = 0, st = 0, wk = 0;
  for (std::size_t k = 0; k < models.size(); ++k) {
    if (!models[k]) throw InputError("rigid batch: model " + std::to_string(k) + " is null");
    const ArticulationModel& m = *models[k];
    if (counts[k] < 0) throw InputError("rigid batch: negative count for model " + std::to_string(k));
    check_model(m, static_cast<int>(k));
    const int link_off = static_cast<int>(b.links.size());
    const int dof_off = static_cast<int>(b.dof_parent.size());
    b.links.insert(b.links.end(), m.links.begin(), m.links.end());
    b.dof_parent.resize(b.dof_parent.size() + m.nv, -1);
    dof_parents(m.links.data(), m.nlinks(), b.dof_parent.data() + dof_off);
    b.qpos0.push_back(m.qpos0);
    b.timestep.push_back(m.timestep);
    b.names.push_back(m.name);
    b.shapes.push_back(m.shapes);
    b.ground.push_back(m.ground);
    b.first_instance.push_back(static_cast<int>(b.instances.size()));
    const int n = m.nlinks();
    for (int c = 0; c < counts[k]; ++c) {
      BatchInstance I;
      I.model = static_cast<int>(k);
      I.link_off = link_off;
      I.dof_off = dof_off;
      I.n = n;
      I.nq = m.nq;
      I.nv = m.nv;
      I.q_off = static_cast<int>(q);
      I.v_off = static_cast<int>(v);
      I.fext_off = static_cast<int>(fx);
      I.st_off = static_cast<int>(st);
      I.work_off = static_cast<int>(wk);
      for (int a = 0; a < 3; ++a) I.gravity[a] = m.gravity[a];
      b.instances.push_back(I);
      q += pad8(m.nq);
      v += pad8(m.nv);
      fx += pad8(6 * static_cast<std::size_t>(n));
      st += n;  // sizeof(LinkState) = 528 bytes: lines are shared at most at the ends
      wk += pad8(step_work_doubles(n, m.nq, m.nv) + m.nq + m.nv);  // + state before the step
    }
  }
  const std::size_t kMaxOffset = 2147483647;
  if (q > kMaxOffset || v > kMaxOffset || fx > kMaxOffset || st > kMaxOffset || wk > kMaxOffset)
    throw InputError("rigid batch: too many articulations for 32-bit offsets");
  b.nq_total = q;
  b.nv_total = v;
  b.fext_total = fx;
  b.st_total = st;
  b.work_total = wk;
  return b;
}

std::string batch_failure_message(const BatchStepResult& r, const BatchLayout& layout) {
  if (r.ok()) return "";
  std::string s = "rigid batch: " + std::to_string(r.failed) + " of " + std::to_string(layout.instances.size()) +
                  " articulations failed; first: instance " + std::to_string(r.first_failed);
  if (r.first_failed >= 0 && r.first_failed < static_cast<int>(layout.instances.size()))
    s += " (model " + std::to_string(layout.instances[r.first_failed].model) + ")";
  s += std::string(" ") + batch_status_name(r.first_status) + " at step " + std::to_string(r.first_step);
  return s;
}

void check_batch_result(const BatchStepResult& r, const BatchLayout& layout) {
  if (!r.ok()) throw NumericalError(batch_failure_message(r, layout));
}

BatchContactParams batch_contact_params(const ContactParams& c) {
  if (c.restitution > 0)
    throw InputError("rigid batch: restitution " + std::to_string(c.restitution) +
                     " is not supported by the batch contact kernel (restitution must be 0)");
  BatchContactParams p;
  p.iterations = c.iterations;
  p.tolerance = c.tolerance;
  p.velocity_tolerance = c.velocity_tolerance;
  p.friction = c.friction;
  p.margin = c.margin;
  p.correction = c.correction;
  p.erp = c.erp;
  p.slop = c.slop;
  p.warm_start = c.warm_start;
  p.warm_match = c.warm_match;
  return p;
}

GroundSolverParams ground_solver_params(const BatchContactParams& p) {
  GroundSolverParams g;
  g.iterations = p.iterations;
  g.tolerance = p.tolerance;
  g.velocity_tolerance = p.velocity_tolerance;
  g.margin = p.margin;
  g.correction = static_cast<int>(p.correction);
  g.erp = p.erp;
  g.slop = p.slop;
  g.warm_start = p.warm_start;
  g.warm_match = p.warm_match;
  g.max_contacts = p.max_contacts;
  return g;
}

std::vector<BatchShape> prepare_ground_shapes(const BatchLayout& layout, const BatchContactParams& p,
                                              std::vector<int>& model_shapes, std::vector<BatchGroundShapes>& report) {
  auto bad = [](const std::string& what) { throw InputError("rigid batch contacts: " + what); };
  if (p.max_contacts < 1 || p.max_contacts > 4096)
    bad("max_contacts " + std::to_string(p.max_contacts) + " out of range [1, 4096]");
  if (p.iterations < 0) bad("iterations must be >= 0");
  if (!(p.margin >= 0) || !(p.slop >= 0) || !(p.erp >= 0 && p.erp <= 1) || !(p.friction >= 0) ||
      !(p.warm_start >= 0) || !(p.warm_match >= 0) || !(p.tolerance >= 0) || !(p.velocity_tolerance >= 0))
    bad("margin, slop, friction, tolerances and warm-start settings must be >= 0, erp in [0, 1]");
  const int nm = static_cast<int>(layout.shapes.size());
  model_shapes.assign(2 * static_cast<std::size_t>(nm), 0);
  report.assign(nm, BatchGroundShapes{});
  std::vector<BatchShape> out;
  for (int k = 0; k < nm; ++k) {
    const int first = layout.first_instance[k];
    const int nlinks = first < static_cast<int>(layout.instances.size()) && layout.instances[first].model == k
                           ? layout.instances[first].n
                           : -1;  // no instance: links unknown here, checked against -1 only
    const GroundPlane& gr = layout.ground[k];
    model_shapes[2 * k] = static_cast<int>(out.size());
    for (std::size_t i = 0; i < layout.shapes[k].size(); ++i) {
      const CollisionShape& s = layout.shapes[k][i];
      const std::string who = "model " + std::to_string(k) + " (" + layout.names[k] + ") shape " + std::to_string(i);
      if (s.link < -1 || (nlinks >= 0 && s.link >= nlinks)) bad(who + ": link index " + std::to_string(s.link) + " out of range");
      if (s.link < 0) { ++report[k].world_fixed; continue; }
      if (!((s.contype & gr.conaffinity) || (gr.contype & s.conaffinity))) { ++report[k].masked; continue; }
      if (s.type == ShapeType::Mesh) {
        if (p.reject_unsupported)
          bad(who + " is a mesh: mesh shapes are not supported by the batch contact kernel "
                    "(sphere, capsule, box, cylinder are)");
        ++report[k].meshes_skipped;
        continue;
      }
      BatchShape b;
      b.type = static_cast<int>(s.type);
      b.link = s.link;
      b.pos = s.pos;
      b.Rl = quat_to_mat(s.quat);
      b.size = s.size;
      b.bound = shape_bound(s, nullptr);
      // Pair friction: the larger given one (MuJoCo's rule, as ContactStepper), else the default.
      b.mu = s.friction < 0 && gr.friction < 0 ? p.friction : std::max(s.friction, gr.friction);
      out.push_back(b);
      ++report[k].used;
    }
    model_shapes[2 * k + 1] = static_cast<int>(out.size()) - model_shapes[2 * k];
  }
  return out;
}

void batch_contacts_bad_integrator(Integrator integ) {
  throw InputError("rigid batch contacts: integrator " + std::to_string(static_cast<int>(integ)) +
                   " is not supported with ground contacts (SemiImplicitEuler or ImplicitFast)");
}

template class ArticulationBatch<ExecSpace>;

}  // namespace splatsim::rigid
