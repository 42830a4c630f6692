#pragma once
// The run loop on one execution space, with its outputs. Included by the
// per-backend translation units; the physics does not depend on the backend.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "analysis/bending_analysis.hpp"
#include "analysis/ring_analysis.hpp"
#include "analysis/bundle_series.hpp"
#include "analysis/tension_analysis.hpp"
#include "analysis/vibration_report.hpp"
#include "io/checkpoint_file.hpp"
#include "io/frame.hpp"
#include "io/h5md_writer.hpp"
#include "io/lammps_dump.hpp"
#include "io/output_folder.hpp"
#include "io/thermo_log.hpp"
#include "io/xdmf_writer.hpp"
#include "run/device_info.hpp"
#include "run/interrupt.hpp"
#include "run/run_environment.hpp"
#include "run/run_loop.hpp"
#include "run/run_writers.hpp"
#include "run/runner.hpp"
#include "run/simulation.hpp"

namespace cntdem {

namespace fs = std::filesystem;

// Creates the output folder and proves it usable (writable, not locked by a
// running run, no planted links) before any work is done.
inline void prepare_out_dir(const std::string& dir) { io::OutputFolder check(dir, run_output_files()); }

// Nothing a previous run wrote is lost: when `dir` holds a run (its run.json)
// the run's files move into dir/previous.N (the first free N) before a new
// run writes there; with `overwrite` they are deleted instead. Called after
// every check of the scene, checkpoint and folder has passed. Returns the
// folder they went to, or "" when there was nothing to keep.
inline std::string keep_previous_run(const std::string& dir, bool overwrite) {
  std::error_code ec;
  auto present = [&](const fs::path& p) { return fs::symlink_status(p, ec).type() != fs::file_type::not_found; };
  if (!present(fs::path(dir) / "run.json")) return "";  // files without a run record are not a run
  std::vector<fs::path> found;
  for (const auto& f : run_output_files())
    if (present(fs::path(dir) / f)) found.push_back(fs::path(dir) / f);
  if (found.empty()) return "";
  if (overwrite) {
    for (const auto& f : found)
      if (!fs::remove(f, ec) && ec)
        throw std::runtime_error("output folder '" + dir + "': cannot remove " + f.string() + ": " + ec.message());
    return "";
  }
  fs::path keep;
  for (int n = 1;; ++n) {
    keep = fs::path(dir) / ("previous." + std::to_string(n));
    if (!present(keep)) break;
    if (n > 100000) throw std::runtime_error("output folder '" + dir + "': too many previous.N folders");
  }
  fs::create_directory(keep, ec);
  if (ec)
    throw std::runtime_error("output folder '" + dir + "': cannot create " + keep.string() +
                             " to keep the previous run: " + ec.message());
  for (const auto& f : found) {
    fs::rename(f, keep / f.filename(), ec);
    if (ec)
      throw std::runtime_error("output folder '" + dir + "': cannot move " + f.string() + " into " + keep.string() +
                               ": " + ec.message());
  }
  return keep.string();
}

// A checkpoint continues only the scene it was made for; names the first
// line that differs.
inline void check_checkpoint_scene(const io::CheckpointData& c, const Scene& scene, const std::string& file) {
  if (c.scene_text == scene.text) return;
  std::istringstream a(c.scene_text), b(scene.text);
  std::string la, lb;
  int line = 0;
  for (;;) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    ++line;
    if (!ga) la = "<end of file>";
    if (!gb) lb = "<end of file>";
    if (la != lb || (!ga && !gb)) break;
  }
  throw io::CheckpointError(
      file, "was written for another scene (scene hash " + io::scene_hash(c.scene_text) + ", " + scene.source +
                " has " + io::scene_hash(scene.text) + "): line " + std::to_string(line) +
                " differs: the checkpoint's scene has '" + la + "', " + scene.source + " has '" + lb +
                "'. Restart with the scene stored in the checkpoint: cntdem run --restart " + file);
}

