#include "rigid/batch.hpp"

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

template class ArticulationBatch<ExecSpace>;

}  // namespace splatsim::rigid
