#pragma once
// The run loop: the scene's stages one after another, each step computing
// forces, checking health on a fixed grid (the NaN trap's snapshots, the
// stability guard, the stop criteria), then moving. What is written or shown
// along the way is the business of observers (frames, thermo lines, progress,
// checkpoints), so the program and the tests run the same loop.
#include <chrono>
#include <csignal>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/checkpoint_file.hpp"
#include "run/interrupt.hpp"
#include "run/simulation.hpp"

namespace cntdem {

// How often the loop checks, logs, writes frames and checkpoints, in steps.
struct LoopSchedule {
  long total_steps = 0;
  long frame_every = 1;
  long thermo_every = 1;
  long check_every = 1;  // health checks (NaN trap, guard) and stop criteria
  bool checkpoints = false;
  long checkpoint_every = 0;
  long restart_step = -1;       // the step a restart resumed from (its checkpoint is not rewritten)
  long interrupt_at_step = -1;  // test hook: act as if a SIGINT arrived at this step

  // The scene's cadences ([output]), with its defaults: about 40 frames and
  // 200 thermo lines over the run; checks more often than thermo lines on
  // long runs; checkpoints (checkpoint_every < 0: the scene's value) about
  // ten over the run, on the check grid so that each holds a checked state.
  static LoopSchedule of(const Scene& scene, bool checkpoints, long checkpoint_every = -1) {
    LoopSchedule s;
    for (const auto& st : scene.stages) s.total_steps += st.steps;
    const auto& o = scene.output;
    s.frame_every = o.frame_every > 0 ? o.frame_every : std::max(1L, s.total_steps / 40);
    s.thermo_every = o.thermo_every > 0 ? o.thermo_every : std::max(1L, s.total_steps / 200);
    s.check_every = o.check_every > 0 ? o.check_every : std::min(s.thermo_every, 100L);
    s.checkpoints = checkpoints && o.checkpoint;
    long every = checkpoint_every >= 0 ? checkpoint_every : o.checkpoint_every;
    if (every <= 0)
      every = std::max(s.check_every, (s.total_steps / 10 + s.check_every - 1) / s.check_every * s.check_every);
    s.checkpoint_every = every;
    return s;
  }
};

// The run's history as a checkpoint holds it: what was written when its
// state was taken.
struct RunBookmark {
  std::size_t stages_done = 0;
  long last_frame_step = -1;
};

// A regular check of the loop (thermo computed).
struct LoopCheck {
  const StageSpec* stage = nullptr;
  long k = 0;           // steps into the stage
  bool log = false;     // a thermo line is due
  bool urgent = false;  // the first step of a stage, or a signal: show it now
  bool last_stage = false;
};

template <class ExecSpace>
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual bool wants_frames() const { return false; }
  // A frame is due (x, v and F at this step).
  virtual void frame(const Simulation<ExecSpace>&) {}
  // A regular check, with the thermo at this step.
  virtual void check(const Simulation<ExecSpace>&, const Thermo&, const LoopCheck&) {}
  // A checkpoint is due: the last good state and what had been written then.
  virtual void checkpoint(const io::CheckpointData&, const RunBookmark&, const nlohmann::json& /*stages*/) {}
  // An event an effect reported during the step (a bond that broke).
  virtual void note(const std::string&) {}
  // The final state's thermo (not at an interruption: its last check has it).
  virtual void final_thermo(const Simulation<ExecSpace>&, const Thermo&) {}
};

template <class ExecSpace>
class RunLoop {
 public:
  using Clock = std::chrono::steady_clock;

  // `resume`: the checkpoint a restarted simulation continues from (null for
  // a fresh run); `stages`: the records of the stages finished before it.
  RunLoop(Simulation<ExecSpace>& sim, const LoopSchedule& schedule, const io::CheckpointData* resume = nullptr,
          nlohmann::json stages = nlohmann::json::array())
      : sim_(sim), sc_(schedule), resume_(resume), stages_(std::move(stages)) {
    if (resume_) last_frame_step_ = resume_->last_frame_step;
  }

  void observe(RunObserver<ExecSpace>& o) { observers_.push_back(&o); }

  // Every stage, then the final state's forces, check and thermo. A signal
  // ends it after the current step where the caller holds an InterruptScope
  // (the program does, for the whole run and its outputs).
  void run() {
    const Scene& scene = sim_.scene();
    wants_frames_ = false;
    for (auto* o : observers_) wants_frames_ = wants_frames_ || o->wants_frames();
    const auto t_loop = Clock::now();
    for (std::size_t si = resume_ ? resume_->stage_index : 0; si < scene.stages.size() && !stop_signal_; ++si)
      run_stage(scene.stages[si], resume_ && si == static_cast<std::size_t>(resume_->stage_index),
                si + 1 == scene.stages.size());
    // Final state: forces at the final positions (a no-op when the loop
    // stopped right after computing them), a last frame and thermo line.
    // An interrupted run has all of it from its last step already.
    if (!stop_signal_) {
      physics([&] { sim_.compute_forces(); });
      notes();
      physics([&] { sim_.check_health(); });
      outputs([&] {
        last_ = sim_.thermo();
        for (auto* o : observers_) o->final_thermo(sim_, last_);
        frame();
      });
    }
    Kokkos::fence();
    loop_seconds_ = std::chrono::duration<double>(Clock::now() - t_loop).count() - output_seconds_;
  }

