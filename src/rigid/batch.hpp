#pragma once
// Many articulations stepped together by Kokkos kernels (SPEC §5.1): one thread per
// articulation runs rigid::step() (integrator.hpp) over raw pointers into per-instance slices
// of device Views, for `nsteps` steps inside one kernel launch.
//
// Layout (make_batch_layout):
//  - models are concatenated once: `links` and `dof_parent` hold every distinct model; all
//    instances of a model share its links (N copies of one model cost one model in memory);
//  - instances are grouped by model, in the order the models were given (instance i of
//    model k is global instance first_instance(k) + i);
//  - per-instance slices of qpos, qvel, tau, springref, pd (per dof) and fext (6 per link,
//    [torque; force] in the link frame at its origin, rnea's convention: the interface the
//    particle couplers use) and of the work buffers start on a 64-byte boundary (offsets
//    padded to 8 doubles), so two threads never write the same cache line;
//  - integrator, dt, euler_implicit_damping and dense are per batch; gravity per model.
// Failures: after every step each instance checks that its factorisation succeeded (mass
// matrix, or M + dt D + dt^2 K for implicit-fast, positive definite) and that qpos/qvel are
// finite. A failing instance is restored to its state before the failing step and frozen
// (status NotPositiveDefinite or NonFinite, step index recorded); the others go on. step()
// reduces the statuses and returns how many failed and the first index; the caller turns it
// into a NumericalError (check_batch_result does). set_state() on an instance clears it.
// Host state and inputs live in host mirrors; each array is copied to / from the device only
// when the other side changed it (deep_copy on demand).
// Ground contacts (opt-in, enable_ground_contacts; kernels/rigid/ground_contacts.hpp has the kernel
// side): the plane z = 0 against each model's sphere, capsule, box and cylinder shapes
// (ArticulationModel::shapes), PGS in generalised coordinates as ContactStepper does, with at
// most max_contacts contacts per instance and step (the deepest kept, the others counted).
// Mesh shapes are not supported in the kernel: skipped and counted per model
// (ground_shapes_report), or InputError at enable time with reject_unsupported. Not in the
// kernel: shape-shape contacts (self collision, between instances), joint limits, restitution,
// static colliders. Instances of models without usable shapes run rigid::step unchanged; an
// instance that finds no contact in a step gets exactly rigid::step's result.
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "backends/exec_space.hpp"
#include "kernels/rigid/ground_contacts.hpp"
#include "rigid/contacts.hpp"
#include "rigid/integrator.hpp"