// Everything written during a run; each writer flushes as it goes so an
// interrupted run leaves readable files.
struct RunOutputs {
  std::unique_ptr<io::OutputFolder> folder;  // locked for the run; every file is created through it
  io::StaticData statics;
  std::vector<std::unique_ptr<RunWriter>> writers;
  bool wants_frames() const {
    for (const auto& w : writers)
      if (w->wants_frames()) return true;
    return false;
  }
  // Every writer, the later ones even when an earlier one fails; the first failure is rethrown.
  void finish() {
    std::exception_ptr first;
    for (auto& w : writers) {
      try {
        w->finish();
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    }
    if (first) std::rethrow_exception(first);
  }
};

// The energies are the pipeline's, each named by its effect's schema.
inline nlohmann::json thermo_json(const Thermo& t) {
  nlohmann::json j = {{"step", t.step}, {"time_ps", t.time}};
  for (const auto& [name, e] : t.energies) j[name + "_energy_eV"] = e;
  for (const auto& x : t.extras) j[x.name + "_" + x.unit] = x.value;
  j["kinetic_energy_eV"] = t.kinetic();
  j["total_energy_eV"] = t.total();
  j["max_residual_force_eV_per_A"] = t.obs.max_residual_force;
  j["rms_residual_force_eV_per_A"] = t.obs.rms_residual_force;
  j["max_residual_torque_eV"] = t.obs.max_residual_torque;
  return j;
}

// Tip response of tube 0 (clamped at one end, loaded at the last element in
// the last stage) against beam theory: F L/(E A), F L^3/(3 E I) + F L/(G A),
// M L/(G J).
inline nlohmann::json beam_analysis(const Scene& scene, const HostSystem& host, const HostState& hs) {
  const TubeLayout& t = host.tubes.at(0);
  const TubeParams& p = host.types.at(t.type);
  const int tip = t.first + t.count - 1;
  const double L = (t.count - 1) * p.spacing;
  const double d[3] = {t.direction[0], t.direction[1], t.direction[2]};
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0};
  for (const auto& a : scene.stages.back().actions) {
    const GroupSpec* g = action_info(a.type).load ? scene.group(a.group) : nullptr;
    if (!g || g->tube != 0 || g->last != t.count - 1 || g->first != g->last) continue;
    for (int c = 0; c < 3; ++c) (a.type == ActionType::Force ? F : M)[c] += a.value[c];
  }
  double u[3], Fa = 0, Ma = 0;
  for (int c = 0; c < 3; ++c) {
    u[c] = hs.x[3 * tip + c] - host.x[3 * tip + c];
    Fa += F[c] * d[c];
    Ma += M[c] * d[c];
  }
  double ua = 0;
  for (int c = 0; c < 3; ++c) ua += u[c] * d[c];
  double ut2 = 0, Ft2 = 0;
  for (int c = 0; c < 3; ++c) {
    ut2 += (u[c] - ua * d[c]) * (u[c] - ua * d[c]);
    Ft2 += (F[c] - Fa * d[c]) * (F[c] - Fa * d[c]);
  }
  // twist: rotation of the tip relative to its initial orientation, about the axis
  const Quat<double> q1{hs.q[4 * tip], hs.q[4 * tip + 1], hs.q[4 * tip + 2], hs.q[4 * tip + 3]};
  const Quat<double> q0{host.q[4 * tip], host.q[4 * tip + 1], host.q[4 * tip + 2], host.q[4 * tip + 3]};
  const Vec3<double> rot = rotation_vector(q1 * conj(q0));
  const double twist = rot.x * d[0] + rot.y * d[1] + rot.z * d[2];
  return {{"type", "beam"},
          {"length_A", L},
          {"axial_displacement_A", ua},
          {"axial_theory_A", Fa * L / (p.youngs * p.area)},
          {"transverse_displacement_A", std::sqrt(ut2)},
          {"transverse_theory_euler_bernoulli_A", std::sqrt(Ft2) * L * L * L / (3 * p.youngs * p.bend_inertia)},
          {"transverse_theory_timoshenko_A",
           std::sqrt(Ft2) * (L * L * L / (3 * p.youngs * p.bend_inertia) + L / (p.shear * p.area))},
          {"twist_rad", twist},
          {"twist_theory_rad", Ma * L / (p.shear * p.polar_inertia)}};
}