  const nlohmann::json& stages() const { return stages_; }
  int stop_signal() const { return stop_signal_; }
  const Thermo& last() const { return last_; }
  // Whether the exception that ended run() came from the simulation itself
  // (then the NaN trap's replay can say where), not from an observer.
  bool in_physics() const { return in_physics_; }
  // The bookmark of the last good state (for a checkpoint written after a failure).
  const RunBookmark& good_mark() const { return good_mark_; }
  // The loop's time without its observers: each observer call begins with a
  // fence, so the kernels launched before it are charged to the loop.
  double loop_seconds() const { return loop_seconds_; }
  double output_seconds() const { return output_seconds_; }

 private:
  void run_stage(const StageSpec& st, bool resumed, bool last_stage) {
    if (!resumed) sim_.begin_stage(st);
    const long start = resumed ? resume_->stage_start : sim_.step_count();
    const double start_time = start * sim_.dt();
    const long k0 = sim_.step_count() - start;
    std::string why = "steps";
    for (long k = k0; k < st.steps; ++k) {
      const long step = sim_.step_count();
      // Regular checks (thermo, stop criteria) keep the grid of an
      // uninterrupted run; the health check also runs where a checkpoint is
      // due and where a restart resumed, so every saved state is a checked
      // one (thermo steps count too: a thermo_every that check_every does not
      // divide would otherwise lose its lines between common multiples). A
      // signal: this step is checked, logged and checkpointed, then the run stops.
      if (step == sc_.interrupt_at_step) InterruptScope::raise_for_test(SIGINT);
      const int signal = InterruptScope::pending();
      const bool regular = (step % sc_.check_every == 0) || (step % sc_.thermo_every == 0) || k == 0 || signal;
      const bool checkpoint_due =
          sc_.checkpoints && ((step % sc_.checkpoint_every == 0 && step != sc_.restart_step) || signal);
      const bool health = regular || checkpoint_due || k == k0;
      if (health) {
        // the mark goes with a snapshot: none is taken where a stage began
        // right after an early stop (forces already computed at this step),
        // and the good state there still belongs to the previous stage
        if (sim_.at_step_start()) pending_mark_ = {stages_.size(), last_frame_step_};
        sim_.take_snapshot();
      }
      physics([&] { sim_.compute_forces(); });
      notes();
      // a frame at every stage start (and restart) too, so pictures can show each stage's state
      if (step % sc_.frame_every == 0 || k == k0) outputs([&] { frame(); });
      if (health) {
        physics([&] { sim_.check_health(); });
        sim_.snapshot_passed();
        if (sim_.good_step() == step) good_mark_ = pending_mark_;
        if (checkpoint_due && sim_.good_step() == step)
          outputs([&] {
            const io::CheckpointData d = sim_.good_checkpoint();
            for (auto* o : observers_) o->checkpoint(d, good_mark_, stages_);
          });
      }
      if (regular) {
        const LoopCheck c{&st, k, step % sc_.thermo_every == 0 || k == 0 || signal != 0, k == 0 || signal != 0,
                          last_stage};
        outputs([&] {
          last_ = sim_.thermo();
          for (auto* o : observers_) o->check(sim_, last_, c);
        });
        if (sim_.protocol().relaxed(k, last_.residual(), last_.obs.free_elements)) {
          why = "until_max_force";
          break;
        }
      }
      if (signal) {
        if (step % sc_.frame_every != 0 && k != k0) outputs([&] { frame(); });  // the state the checkpoint holds
        stop_signal_ = signal;
        why = "interrupted (" + InterruptScope::name(signal) + ")";
        break;
      }
      physics([&] { sim_.advance(); });
    }
    stages_.push_back({{"name", st.name},
                       {"method", name_of(st.method)},
                       {"first_step", start},
                       {"start_time_ps", start_time},
                       {"steps", sim_.step_count() - start},
                       {"ended_by", why}});
  }

  void notes() {
    const auto lines = sim_.take_notes();
    if (lines.empty()) return;
    outputs([&] {
      for (const auto& l : lines)
        for (auto* o : observers_) o->note(l);
    });
  }
  void frame() {
    if (!wants_frames_ || sim_.step_count() == last_frame_step_) return;
    last_frame_step_ = sim_.step_count();
    for (auto* o : observers_) o->frame(sim_);
  }
  template <class F>
  void physics(F&& f) {
    in_physics_ = true;
    f();
    in_physics_ = false;
  }
  template <class F>
  void outputs(F&& f) {
    Kokkos::fence();
    const auto t0 = Clock::now();
    f();
    output_seconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  Simulation<ExecSpace>& sim_;
  const LoopSchedule sc_;
  const io::CheckpointData* resume_;
  nlohmann::json stages_;
  std::vector<RunObserver<ExecSpace>*> observers_;
  bool wants_frames_ = false;
  long last_frame_step_ = -1;
  RunBookmark pending_mark_, good_mark_;
  Thermo last_;
  bool in_physics_ = false;
  int stop_signal_ = 0;
  double loop_seconds_ = 0, output_seconds_ = 0;
};

}  // namespace cntdem