namespace splatsim::rigid {

static_assert(std::is_trivially_copyable<Link>::value, "Link is mirrored into device Views");
static_assert(std::is_trivially_copyable<LinkState>::value, "LinkState lives in device Views");
static_assert(std::is_trivially_copyable<PdController>::value, "PdController lives in device Views");
static_assert(std::is_trivially_copyable<BatchShape>::value, "BatchShape lives in device Views");

enum class BatchStatus : int { Ok = 0, NotPositiveDefinite = 1, NonFinite = 2 };
const char* batch_status_name(BatchStatus s);

// How the kernel is scheduled over instances (host backends; GPUs ignore both).
enum class BatchSchedule : int { Static = 0, Dynamic = 1 };

// Where one instance lives in the batch arrays (offsets in elements of each array).
struct BatchInstance {
  int model = 0;           // index of its model in the constructor's list
  int link_off = 0;        // into links (shared with the other instances of the model)
  int dof_off = 0;         // into dof_parent (shared likewise)
  int n = 0, nq = 0, nv = 0;
  int q_off = 0;           // into qpos
  int v_off = 0;           // into qvel, tau, springref, pd
  int fext_off = 0;        // into fext (6 n doubles)
  int st_off = 0;          // into the LinkState work array (n)
  int work_off = 0;        // into the double work array (step_work_doubles + nq + nv)
  int cw_off = 0, ci_off = 0;  // into the ground-contact buffers (set by enable_ground_contacts)
  double gravity[3] = {0, 0, -9.81};
};

// Host description of a batch (no Kokkos objects), built by make_batch_layout.
struct BatchLayout {
  std::vector<Link> links;             // every model's links, concatenated
  std::vector<int> dof_parent;         // every model's dof parents, concatenated (model-local)
  std::vector<BatchInstance> instances;
  std::vector<int> first_instance;     // per model, global index of its first instance
  std::vector<std::vector<double>> qpos0;  // per model
  std::vector<double> timestep;            // per model
  std::vector<std::string> names;          // per model
  std::vector<std::vector<CollisionShape>> shapes;  // per model (ground contacts)
  std::vector<GroundPlane> ground;         // per model (friction, bitmasks)
  std::size_t nq_total = 0, nv_total = 0, fext_total = 0, st_total = 0, work_total = 0;
};

// Throws InputError if counts and models differ in length, a count is negative, or a model's
// addresses are inconsistent (finalize_addresses not run, parent after child).
BatchLayout make_batch_layout(const std::vector<const ArticulationModel*>& models, const std::vector<int>& counts);

// Host-side argument checks of ArticulationBatch (throw InputError).
[[noreturn]] void batch_bad_index(long i, long n);
void batch_check_size(const char* what, std::size_t got, int want);

// Result of ArticulationBatch::step (counts every frozen instance, also earlier ones).
struct BatchStepResult {
  int failed = 0;        // instances not Ok after the call
  int first_failed = -1; // smallest such index
  BatchStatus first_status = BatchStatus::Ok;
  long first_step = -1;  // step (counted since construction) whose evaluation failed
  bool ok() const { return failed == 0; }
};

// "rigid batch: 2 of 64 articulations failed; first: instance 11 (model 0) non-finite state
// at step 0" (empty if ok).
std::string batch_failure_message(const BatchStepResult& r, const BatchLayout& layout);
// Throws NumericalError with batch_failure_message if !r.ok().
void check_batch_result(const BatchStepResult& r, const BatchLayout& layout);

// ---------------------------------------------------------------- ground contacts (host side)
struct BatchContactParams {
  int iterations = 50;              // PGS sweeps (upper bound)
  double tolerance = 1e-10;         // stop when the largest impulse change of a sweep is below this,
  double velocity_tolerance = 1e-5; // or the largest row velocity change (m/s)
  double friction = 0.5;            // Coulomb mu where neither the shape nor the ground gives one
  double margin = 0.005;            // m: speculative contacts for gaps below this
  PositionCorrection correction = PositionCorrection::SplitImpulse;
  double erp = 0.2;                 // fraction of (depth - slop) removed per step
  double slop = 1e-4;               // m: penetration left alone
  double warm_start = 1.0;          // fraction of last step's impulses a matching contact starts from
  double warm_match = 2e-3;         // m: same link, contact point (link frame) within this
  int max_contacts = 16;            // per instance and step; more: the deepest kept, the rest counted
  bool reject_unsupported = false;  // mesh shapes: InputError at enable instead of skipping them
};
// The batch equivalent of ContactStepper's settings (same fields); InputError if p asks for
// restitution (not in the kernel). Joint limits, self collision and static colliders of p are
// not in the kernel and are ignored.
BatchContactParams batch_contact_params(const ContactParams& p);

// Per model: how many of its shapes collide with the ground in the kernel, and why the others
// do not.
struct BatchGroundShapes {
  int used = 0;            // sphere, capsule, box, cylinder on a link
  int meshes_skipped = 0;  // mesh shapes (not supported in the kernel)
  int world_fixed = 0;     // shapes on the world (link -1): never collide with the ground
  int masked = 0;          // contype/conaffinity do not meet the ground's
};

// Ground shapes of every model, concatenated (model_shapes: offset and count per model); throws
// InputError on bad parameters, a shape link out of range, or (reject_unsupported) a mesh shape.
std::vector<BatchShape> prepare_ground_shapes(const BatchLayout& layout, const BatchContactParams& p,
                                              std::vector<int>& model_shapes, std::vector<BatchGroundShapes>& report);
GroundSolverParams ground_solver_params(const BatchContactParams& p);
[[noreturn]] void batch_contacts_bad_integrator(Integrator integ);

// ---------------------------------------------------------------- kernel
template <class Space>
struct BatchStepKernel {
  using mem = typename Space::memory_space;
  Kokkos::View<const Link*, mem> links;
  Kokkos::View<const int*, mem> dof_parent;
  Kokkos::View<const BatchInstance*, mem> inst;
  Kokkos::View<double*, mem> qpos, qvel;
  Kokkos::View<const double*, mem> tau, fext, springref;
  Kokkos::View<const PdController*, mem> pd;
  Kokkos::View<LinkState*, mem> st;
  Kokkos::View<double*, mem> work;
  Kokkos::View<int*, mem> status;
  Kokkos::View<long*, mem> fail_step;
  Integrator integrator = Integrator::ImplicitFast;
  double dt = 0.002;
  bool euler_implicit_damping = false, dense = false;
  int nsteps = 1;
  long step0 = 0;
  // Ground contacts (contacts false: none, the Views below are empty).
  bool contacts = false;
  Kokkos::View<const BatchShape*, mem> shapes;
  Kokkos::View<const int*, mem> model_shapes;  // 2 per model: offset into shapes, count
  Kokkos::View<double*, mem> cwork;
  Kokkos::View<int*, mem> cint, cstat;
  GroundSolverParams gp;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, int& nfail) const {
    if (status(i) != 0) { ++nfail; return; }
    const BatchInstance& I = inst(i);
    StepConfig c;
    c.links = links.data() + I.link_off;
    c.n = I.n;
    c.nq = I.nq;
    c.nv = I.nv;
    c.gravity = V3{{I.gravity[0], I.gravity[1], I.gravity[2]}};
    c.dt = dt;
    c.integrator = integrator;
    c.euler_implicit_damping = euler_implicit_damping;
    c.dense = dense;
    c.dof_parent = dof_parent.data() + I.dof_off;
    c.tau = tau.data() + I.v_off;
    c.fext = fext.data() + I.fext_off;
    c.pd = pd.data() + I.v_off;
    c.springref = springref.data() + I.v_off;
    double* q = qpos.data() + I.q_off;
    double* v = qvel.data() + I.v_off;
    double* wbuf = work.data() + I.work_off;
    const StepWork w = carve_step_work(st.data() + I.st_off, wbuf, I.n, I.nq, I.nv);
    double* qb = wbuf + step_work_doubles(I.n, I.nq, I.nv);  // state before the step
    double* vb = qb + I.nq;
    const int ns = contacts ? model_shapes(2 * I.model + 1) : 0;
    const BatchShape* sh = ns > 0 ? shapes.data() + model_shapes(2 * I.model) : nullptr;
    GroundWork g{};
    if (ns > 0)
      g = carve_ground_work(cwork.data() + I.cw_off, cint.data() + I.ci_off, cstat.data() + kGroundStats * i, I.nv,
                            gp.max_contacts);
    for (int s = 0; s < nsteps; ++s) {
      for (int k = 0; k < I.nq; ++k) qb[k] = q[k];
      for (int k = 0; k < I.nv; ++k) vb[k] = v[k];
      int code = 0;
      const bool ok = ns > 0 ? ground_contact_step(c, sh, ns, gp, q, v, w, g) : rigid::step(c, q, v, w);
      if (!ok) {
        code = static_cast<int>(BatchStatus::NotPositiveDefinite);
      } else {
        bool finite = true;
        for (int k = 0; k < I.nq; ++k) finite = finite && kmath::isfinite(q[k]);
        for (int k = 0; k < I.nv; ++k) finite = finite && kmath::isfinite(v[k]);
        if (!finite) code = static_cast<int>(BatchStatus::NonFinite);
      }
      if (code != 0) {
        for (int k = 0; k < I.nq; ++k) q[k] = qb[k];
        for (int k = 0; k < I.nv; ++k) v[k] = vb[k];
        status(i) = code;
        fail_step(i) = step0 + s;
        ++nfail;
        return;
      }
    }
  }
};