// The box of the outputs: the scene's (or generator's) box with its periodic
// directions, else the bounding box of the elements.
inline void set_output_box(io::StaticData& st, const HostSystem& host) {
  if (host.box.given) {
    for (int d = 0; d < 3; ++d) {
      st.box_lo[d] = host.box.lo[d];
      st.box_hi[d] = host.box.hi[d];
      st.periodic[d] = host.box.periodic[d];
    }
    return;
  }
  for (int d = 0; d < 3; ++d) {
    st.box_lo[d] = 1e300;
    st.box_hi[d] = -1e300;
  }
  for (int i = 0; i < host.n; ++i)
    for (int d = 0; d < 3; ++d) {
      st.box_lo[d] = std::min(st.box_lo[d], host.x[3 * i + d] - host.radius[i]);
      st.box_hi[d] = std::max(st.box_hi[d], host.x[3 * i + d] + host.radius[i]);
    }
}

// The box and the generator, for the run record.
inline void record_box_and_generator(nlohmann::json& rec, const Scene& scene, const HostSystem& host) {
  if (!scene.overrides.empty()) rec["overrides"] = scene.overrides;
  if (host.box.given) rec["box"] = {{"lo_A", host.box.lo}, {"hi_A", host.box.hi}, {"periodic", host.box.periodic}};
  const GeneratorReport& g = host.generated;
  if (!g.type.empty())
    rec["generator"] = {{"type", g.type},
                        {"requested_elements", g.requested},
                        {"elements", g.elements},
                        {"tubes", g.tubes},
                        {"tube_elements", g.tube_elements},
                        {"seed", g.seed},
                        {"seconds", g.seconds},
                        {"notes", g.notes}};
}

template <class ExecSpace>
nlohmann::json run_on(const Scene& scene, const RunOptions& opts, const std::string& backend) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const HostSystem host = build_system(scene);
  Simulation<ExecSpace> sim(scene, host);
  sim.validate_protocol();
  // A restart reads and checks its checkpoint before anything is written.
  std::optional<io::CheckpointData> ck;
  if (!opts.restart.empty()) {
    ck = io::read_checkpoint(opts.restart);
    check_checkpoint_scene(*ck, scene, opts.restart);
    sim.restore(*ck, opts.restart);
  }
  nlohmann::json stages = nlohmann::json::array();
  if (ck) {
    try {
      stages = nlohmann::json::parse(ck->history);
    } catch (const std::exception& e) {
      throw io::CheckpointError(opts.restart, std::string("its run history is not valid JSON: ") + e.what());
    }
    if (!stages.is_array()) throw io::CheckpointError(opts.restart, "its run history is not a list of stages");
  }
  if (opts.fault.armed()) sim.inject_fault(opts.fault);

  nlohmann::json rec;
  rec["program"] = {
      {"name", "cntdem"}, {"version", program_version()}, {"git_hash", git_hash()}, {"cpu_tuning", cpu_tuning()}};
  rec["started"] = now_iso8601();
  rec["scene"] = {{"name", scene.name}, {"source", scene.source}};
  rec["backend"] = backend;
  rec["threads"] = ExecSpace().concurrency();
  rec["kokkos_version"] = std::to_string(KOKKOS_VERSION / 10000) + "." + std::to_string(KOKKOS_VERSION / 100 % 100) +
                          "." + std::to_string(KOKKOS_VERSION % 100);
  describe_device(rec, backend);  // CPU model, or the GPU (name, compute capability, memory)
  rec["elements"] = host.n;
  rec["bonds"] = host.bonds.size();
  rec["dt_ps"] = sim.dt();
  rec["dt_critical_ps"] = critical_time_step(host, scene);
  rec["pipeline"] = sim.pipeline();
  rec["force_precision"] = name_of(scene.precision.forces);  // [precision] forces: double | mixed
  // the model as run: the [model] preset and the knobs' values after the scene's own keys
  rec["model"] = {{"preset", scene.model},
                  {"bonds.formulation", name_of(scene.bonds.formulation)},
                  {"vdw.rule", name_of(scene.vdw.rule)},
                  {"vdw.energy", name_of(scene.vdw.energy)},
                  {"vdw.cutoff", name_of(scene.vdw.cutoff)},
                  {"time.integrator", name_of(scene.time.integrator)},
                  {"time.safety", scene.time.dt > 0 ? nlohmann::json(nullptr) : nlohmann::json(scene.time.safety)},
                  {"precision.forces", name_of(scene.precision.forces)}};
  record_box_and_generator(rec, scene, host);
  rec["status"] = "running";
  if (ck)
    rec["restarted_from"] = {{"checkpoint", opts.restart},
                             {"step", ck->step},
                             {"created", ck->created},
                             {"git_hash", ck->git_hash},
                             {"program_version", ck->program_version}};

  const LoopSchedule sched = [&] {
    LoopSchedule l = LoopSchedule::of(scene, opts.outputs, opts.checkpoint_every);
    l.restart_step = ck ? ck->step : -1;
    l.interrupt_at_step = opts.interrupt_at_step;
    return l;
  }();
  const long total_steps = sched.total_steps;
  const bool checkpoints = sched.checkpoints;
  const long checkpoint_every = sched.checkpoint_every;

  RunOutputs out;
  const std::string dir = opts.out_dir;
  auto write_record = [&]() {
    if (out.folder) out.folder->write_atomically("run.json", rec.dump(2) + "\n");
  };

  if (opts.outputs) out.folder = std::make_unique<io::OutputFolder>(dir, run_output_files());
  if (opts.outputs) try {
      // a restart from this very folder: its checkpoint is about to be kept or replaced
      std::error_code same_ec;
      const bool restart_here = ck && fs::equivalent(opts.restart, fs::path(dir) / "checkpoint.h5", same_ec);
      const std::string kept = keep_previous_run(dir, opts.overwrite);
      if (!kept.empty()) {
        rec["previous_run_kept_in"] = kept;
        if (!opts.quiet) std::printf("the previous run in %s was moved to %s\n", dir.c_str(), kept.c_str());
      }
      if (restart_here) {
        rec["restarted_from"]["checkpoint"] =
            kept.empty() ? opts.restart + " (since replaced by this run's checkpoints)" : kept + "/checkpoint.h5";
      }
      out.folder->write_atomically("scene.toml", scene.text);
      {
        // the Kokkos build and runtime configuration, for the record
        std::ostringstream f;
        Kokkos::print_configuration(f, true);
        out.folder->write_atomically("kokkos_configuration.txt", f.str());
      }
      auto& st = out.statics;
      st.n = host.n;
      st.id.resize(host.n);
      for (int i = 0; i < host.n; ++i) st.id[i] = i;
      st.tube = host.tube;
      st.radius = host.radius;
      st.tube_radius = host.tube_radius;
      for (const auto& b : host.bonds) st.bonds.push_back({b[0], b[1]});
      st.bonds_change = scene.has("fracture") && !host.bonds.empty();
      st.scene_text = scene.text;
      st.scene_name = scene.name;
      st.program_version = program_version();
      st.git_hash = git_hash();
      set_output_box(st, host);
      if (scene.output.h5md) out.writers.push_back(std::make_unique<H5mdRunWriter>(*out.folder, st));
      if (scene.output.dump) out.writers.push_back(std::make_unique<DumpRunWriter>(*out.folder, st));
      Thermo layout = sim.thermo_layout();
      if (scene.analysis == Analysis::Bundles)  // the bundle statistics, sampled at each thermo row
        for (const auto& name : BundleSeries::column_names()) layout.extras.push_back({name, "1", 0.0});
      out.writers.push_back(std::make_unique<ThermoRunWriter>(*out.folder, layout));
      write_record();
    } catch (const std::exception& e) {
      // the record says why the run never started, in the room kept for it
      out.folder->release_reserve();
      rec["status"] = std::string("failed: ") + e.what() + " (while creating the outputs, before step " +
                      std::to_string(sim.step_count()) + ")";
      try {
        write_record();
      } catch (const std::exception&) {
      }
      throw;
    }

  auto last_print = clock::now() - std::chrono::hours(1);
  auto progress = [&](const Thermo& t, const std::string& stage, bool force_print) {
    if (opts.quiet) return;
    const auto now = clock::now();
    if (!force_print && now - last_print < std::chrono::seconds(2)) return;
    last_print = now;
    const double el = std::chrono::duration<double>(now - t_start).count();
    const double frac = static_cast<double>(t.step) / std::max(1L, total_steps);
    const double eta = frac > 0 ? el * (1 - frac) / frac : 0;
    std::string energies;
    char buf[64];
    for (const auto& [name, e] : t.energies) {
      std::snprintf(buf, sizeof buf, "  E_%s=%12.5e", name.c_str(), e);
      energies += buf;
    }
    std::printf("[%-8s] step %9ld/%ld  t=%10.2f ps%s  E_kin=%11.4e eV  Fmax=%9.3e eV/A  elapsed %5.0fs  ETA<=%5.0fs\n",
                stage.c_str(), t.step, total_steps, t.time, energies.c_str(), t.kinetic(), t.obs.max_residual_force, el,
                eta);
    std::fflush(stdout);
  };

  auto save_checkpoint = [&](io::CheckpointData d, const RunBookmark& mark, const nlohmann::json& history) {
    d.program_version = program_version();
    d.git_hash = git_hash();
    d.created = now_iso8601();
    d.last_frame_step = mark.last_frame_step;
    nlohmann::json hist = nlohmann::json::array();
    for (std::size_t i = 0; i < mark.stages_done && i < history.size(); ++i) hist.push_back(history[i]);
    d.history = hist.dump();
    io::write_checkpoint(dir + "/checkpoint.h5", d);
    rec["checkpoint"] = {{"file", "checkpoint.h5"}, {"step", d.step}, {"every", checkpoint_every}};
  };

  // What the run writes and shows, as the loop's observers.
  struct Observer final : RunObserver<ExecSpace> {
    RunOutputs& out;
    std::function<void(const Thermo&, const std::string&, bool)> progress;
    std::function<void(const io::CheckpointData&, const RunBookmark&, const nlohmann::json&)> save;
    std::optional<TipSeries>* tips = nullptr;
    std::optional<BendingSeries>* bends = nullptr;
    std::optional<TensionSeries>* tension = nullptr;
    std::optional<BundleSeries>* bundles = nullptr;
    const Scene* scene = nullptr;
    const HostSystem* host = nullptr;
    bool quiet = false;
    Observer(RunOutputs& o) : out(o) {}
    bool wants_frames() const override { return out.wants_frames(); }
    void frame(const Simulation<ExecSpace>& sim) override {
      const HostState hs = sim.download();
      io::Frame fr;
      fr.step = sim.step_count();
      fr.time = sim.time();
      fr.position = hs.x.data();
      fr.velocity = hs.v.data();
      fr.orientation = hs.q.data();
      fr.angular_velocity = hs.omega.data();
      fr.force = hs.force.data();
      std::vector<int> intact;
      if (out.statics.bonds_change) {  // the connectivity as it is now
        auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.state().bond_intact);
        intact.assign(m.data(), m.data() + m.extent(0));
        fr.bond_intact = intact.data();
      }
      fr.box_length = sim.state().box.length;
      for (auto& w : out.writers) w->frame(fr);
    }
    void check(const Simulation<ExecSpace>& sim, const Thermo& t, const LoopCheck& c) override {
      if (c.log) thermo_row(sim, t);
      progress(t, c.stage->name, c.urgent);
      if (*tips && c.last_stage)
        (*tips)->add(sim.time(), sim.download().x);      // sampled at every check of the last stage
      if (*tension && sim.protocol_box_deformation()) {  // at every check of a deforming stage
        const int a = (*tension)->axis();
        double L = 0, sigma = 0;
        for (const auto& x : t.extras) {
          if (x.name == std::string("box_") + "xyz"[a]) L = x.value;
          if (x.name == std::string("stress_") + "xyz"[a] + "xyz"[a]) sigma = x.value;
        }
        (*tension)->add(t.step, L, sigma);
      }
      if (*bends) {  // sampled at every check of every stage
        const TubeLayout& t = host->tubes.at(0);
        (*bends)->add(sim.step_count(), end_moment(*scene, *host, *c.stage, c.k),
                      chain_curvature(sim.download().x, t.first, t.count));
      }
    }
    void checkpoint(const io::CheckpointData& d, const RunBookmark& mark, const nlohmann::json& history) override {
      save(d, mark, history);
    }
    void note(const std::string& text) override {
      for (auto& w : out.writers) w->note(text);
      if (!quiet) std::printf("%s\n", text.c_str());
    }
    void final_thermo(const Simulation<ExecSpace>& sim, const Thermo& t) override { thermo_row(sim, t); }
    // A thermo row, with the network's bundle statistics now when the scene asks for them.
    void thermo_row(const Simulation<ExecSpace>& sim, const Thermo& t) {
      if (!*bundles) {
        for (auto& w : out.writers) w->thermo(t);
        return;
      }
      const double* L = sim.state().box.length;
      (*bundles)->add(sim.step_count(), sim.time(), sim.download().x, {L[0], L[1], L[2]});
      Thermo row = t;
      for (const auto& [name, value] : (*bundles)->columns()) row.extras.push_back({name, "1", value});
      for (auto& w : out.writers) w->thermo(row);
    }
  };
  auto tip_series = vibration_series_for(scene, host);
  Observer observer(out);
  observer.progress = progress;
  observer.save = save_checkpoint;
  observer.tips = &tip_series;
  auto bend_series = bending_series_for(scene, host);
  observer.bends = &bend_series;
  auto tension_series = tension_series_for(scene);
  observer.tension = &tension_series;
  auto bundle_series = bundle_series_for(scene, host);
  observer.bundles = &bundle_series;
  observer.scene = &scene;
  observer.host = &host;
  observer.quiet = opts.quiet;

  InterruptScope interrupts;  // SIGINT/SIGTERM/SIGHUP end the loop after the current step
  sim.set_profiling(opts.profile || scene.output.profile);
  RunLoop<ExecSpace> loop(sim, sched, ck ? &*ck : nullptr, stages);
  loop.observe(observer);
  Thermo last;
  int stop_signal = 0;
  double loop_seconds = 0, output_seconds = 0;
  try {
    loop.run();
    stages = loop.stages();
    last = loop.last();
    stop_signal = loop.stop_signal();
    loop_seconds = loop.loop_seconds();
    output_seconds = loop.output_seconds();
    progress(last, stop_signal ? "stopped" : "done", true);
    out.finish();
  } catch (const std::exception& e) {
    stages = loop.stages();
    // a full disk: the room set aside at the start is for this record
    if (out.folder) out.folder->release_reserve();
    try {
      out.finish();                    // every file up to date, as far as it can be
    } catch (const std::exception&) {  // the failure itself, most likely; already reported
    }
    const long detected = sim.step_count();
    std::string why = e.what();
    nlohmann::json failure = {{"detected_at_step", detected}, {"message", e.what()}};
    // keep the last good state
    std::string kept;
    if (checkpoints && sim.has_good_state()) {
      try {
        save_checkpoint(sim.good_checkpoint(), loop.good_mark(), stages);
        failure["checkpoint_step"] = sim.good_step();
        kept = "; the last good state (step " + std::to_string(sim.good_step()) + ") is in " + dir + "/checkpoint.h5";
      } catch (const std::exception& ce) {
        failure["checkpoint_error"] = ce.what();
        // say what the folder does hold
        kept = rec.contains("checkpoint")
                   ? "; the last good state could not be saved, the last checkpoint written (step " +
                         std::to_string(rec["checkpoint"]["step"].get<long>()) + ") is in " + dir + "/checkpoint.h5"
                   : "; no checkpoint could be written";
      }
    }
    // where a non-finite value came from: replay from the last good state
    const auto* nf = dynamic_cast<const NonFiniteError*>(&e);
    int element = nf ? nf->element() : -1;
    if (loop.in_physics()) {
      const auto origin = sim.trace_non_finite(detected);
      if (origin.found) {
        element = origin.element;
        failure["origin"] = {{"step", origin.step},
                             {"element", origin.element},
                             {"tube", host.tube[origin.element]},
                             {"index", host.index[origin.element]},
                             {"effect", origin.effect},
                             {"what", origin.what},
                             {"replayed_from_step", origin.replayed_from}};
        why += "; first " + origin.what + " at step " + std::to_string(origin.step) + " in element " +
               std::to_string(origin.element) + " (tube " + std::to_string(host.tube[origin.element]) + ", index " +
               std::to_string(host.index[origin.element]) + "), produced by effect '" + origin.effect +
               "' (replayed from step " + std::to_string(origin.replayed_from) + ")";
      } else if (!origin.error.empty()) {
        failure["origin"] = {{"step", origin.step},
                             {"effect", origin.effect},
                             {"error", origin.error},
                             {"replayed_from_step", origin.replayed_from}};
      }
    }
    why += kept;
    rec["status"] = std::string("failed: ") + why;
    rec["stages"] = stages;
    rec["failed_at_step"] = detected;
    rec["failure"] = failure;
    const auto* ie = dynamic_cast<const InstabilityError*>(&e);
    if (ie && element < 0) element = ie->element();
    if (element >= 0) rec["failed_element"] = element;
    try {
      write_record();
    } catch (const std::exception& we) {
      std::fprintf(stderr,
                   "cntdem: cannot write the run record: %s; %s/run.json still holds the record of the run's start\n",
                   we.what(), dir.c_str());
    }
    // the same kind of error, with what the trap found and where the last good state is
    if (nf) throw NonFiniteError(element, detected, why);
    if (ie) throw InstabilityError(ie->element(), ie->step(), why);
    if (why == e.what() || dynamic_cast<const SceneError*>(&e) || dynamic_cast<const io::CheckpointError*>(&e)) throw;
    throw std::runtime_error(why);
  }
  const double wall = std::chrono::duration<double>(clock::now() - t_start).count();

  rec["stages"] = stages;
  rec["steps"] = sim.step_count();
  rec["simulated_time_ps"] = sim.time();
  rec["wall_time_s"] = wall;
  // loop_time_s: the step loop without its outputs (and without the final
  // state's forces); a profile fences every kernel group, which slows it.
  rec["loop_time_s"] = loop_seconds;
  rec["output_time_s"] = output_seconds;
  rec["profiled"] = sim.timers().profiling();
  const long steps_here = sim.step_count() - (ck ? ck->step : 0);  // a restarted run times only its own steps
  rec["steps_this_run"] = steps_here;
  rec["element_steps_per_s"] = loop_seconds > 0 ? static_cast<double>(host.n) * steps_here / loop_seconds : 0.0;
  if (sim.timers().profiling()) {
    const double kernel = sim.timers().total();
    rec["kernel_time_s"] = kernel;
    nlohmann::json kernels = nlohmann::json::object();
    for (const auto& [label, e] : sim.timers().entries())
      kernels[label] = {{"seconds", e.seconds}, {"calls", e.calls}, {"share", kernel > 0 ? e.seconds / kernel : 0.0}};
    rec["kernels"] = kernels;
  } else {
    rec["kernel_time_s"] = loop_seconds;  // the same measure, for records that read this key
  }
  for (const auto* st : sim.force_stages()) st->record(rec);
  rec["final"] = thermo_json(last);
  if (tension_series) rec["tension"] = tension_series->record();

  const HostState hs = sim.download();
  if (stop_signal) {
    // an interrupted run is not analysed: its state is some step of a stage
  } else if (scene.analysis == Analysis::Ring) {
    const TubeLayout& t = host.tubes.at(0);
    const RingAnalysis r = analyze_ring(hs.x, t.first, t.count, host.types.at(t.type).spacing, hs.vdw_choice_count);
    // Numbers of a ring only for a ring: a closed loop close to a circle.
    std::string not_a_ring;
    char why[256];
    if (!r.closed) {
      std::snprintf(
          why, sizeof why,
          "the tube is not a closed loop (it turns %.3g rad about the fitted centre, a ring needs more than 2 pi = "
          "6.283, with its overlapping ends in vdW contact)",
          r.turning_angle);
      not_a_ring = why;
    } else if (!(r.fit_rms <= 0.1 * r.radius && r.out_of_plane_rms <= 0.1 * r.radius)) {
      std::snprintf(
          why, sizeof why,
          "the loop is far from a circle (rms distance from the fitted circle %.3g nm, out of its plane %.3g nm, "
          "against 10%% of the radius %.3g nm)",
          r.fit_rms / 10, r.out_of_plane_rms / 10, r.radius / 10);
      not_a_ring = why;
    }
    if (!not_a_ring.empty())
      rec["analysis"] = {{"type", "ring"},
                         {"applies", false},
                         {"reason", not_a_ring},
                         {"closed", r.closed},
                         {"turning_angle_rad", r.turning_angle},
                         {"circle_fit_rms_nm", r.fit_rms / 10},
                         {"out_of_plane_rms_nm", r.out_of_plane_rms / 10}};
    else
      rec["analysis"] = {{"type", "ring"},
                         {"applies", true},
                         {"closed", r.closed},
                         {"radius_nm", r.radius / 10},
                         {"curvature_per_nm", r.curvature * 10},
                         {"max_local_curvature_per_nm", r.max_local_curvature * 10},
                         {"overlap_length_nm", r.overlap_length / 10},
                         {"contact_elements", r.elements_in_contact},
                         {"contact_overlap_length_nm", r.contact_overlap_length / 10},
                         {"turning_angle_rad", r.turning_angle},
                         {"out_of_plane_rms_nm", r.out_of_plane_rms / 10},
                         {"circle_fit_rms_nm", r.fit_rms / 10}};
  } else if (scene.analysis == Analysis::TubePair && host.tubes.size() >= 2) {
    const auto& a = host.tubes[0];
    const auto& b = host.tubes[1];
    const double L = mean_pair_spacing(hs.x, a.first, a.count, b.first, b.count);
    const TubeParams& p = host.types.at(a.type);
    rec["analysis"] = {{"type", "tube_pair"},
                       {"mean_spacing_A", L},
                       {"eq1_equilibrium_spacing_A", p.L0},
                       {"relative_difference", (L - p.L0) / p.L0}};
  } else if (scene.analysis == Analysis::Beam) {
    rec["analysis"] = beam_analysis(scene, host, hs);
  } else if (tip_series) {
    rec["analysis"] = vibration_record(scene, host, *tip_series);
  } else if (bundle_series) {
    rec["analysis"] = bundle_series->record();
  } else if (bend_series) {
    // the moment after the last stage's last step (the samples end at its last check)
    const std::size_t ran = std::min(stages.size(), scene.stages.size());
    const double m_end = ran ? end_moment(scene, host, scene.stages[ran - 1], stages[ran - 1].value("steps", 0L)) : 0.0;
    rec["analysis"] = bending_record(scene, host, *bend_series, hs.x, m_end);
  }
  if (stop_signal) {
    const std::string name = InterruptScope::name(stop_signal);
    rec["status"] = "interrupted (" + name + ") at step " + std::to_string(sim.step_count());
    rec["interrupted"] = {
        {"signal", name},
        {"signal_number", stop_signal},
        {"step", sim.step_count()},
        {"checkpoint", checkpoints ? nlohmann::json(dir + "/checkpoint.h5") : nlohmann::json(nullptr)}};
  } else {
    rec["status"] = "completed";
  }
  rec["finished"] = now_iso8601();
  if (out.folder) out.folder->release_reserve();
  try {
    write_record();
  } catch (const std::exception& e) {
    throw io::OutputError(std::string("the run ended (") + rec["status"].get<std::string>() +
                          ") but its record could not be written: " + e.what() + "; " + dir +
                          "/run.json still holds the record of the run's start");
  }
  if (!stop_signal && opts.plots && scene.output.plots && scene.output.h5md && out.folder)
    make_pictures(dir, opts.quiet);  // still holding the folder's lock
  return rec;
}

}  // namespace cntdem