// ---------------------------------------------------------------- host class
template <class Space = ExecSpace>
class ArticulationBatch {
 public:
  using exec_space = Space;
  using memory_space = typename Space::memory_space;
  template <class T>
  using DView = Kokkos::View<T*, memory_space>;

  // `count` copies of one model, or counts[k] copies of models[k] (instances grouped by model,
  // in this order). Initial state: each model's qpos0, zero velocity; inputs zero. dt: the
  // first model's timestep.
  ArticulationBatch(const ArticulationModel& model, int count, Integrator integrator = Integrator::ImplicitFast);
  ArticulationBatch(const std::vector<const ArticulationModel*>& models, const std::vector<int>& counts,
                    Integrator integrator = Integrator::ImplicitFast);

  // ---- settings (per batch)
  Integrator integrator = Integrator::ImplicitFast;
  double dt = 0.002;
  bool euler_implicit_damping = false;  // SemiImplicitEuler only
  bool dense = false;                   // dense LDL^T instead of the sparse LTDL
  // Host backends: dynamic scheduling in chunks of 8 instances. Every instance costs the same,
  // yet on the 2-core bench machine static halves ran ~10% slower (one core is slower or
  // disturbed and the other waits for it); dynamic chunks of 4-64 all did as well (bench/rigid_batch.cpp).
  BatchSchedule schedule = BatchSchedule::Dynamic;
  int chunk_size = 8;                   // 0: Kokkos' default; ignored on GPUs

  // ---- sizes
  int size() const { return static_cast<int>(layout_.instances.size()); }
  int nmodels() const { return static_cast<int>(layout_.first_instance.size()); }
  const BatchInstance& instance(int i) const { return layout_.instances.at(i); }
  int model_of(int i) const { return instance(i).model; }
  int first_instance(int model) const { return layout_.first_instance.at(model); }
  const BatchLayout& layout() const { return layout_; }

  // ---- state (throws InputError on a bad index or size); set_state clears a frozen status
  void set_state(int i, const std::vector<double>& qpos, const std::vector<double>& qvel);
  void get_state(int i, std::vector<double>& qpos, std::vector<double>& qvel);
  std::vector<double> qpos(int i);
  std::vector<double> qvel(int i);

  // ---- inputs, per instance (tau, springref: nv; pd: nv; fext: 6 nlinks [torque; force] per
  // link, link frame at its origin)
  void set_tau(int i, const std::vector<double>& tau);
  void set_springref(int i, const std::vector<double>& springref);
  void set_pd(int i, const std::vector<PdController>& pd);
  void set_fext(int i, const std::vector<double>& fext);
  void set_link_force(int i, int link, const double wrench[6]);  // one link's [torque; force]
  void clear_inputs();  // all inputs of all instances to zero

  // ---- stepping and failures
  BatchStepResult step(int nsteps = 1);
  BatchStatus status(int i);
  long failed_at_step(int i);  // -1 if Ok
  std::vector<int> failed_instances();
  long steps_done() const { return steps_done_; }

  // ---- device access (for device-side couplers). The accessor copies pending host changes
  // to the device first; after writing a View on the device call device_modified(which) so
  // the next host read copies it back and no stale host copy overwrites it.
  enum class Array : int { Qpos, Qvel, Tau, Fext, Springref, Pd };
  // ---- ground contacts (plane z = 0; see the header comment). enable: from each model's
  // shapes (InputError on bad parameters, or on mesh shapes with reject_unsupported); resets
  // warm starts and statistics. The integrator must be SemiImplicitEuler or ImplicitFast while
  // enabled (step() throws InputError otherwise). set_state() clears the instance's warm start.
  void enable_ground_contacts(const BatchContactParams& p = {});
  void disable_ground_contacts();
  bool ground_contacts_enabled() const { return contacts_on_; }
  const BatchContactParams& ground_contact_params() const { return cparams_; }
  const std::vector<BatchGroundShapes>& ground_shapes_report() const { return shape_report_; }  // per model
  int ground_meshes_skipped() const;           // mesh shapes skipped, all models
  int ground_contacts(int i);                  // contacts of instance i in its last step
  int ground_contact_iterations(int i);        // PGS sweeps of its last step
  long ground_contacts_dropped(int i);         // contacts over max_contacts, since enabling
  int ground_overflow_steps(int i);            // its steps that dropped some
  long ground_contacts_dropped_total();        // all instances
  // Instance i's contacts of its last step (link_a = the shape's link, link_b = -1, normal +z,
  // impulses after the velocity solve); copies that instance's buffers from the device.
  std::vector<Contact> ground_contact_list(int i);
  DView<double> device_qpos() { return qpos_.device(); }
  DView<double> device_qvel() { return qvel_.device(); }
  DView<double> device_tau() { return tau_.device(); }
  DView<double> device_fext() { return fext_.device(); }
  DView<double> device_springref() { return springref_.device(); }
  DView<PdController> device_pd() { return pd_.device(); }
  void device_modified(Array a);

 private:
  template <class T>
  struct Mirrored {
    DView<T> d;
    typename DView<T>::HostMirror h;
    bool host_newer = false, device_newer = false;
    void allocate(const char* name, std::size_t n) {
      d = DView<T>(std::string(name), n);
      h = Kokkos::create_mirror_view(d);  // the same View on host backends; zeroed either way
      device_newer = false;
      host_newer = false;
    }
    void to_device() {
      if (host_newer) Kokkos::deep_copy(d, h);
      host_newer = false;
    }
    void to_host() {
      if (device_newer) Kokkos::deep_copy(h, d);
      device_newer = false;
    }
    T* host_write() { to_host(); host_newer = true; return h.data(); }
    const T* host_read() { to_host(); return h.data(); }
    DView<T> device() { to_device(); return d; }
  };

  void init(Integrator integ);
  const BatchInstance& checked(int i) const;

  BatchLayout layout_;
  long steps_done_ = 0;
  DView<Link> links_;
  DView<int> dof_parent_;
  DView<BatchInstance> inst_;
  DView<LinkState> st_;
  DView<double> work_;
  Mirrored<double> qpos_, qvel_, tau_, fext_, springref_;
  Mirrored<PdController> pd_;
  Mirrored<int> status_;
  Mirrored<long> fail_step_;
  // Ground contacts.
  bool contacts_on_ = false;
  BatchContactParams cparams_;
  GroundSolverParams gp_;
  std::vector<BatchGroundShapes> shape_report_;
  DView<BatchShape> shapes_;
  DView<int> model_shapes_;
  DView<double> cwork_;
  DView<int> cint_;
  Mirrored<int> cstat_;
  int ground_stat(int i, int which);
};

// ---------------------------------------------------------------- implementation
template <class Space>
ArticulationBatch<Space>::ArticulationBatch(const ArticulationModel& model, int count, Integrator integ)
    : layout_(make_batch_layout({&model}, {count})) {
  init(integ);
}

template <class Space>
ArticulationBatch<Space>::ArticulationBatch(const std::vector<const ArticulationModel*>& models,
                                            const std::vector<int>& counts, Integrator integ)
    : layout_(make_batch_layout(models, counts)) {
  init(integ);
}

template <class Space>
void ArticulationBatch<Space>::init(Integrator integ) {
  integrator = integ;
  if (!layout_.timestep.empty()) dt = layout_.timestep[0];
  links_ = DView<Link>("rigid_batch_links", layout_.links.size());
  dof_parent_ = DView<int>("rigid_batch_dof_parent", layout_.dof_parent.size());
  inst_ = DView<BatchInstance>("rigid_batch_instances", layout_.instances.size());
  {
    auto h = Kokkos::create_mirror_view(links_);
    for (std::size_t k = 0; k < layout_.links.size(); ++k) h(k) = layout_.links[k];
    Kokkos::deep_copy(links_, h);
    auto hp = Kokkos::create_mirror_view(dof_parent_);
    for (std::size_t k = 0; k < layout_.dof_parent.size(); ++k) hp(k) = layout_.dof_parent[k];
    Kokkos::deep_copy(dof_parent_, hp);
    auto hi = Kokkos::create_mirror_view(inst_);
    for (std::size_t k = 0; k < layout_.instances.size(); ++k) hi(k) = layout_.instances[k];
    Kokkos::deep_copy(inst_, hi);
  }
  st_ = DView<LinkState>("rigid_batch_link_states", layout_.st_total);
  work_ = DView<double>("rigid_batch_work", layout_.work_total);
  qpos_.allocate("rigid_batch_qpos", layout_.nq_total);
  qvel_.allocate("rigid_batch_qvel", layout_.nv_total);
  tau_.allocate("rigid_batch_tau", layout_.nv_total);
  springref_.allocate("rigid_batch_springref", layout_.nv_total);
  pd_.allocate("rigid_batch_pd", layout_.nv_total);
  fext_.allocate("rigid_batch_fext", layout_.fext_total);
  status_.allocate("rigid_batch_status", layout_.instances.size());
  fail_step_.allocate("rigid_batch_fail_step", layout_.instances.size());
  double* q = qpos_.host_write();
  for (const BatchInstance& I : layout_.instances)
    for (int k = 0; k < I.nq; ++k) q[I.q_off + k] = layout_.qpos0[I.model][k];
  long* fs = fail_step_.host_write();
  for (std::size_t k = 0; k < layout_.instances.size(); ++k) fs[k] = -1;
  // Everything else starts at zero on both sides (Views are value-initialised).
}

template <class Space>
const BatchInstance& ArticulationBatch<Space>::checked(int i) const {
  if (i < 0 || i >= size()) batch_bad_index(i, size());
  return layout_.instances[i];
}

template <class Space>
void ArticulationBatch<Space>::set_state(int i, const std::vector<double>& q, const std::vector<double>& v) {
  const BatchInstance& I = checked(i);
  batch_check_size("qpos", q.size(), I.nq);
  batch_check_size("qvel", v.size(), I.nv);
  double* hq = qpos_.host_write();
  double* hv = qvel_.host_write();
  for (int k = 0; k < I.nq; ++k) hq[I.q_off + k] = q[k];
  for (int k = 0; k < I.nv; ++k) hv[I.v_off + k] = v[k];
  if (contacts_on_) cstat_.host_write()[kGroundStats * i + kStatPrevious] = 0;
  if (status_.host_read()[i] != 0) {
    status_.host_write()[i] = 0;
    fail_step_.host_write()[i] = -1;
  }
}

template <class Space>
void ArticulationBatch<Space>::get_state(int i, std::vector<double>& q, std::vector<double>& v) {
  const BatchInstance& I = checked(i);
  const double* hq = qpos_.host_read();
  const double* hv = qvel_.host_read();
  q.assign(hq + I.q_off, hq + I.q_off + I.nq);
  v.assign(hv + I.v_off, hv + I.v_off + I.nv);
}

template <class Space>
std::vector<double> ArticulationBatch<Space>::qpos(int i) {
  std::vector<double> q, v;
  get_state(i, q, v);
  return q;
}

template <class Space>
std::vector<double> ArticulationBatch<Space>::qvel(int i) {
  std::vector<double> q, v;
  get_state(i, q, v);
  return v;
}

template <class Space>
void ArticulationBatch<Space>::set_tau(int i, const std::vector<double>& x) {
  const BatchInstance& I = checked(i);
  batch_check_size("tau", x.size(), I.nv);
  double* h = tau_.host_write();
  for (int k = 0; k < I.nv; ++k) h[I.v_off + k] = x[k];
}

template <class Space>
void ArticulationBatch<Space>::set_springref(int i, const std::vector<double>& x) {
  const BatchInstance& I = checked(i);
  batch_check_size("springref", x.size(), I.nv);
  double* h = springref_.host_write();
  for (int k = 0; k < I.nv; ++k) h[I.v_off + k] = x[k];
}

template <class Space>
void ArticulationBatch<Space>::set_pd(int i, const std::vector<PdController>& x) {
  const BatchInstance& I = checked(i);
  batch_check_size("pd", x.size(), I.nv);
  PdController* h = pd_.host_write();
  for (int k = 0; k < I.nv; ++k) h[I.v_off + k] = x[k];
}

template <class Space>
void ArticulationBatch<Space>::set_fext(int i, const std::vector<double>& x) {
  const BatchInstance& I = checked(i);
  batch_check_size("fext", x.size(), 6 * I.n);
  double* h = fext_.host_write();
  for (int k = 0; k < 6 * I.n; ++k) h[I.fext_off + k] = x[k];
}

template <class Space>
void ArticulationBatch<Space>::set_link_force(int i, int link, const double wrench[6]) {
  const BatchInstance& I = checked(i);
  if (link < 0 || link >= I.n) batch_bad_index(link, I.n);
  double* h = fext_.host_write();
  for (int k = 0; k < 6; ++k) h[I.fext_off + 6 * link + k] = wrench[k];
}

template <class Space>
void ArticulationBatch<Space>::clear_inputs() {
  for (Mirrored<double>* m : {&tau_, &springref_, &fext_}) {
    m->device_newer = false;  // overwritten: no need to fetch the device copy first
    double* h = m->host_write();
    for (std::size_t k = 0; k < m->h.extent(0); ++k) h[k] = 0.0;
  }
  pd_.device_newer = false;
  PdController* h = pd_.host_write();
  for (std::size_t k = 0; k < pd_.h.extent(0); ++k) h[k] = PdController{};
}

template <class Space>
void ArticulationBatch<Space>::device_modified(Array a) {
  switch (a) {
    case Array::Qpos: qpos_.to_device(); qpos_.device_newer = true; break;
    case Array::Qvel: qvel_.to_device(); qvel_.device_newer = true; break;
    case Array::Tau: tau_.to_device(); tau_.device_newer = true; break;
    case Array::Fext: fext_.to_device(); fext_.device_newer = true; break;
    case Array::Springref: springref_.to_device(); springref_.device_newer = true; break;
    case Array::Pd: pd_.to_device(); pd_.device_newer = true; break;
  }
}

template <class Space>
BatchStepResult ArticulationBatch<Space>::step(int nsteps) {
  if (nsteps < 0) batch_bad_index(nsteps, 0);
  if (contacts_on_ && integrator != Integrator::SemiImplicitEuler && integrator != Integrator::ImplicitFast)
    batch_contacts_bad_integrator(integrator);
  BatchStepKernel<Space> k;
  k.links = links_;
  k.dof_parent = dof_parent_;
  k.inst = inst_;
  k.qpos = qpos_.device();
  k.qvel = qvel_.device();
  k.tau = tau_.device();
  k.fext = fext_.device();
  k.springref = springref_.device();
  k.pd = pd_.device();
  k.st = st_;
  k.work = work_;
  k.status = status_.device();
  k.fail_step = fail_step_.device();
  k.integrator = integrator;
  k.dt = dt;
  k.euler_implicit_damping = euler_implicit_damping;
  k.dense = dense;
  k.nsteps = nsteps;
  k.step0 = steps_done_;
  if (contacts_on_) {
    k.contacts = true;
    k.shapes = shapes_;
    k.model_shapes = model_shapes_;
    k.cwork = cwork_;
    k.cint = cint_;
    k.cstat = cstat_.device();
    k.gp = gp_;
  }
  int nfail = 0;
  const int n = size();
  constexpr bool host = Kokkos::SpaceAccessibility<Kokkos::HostSpace, memory_space>::accessible;
  const int chunk = host ? chunk_size : 0;
  if (n > 0) {
    if (schedule == BatchSchedule::Dynamic) {
      Kokkos::RangePolicy<Space, Kokkos::Schedule<Kokkos::Dynamic>> p(Space(), 0, n);
      if (chunk > 0) p.set_chunk_size(chunk);
      Kokkos::parallel_reduce("rigid_batch_step", p, k, Kokkos::Sum<int>(nfail));
    } else {
      Kokkos::RangePolicy<Space, Kokkos::Schedule<Kokkos::Static>> p(Space(), 0, n);
      if (chunk > 0) p.set_chunk_size(chunk);
      Kokkos::parallel_reduce("rigid_batch_step", p, k, Kokkos::Sum<int>(nfail));
    }
  }
  steps_done_ += nsteps;
  qpos_.device_newer = qvel_.device_newer = true;
  if (contacts_on_) cstat_.device_newer = true;
  BatchStepResult r;
  r.failed = nfail;
  if (nfail > 0) {
    status_.device_newer = fail_step_.device_newer = true;
    const int* s = status_.host_read();
    const long* f = fail_step_.host_read();
    for (int i = 0; i < n; ++i)
      if (s[i] != 0) {
        r.first_failed = i;
        r.first_status = static_cast<BatchStatus>(s[i]);
        r.first_step = f[i];
        break;
      }
  }
  return r;
}

template <class Space>
BatchStatus ArticulationBatch<Space>::status(int i) {
  checked(i);
  return static_cast<BatchStatus>(status_.host_read()[i]);
}

template <class Space>
long ArticulationBatch<Space>::failed_at_step(int i) {
  checked(i);
  return fail_step_.host_read()[i];
}

template <class Space>
std::vector<int> ArticulationBatch<Space>::failed_instances() {
  const int* s = status_.host_read();
  std::vector<int> out;
  for (int i = 0; i < size(); ++i)
    if (s[i] != 0) out.push_back(i);
  return out;
}

template <class Space>
void ArticulationBatch<Space>::enable_ground_contacts(const BatchContactParams& p) {
  std::vector<int> ms;
  std::vector<BatchGroundShapes> report;
  const std::vector<BatchShape> sh = prepare_ground_shapes(layout_, p, ms, report);  // validates p
  cparams_ = p;
  gp_ = ground_solver_params(p);
  shape_report_ = report;
  std::size_t cw = 0, ci = 0;
  for (BatchInstance& I : layout_.instances) {
    I.cw_off = I.ci_off = 0;
    if (ms[2 * I.model + 1] == 0) continue;
    I.cw_off = static_cast<int>(cw);
    I.ci_off = static_cast<int>(ci);
    cw += (ground_work_doubles(I.nv, p.max_contacts) + 7) / 8 * 8;  // 64-byte lines, as the other slices
    ci += (ground_work_ints(I.nv, p.max_contacts) + 15) / 16 * 16;
  }
  if (cw > 2147483647 || ci > 2147483647) batch_bad_index(static_cast<long>(cw), 2147483647);
  auto hi = Kokkos::create_mirror_view(inst_);
  for (std::size_t k = 0; k < layout_.instances.size(); ++k) hi(k) = layout_.instances[k];
  Kokkos::deep_copy(inst_, hi);
  shapes_ = DView<BatchShape>("rigid_batch_ground_shapes", sh.size());
  auto hs = Kokkos::create_mirror_view(shapes_);
  for (std::size_t k = 0; k < sh.size(); ++k) hs(k) = sh[k];
  Kokkos::deep_copy(shapes_, hs);
  model_shapes_ = DView<int>("rigid_batch_ground_model_shapes", ms.size());
  auto hm = Kokkos::create_mirror_view(model_shapes_);
  for (std::size_t k = 0; k < ms.size(); ++k) hm(k) = ms[k];
  Kokkos::deep_copy(model_shapes_, hm);
  cwork_ = DView<double>("rigid_batch_ground_work", cw);
  cint_ = DView<int>("rigid_batch_ground_ints", ci);
  cstat_.allocate("rigid_batch_ground_stats", kGroundStats * layout_.instances.size());
  contacts_on_ = true;
}

template <class Space>
void ArticulationBatch<Space>::disable_ground_contacts() {
  contacts_on_ = false;
  shape_report_.clear();
  shapes_ = DView<BatchShape>();
  model_shapes_ = DView<int>();
  cwork_ = DView<double>();
  cint_ = DView<int>();
  cstat_.allocate("rigid_batch_ground_stats", 0);
}

template <class Space>
int ArticulationBatch<Space>::ground_meshes_skipped() const {
  int n = 0;
  for (const BatchGroundShapes& r : shape_report_) n += r.meshes_skipped;
  return n;
}

template <class Space>
int ArticulationBatch<Space>::ground_stat(int i, int which) {
  checked(i);
  if (!contacts_on_) return 0;
  return cstat_.host_read()[kGroundStats * i + which];
}

template <class Space>
int ArticulationBatch<Space>::ground_contacts(int i) { return ground_stat(i, kStatContacts); }
template <class Space>
int ArticulationBatch<Space>::ground_contact_iterations(int i) { return ground_stat(i, kStatIterations); }
template <class Space>
long ArticulationBatch<Space>::ground_contacts_dropped(int i) { return ground_stat(i, kStatDropped); }
template <class Space>
int ArticulationBatch<Space>::ground_overflow_steps(int i) { return ground_stat(i, kStatOverflowSteps); }

template <class Space>
long ArticulationBatch<Space>::ground_contacts_dropped_total() {
  long n = 0;
  for (int i = 0; i < size(); ++i) n += ground_contacts_dropped(i);
  return n;
}

template <class Space>
std::vector<Contact> ArticulationBatch<Space>::ground_contact_list(int i) {
  const BatchInstance& I = checked(i);
  std::vector<Contact> out;
  const int nc = ground_contacts(i);
  if (nc == 0) return out;
  const int C = gp_.max_contacts;
  const std::pair<std::size_t, std::size_t> dr(I.cw_off, I.cw_off + ground_work_doubles(I.nv, C));
  const std::pair<std::size_t, std::size_t> ir(I.ci_off, I.ci_off + ground_work_ints(I.nv, C));
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), Kokkos::subview(cwork_, dr));
  auto hi = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), Kokkos::subview(cint_, ir));
  const GroundWork g = carve_ground_work(hw.data(), hi.data(), nullptr, I.nv, C);
  for (int k = 0; k < nc; ++k) {
    Contact c;
    c.link_a = g.link[k];
    c.link_b = -1;
    c.point = V3{{g.pt[3 * k], g.pt[3 * k + 1], g.pt[3 * k + 2]}};
    c.normal = V3{{0, 0, 1}};
    c.depth = g.depth[k];
    c.friction = g.mu[k];
    for (int e = 0; e < 3; ++e) c.impulse[e] = g.prev_imp[3 * k + e];
    out.push_back(c);
  }
  return out;
}

extern template class ArticulationBatch<ExecSpace>;

}  // namespace splatsim::rigid
