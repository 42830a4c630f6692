// Stability case 10 and the checkpoint file: 2N steps straight equal N steps
// + checkpoint + N steps, bit for bit on Serial and OpenMP (and across them:
// Serial and OpenMP are bitwise identical), within a stated tolerance on other
// backends (CUDA; see kDeviceRestartTolerance); through the command-line runner
// with stage changes after the restart; and a truncated, corrupt,
// wrong-version or wrong-scene checkpoint is refused with the file and the
// problem named, leaving every file already written in place; and a forged
// checkpoint (values edited, content hash recomputed) is refused with the
// dataset, the first offending entry and the rule it breaks named.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "io/checkpoint_file.hpp"
#include "run/checkpoint_rules.hpp"
#include "run/runner.hpp"
#include "scene_fixtures.hpp"
#include "run_fixtures.hpp"
#include "scratch_path.hpp"

using namespace cntdem;
using cntdem::testing::quiet_run;
using cntdem::testing::read_json;
namespace fs = std::filesystem;

namespace {

// Every force effect, damping, a ramped load, a clamp and two stages.
const std::string kScene =
    "[scene]\nname = \"restart\"\neffects = [\"bonds\", \"vdw\", \"local_damping\", \"viscous_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
    "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 A\"]\n"
    "direction = [0.766, 0.643, 0.0]\n"
    "[[group]]\nname = \"a_end\"\ntube = \"a\"\nelements = [0, 1]\n"
    "[[group]]\nname = \"b_tip\"\ntube = \"b\"\nelements = [-1, -1]\n"
    "[vdw]\nskin = \"0.2 A\"\n"  // rebuilt every few dozen steps: restarts land between rebuilds
    "[damping]\nlocal_alpha = 0.3\nviscous_rate = \"1e-2 1/ps\"\n"
    "[[stage]]\nname = \"push\"\nsteps = 400\n"
    "  [[stage.action]]\n  type = \"fix\"\n  group = \"a_end\"\n"
    "  [[stage.action]]\n  type = \"force\"\n  group = \"b_tip\"\n  value = [\"0 eV/A\", \"-0.5 eV/A\", \"0.2 eV/A\"]\n"
    "  ramp = \"linear\"\n"
    "[[stage]]\nname = \"free\"\nsteps = 200\n"
    "  [stage.damping]\n  local_alpha = 0\n"
    "[output]\nframe_every = 50\nthermo_every = 50\nlammps_dump = false\n";

template <class E>
void random_velocities(HostSystem& h) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 2.0 * nd(rng);
  for (auto& w : h.omega) w = 0.02 * nd(rng);
}

template <class E>
void steps(Simulation<E>& sim, long n) {
  for (long k = 0; k < n; ++k) sim.step();
}

// The whole registered state (element, bond memory, neighbour list) as host arrays.
template <class E>
std::vector<io::CheckpointArray> full_state(const Simulation<E>& sim) {
  return sim.state_registry().save();
}

void expect_bitwise_equal(const std::vector<io::CheckpointArray>& a, const std::vector<io::CheckpointArray>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].name, b[k].name);
    ASSERT_EQ(a[k].shape, b[k].shape) << a[k].name;
    if (a[k].is_integer) {
      EXPECT_EQ(a[k].integer, b[k].integer) << a[k].name;
    } else {
      ASSERT_EQ(a[k].real.size(), b[k].real.size());
      // bitwise: memcmp, so that even -0.0 vs 0.0 or NaN payloads would differ
      EXPECT_EQ(std::memcmp(a[k].real.data(), b[k].real.data(), a[k].real.size() * sizeof(double)), 0) << a[k].name;
    }
  }
}

// Largest difference between two states, relative to the largest magnitude
// of each array (0 when bitwise equal), and the array where it is.
std::pair<double, std::string> largest_difference(const std::vector<io::CheckpointArray>& a,
                                                  const std::vector<io::CheckpointArray>& b) {
  std::pair<double, std::string> worst{0.0, ""};
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) {
    double scale = 0, diff = 0;
    if (a[k].is_integer) {
      for (std::size_t i = 0; i < a[k].integer.size() && i < b[k].integer.size(); ++i)
        if (a[k].integer[i] != b[k].integer[i]) diff = 1;
      scale = 1;
    } else {
      for (std::size_t i = 0; i < a[k].real.size() && i < b[k].real.size(); ++i) {
        scale = std::max(scale, std::fabs(a[k].real[i]));
        diff = std::max(diff, std::fabs(a[k].real[i] - b[k].real[i]));
      }
    }
    const double rel = scale > 0 ? diff / scale : diff;
    if (rel > worst.first) worst = {rel, a[k].name};
  }
  return worst;
}

// Case 10's stated tolerances. Serial and OpenMP sum forces in a fixed order
// (no atomics), so a restart there is bitwise: tolerance 0, checked with
// memcmp. Other backends (CUDA) run the same fixed-order kernels, so bitwise
// is expected there too; the stated bound is 1e-11 of each array's largest
// magnitude, the measured value is printed.
constexpr double kDeviceRestartTolerance = 1e-11;

template <class E>
constexpr bool host_backend() {
  return Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename E::memory_space>::accessible;
}

std::string temp_path(const std::string& name) { return testing_support::scratch_path("ckpt_" + name); }

// The last frame of one H5MD element, e.g. "position".
std::vector<double> last_frame(const std::string& h5, const std::string& element) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << h5;
  const hid_t d = H5Dopen2(f, ("/particles/tubes/" + element + "/value").c_str(), H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[3];
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  hsize_t start[3] = {dims[0] - 1, 0, 0}, count[3] = {1, dims[1], dims[2]};
  H5Sselect_hyperslab(sp, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t ms = H5Screate_simple(3, count, nullptr);
  std::vector<double> out(dims[1] * dims[2]);
  H5Dread(d, H5T_NATIVE_DOUBLE, ms, sp, H5P_DEFAULT, out.data());
  H5Sclose(ms);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return out;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(Restart);

// N steps + checkpoint file + N steps == 2N steps, bit for bit.
TYPED_TEST(Restart, CheckpointFileContinuesBitwise) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  HostSystem h = build_system(sc);
  random_velocities<TypeParam>(h);
  const long N = 150;

  Simulation<TypeParam> straight(sc, h);
  straight.begin_stage(sc.stages[0]);
  steps(straight, 2 * N);

  Simulation<TypeParam> first(sc, h);
  first.begin_stage(sc.stages[0]);
  steps(first, N);
  io::CheckpointData c = first.checkpoint();
  const std::string path = temp_path("bitwise.h5");
  io::write_checkpoint(path, c);
  const io::CheckpointData back = io::read_checkpoint(path);
  EXPECT_EQ(back.step, N);

  Simulation<TypeParam> second(sc, h);  // a fresh run: state from the file only
  second.restore(back, path);
  EXPECT_EQ(second.step_count(), N);
  steps(second, N);

  const auto diff = largest_difference(full_state(second), full_state(straight));
  std::printf("[ %s ] 2N = %ld steps straight vs N + checkpoint file + N: largest relative difference %.3g%s%s\n",
              TypeParam::name(), 2 * N, diff.first, diff.first > 0 ? " in " : " (bitwise)", diff.second.c_str());
  if (host_backend<TypeParam>()) {
    expect_bitwise_equal(full_state(second), full_state(straight));
  } else {
    EXPECT_LE(diff.first, kDeviceRestartTolerance) << diff.second;
  }
  EXPECT_EQ(second.time(), straight.time());
  // the list was rebuilt on the way, so a restart between rebuilds is covered
  EXPECT_GT(straight.vdw()->neighbors().builds(), 2);
  // and the energies of the next force evaluation
  straight.compute_forces();
  second.compute_forces();
  const double eb = straight.thermo().energy("bond"), ev = straight.thermo().energy("vdw");
  if (host_backend<TypeParam>()) {
    EXPECT_EQ(second.thermo().energy("bond"), eb);
    EXPECT_EQ(second.thermo().energy("vdw"), ev);
  } else {
    EXPECT_NEAR(second.thermo().energy("bond"), eb, kDeviceRestartTolerance * std::fabs(eb));
    EXPECT_NEAR(second.thermo().energy("vdw"), ev, kDeviceRestartTolerance * std::fabs(ev));
  }
  fs::remove(path);
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
// A Serial checkpoint continued on OpenMP (2 threads) gives the same bits as
// the straight Serial run: force sums are in a fixed order on both.
TEST(RestartAcrossBackends, SerialCheckpointContinuesBitwiseOnOpenMP) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  HostSystem h = build_system(sc);
  random_velocities<Kokkos::Serial>(h);
  Simulation<Kokkos::Serial> straight(sc, h), first(sc, h);
  straight.begin_stage(sc.stages[0]);
  steps(straight, 240);
  first.begin_stage(sc.stages[0]);
  steps(first, 120);
  Simulation<Kokkos::OpenMP> second(sc, h);
  second.restore(first.checkpoint(), "memory");
  steps(second, 120);
  expect_bitwise_equal(full_state(second), full_state(straight));
}
#endif

// The first step (no force evaluation yet) is a valid restart point too.
TYPED_TEST(Restart, CheckpointAtStepZero) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  HostSystem h = build_system(sc);
  random_velocities<TypeParam>(h);
  Simulation<TypeParam> straight(sc, h), first(sc, h);
  straight.begin_stage(sc.stages[0]);
  first.begin_stage(sc.stages[0]);
  const io::CheckpointData c = first.checkpoint();
  ASSERT_FALSE(c.integrator.empty());
  EXPECT_EQ(c.integrator[0].first, "last_move_dt");
  EXPECT_EQ(c.integrator[0].second, 0.0);  // nothing has moved yet
  steps(straight, 60);
  Simulation<TypeParam> second(sc, h);
  second.restore(c, "memory");
  steps(second, 60);
  if (host_backend<TypeParam>())
    expect_bitwise_equal(full_state(second), full_state(straight));
  else
    EXPECT_LE(largest_difference(full_state(second), full_state(straight)).first, kDeviceRestartTolerance);
}

// Through the runner: checkpoints at 350 (restart crosses into stage 2),
// 400 (restart at a stage start) and 500 (inside stage 2). The straight runs
// with different checkpoint intervals are identical (checkpointing does not
// touch the physics) and every restart ends with the straight run's final
// frame and energies, bit for bit.
TEST(RestartRunner, RestartedRunsEndExactlyLikeTheStraightRun) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string base = temp_path("runner");
  fs::remove_all(base);
  nlohmann::json reference;
  std::vector<double> ref_x, ref_v, ref_q, ref_f;
  for (long every : {350L, 400L, 250L}) {
    const std::string straight = base + "/straight_" + std::to_string(every);
    RunOptions o = quiet_run(straight);
    o.checkpoint_every = every;
    const auto rec = run_scene(sc, o);
    const long expect_step = every == 250 ? 500 : every;
    ASSERT_EQ(rec["checkpoint"]["step"].get<long>(), expect_step);
    if (reference.is_null()) {
      reference = rec["final"];
      ref_x = last_frame(straight + "/trajectory.h5", "position");
      ref_v = last_frame(straight + "/trajectory.h5", "velocity");
      ref_q = last_frame(straight + "/trajectory.h5", "orientation");
      ref_f = last_frame(straight + "/trajectory.h5", "force");
    } else {
      EXPECT_EQ(rec["final"], reference) << "checkpoint interval changed the physics";
    }
    const std::string cont = base + "/restart_" + std::to_string(every);
    RunOptions r = quiet_run(cont);
    r.restart = straight + "/checkpoint.h5";
    const auto rr = run_scene(sc, r);
    EXPECT_EQ(rr["restarted_from"]["step"].get<long>(), expect_step);
    EXPECT_EQ(rr["final"], reference) << "restart from step " << expect_step;
    EXPECT_EQ(rr["steps"], 600);
    ASSERT_EQ(rr["stages"].size(), 2u);  // the history before the checkpoint is carried over
    EXPECT_EQ(rr["stages"][1]["first_step"], 400);
    EXPECT_EQ(last_frame(cont + "/trajectory.h5", "position"), ref_x);
    EXPECT_EQ(last_frame(cont + "/trajectory.h5", "velocity"), ref_v);
    EXPECT_EQ(last_frame(cont + "/trajectory.h5", "orientation"), ref_q);
    EXPECT_EQ(last_frame(cont + "/trajectory.h5", "force"), ref_f);
  }
  fs::remove_all(base);
}

// ---- bad checkpoints -------------------------------------------------------

namespace {

io::CheckpointData small_checkpoint(const Scene& sc) {
  const HostSystem h = build_system(sc);
  Simulation<Kokkos::DefaultHostExecutionSpace> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  steps(sim, 30);
  io::CheckpointData c = sim.checkpoint();
  c.program_version = "test";
  c.history = "[]";
  return c;
}

void expect_checkpoint_error(const std::string& path, const std::vector<std::string>& fragments) {
  try {
    io::read_checkpoint(path);
    ADD_FAILURE() << "accepted " << path;
  } catch (const io::CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

std::vector<char> file_bytes(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(f), {});
}
void write_bytes(const std::string& p, const std::vector<char>& b, std::size_t n) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(b.data(), static_cast<std::streamsize>(n));
}

bool same(const io::CheckpointData& a, const io::CheckpointData& b) {
  if (a.step != b.step || a.dt != b.dt || a.scene_text != b.scene_text || a.history != b.history ||
      a.stage_index != b.stage_index || a.arrays.size() != b.arrays.size())
    return false;
  for (std::size_t k = 0; k < a.arrays.size(); ++k)
    if (a.arrays[k].name != b.arrays[k].name || a.arrays[k].real != b.arrays[k].real ||
        a.arrays[k].integer != b.arrays[k].integer)
      return false;
  return true;
}

}  // namespace

TEST(CheckpointFile, MissingEmptyTruncatedForeign) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string p = temp_path("bad.h5");
  io::write_checkpoint(p, small_checkpoint(sc));
  const auto bytes = file_bytes(p);
  expect_checkpoint_error(temp_path("nowhere.h5"), {"does not exist"});
  write_bytes(p, bytes, 0);
  expect_checkpoint_error(p, {"empty"});
  for (std::size_t cut : {bytes.size() / 2, bytes.size() - 1, std::size_t(100)}) {
    write_bytes(p, bytes, cut);
    expect_checkpoint_error(p, {});  // truncated: any clear CheckpointError naming the file
  }
  std::ofstream(p) << "[scene]\nname = \"not a checkpoint\"\n";
  expect_checkpoint_error(p, {"not an HDF5 file"});
  // an HDF5 file that is not a checkpoint: an H5MD-like file with no format tag
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(f, "h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Fclose(f);
  expect_checkpoint_error(p, {"not a cntdem checkpoint"});
  fs::remove(p);
}

TEST(CheckpointFile, WrongVersionIsRefused) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string p = temp_path("version.h5");
  io::CheckpointData c = small_checkpoint(sc);
  c.version = io::CheckpointData::kFormatVersion + 1;
  io::write_checkpoint(p, c);
  expect_checkpoint_error(p, {"format version " + std::to_string(c.version), "reads version"});
  fs::remove(p);
}

// Flip each of ~300 bytes spread over the file in turn: the reader either
// refuses the file with a CheckpointError or, where the byte was unused
// padding, returns exactly the original content. It never returns altered
// data, crashes or hangs.
TEST(CheckpointFile, EveryCorruptionIsCaughtOrHarmless) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string p = temp_path("flip.h5");
  const io::CheckpointData original = small_checkpoint(sc);
  io::write_checkpoint(p, original);
  const auto bytes = file_bytes(p);
  const std::size_t stride = std::max<std::size_t>(1, bytes.size() / 300);
  int refused = 0, harmless = 0;
  for (std::size_t pos = 0; pos < bytes.size(); pos += stride) {
    auto bad = bytes;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x5a);
    write_bytes(p, bad, bad.size());
    try {
      const io::CheckpointData got = io::read_checkpoint(p);
      EXPECT_TRUE(same(got, original)) << "byte " << pos << " of " << bytes.size() << " changed the data silently";
      ++harmless;
    } catch (const io::CheckpointError&) {
      ++refused;
    }
  }
  std::printf("checkpoint of %zu bytes: %d flips refused, %d in unused bytes\n", bytes.size(), refused, harmless);
  EXPECT_GT(refused, 0);
  fs::remove(p);
}

// A failing write (here: the temporary name is taken by a folder) leaves the
// previous checkpoint untouched.
TEST(CheckpointFile, FailedWriteKeepsThePreviousCheckpoint) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string p = temp_path("atomic.h5");
  const io::CheckpointData c = small_checkpoint(sc);
  io::write_checkpoint(p, c);
  fs::create_directory(p + ".tmp");
  io::CheckpointData later = c;
  later.step += 100;
  EXPECT_THROW(io::write_checkpoint(p, later), std::runtime_error);
  EXPECT_EQ(io::read_checkpoint(p).step, c.step);
  fs::remove_all(p + ".tmp");
  fs::remove(p);
}

// A checkpoint of another scene, or with state this run does not have, is
// refused before the output folder is touched: a previous run there keeps
// every file.
TEST(CheckpointFile, WrongSceneOrStateIsRefusedAndNothingIsLost) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string dir = temp_path("keep");
  fs::remove_all(dir);
  const auto rec = run_scene(sc, quiet_run(dir));
  const std::string ck = dir + "/checkpoint.h5";
  ASSERT_TRUE(fs::exists(ck));
  const auto before = file_bytes(dir + "/trajectory.h5");
  const auto record = file_bytes(dir + "/run.json");

  std::string other_text = kScene;
  other_text.replace(other_text.find("steps = 200"), 11, "steps = 300");
  const Scene other = parse_paper_scene(other_text, "other.toml");
  RunOptions r = quiet_run(dir);
  r.restart = ck;
  try {
    run_scene(other, r);
    ADD_FAILURE() << "a checkpoint of another scene was accepted";
  } catch (const io::CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(ck), std::string::npos) << msg;
    EXPECT_NE(msg.find("another scene"), std::string::npos) << msg;
    EXPECT_NE(msg.find("steps = 300"), std::string::npos) << msg;  // names the differing line
  }
  // state with the wrong shape (the file edited to another element count)
  io::CheckpointData c = io::read_checkpoint(ck);
  for (auto& a : c.arrays)
    if (a.name == "element.mass") {
      a.real.pop_back();
      a.shape[0] -= 1;
    }
  const std::string edited = temp_path("edited.h5");
  io::write_checkpoint(edited, c);
  r.restart = edited;
  try {
    run_scene(sc, r);
    ADD_FAILURE() << "a checkpoint with a wrong shape was accepted";
  } catch (const io::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("element.mass"), std::string::npos) << e.what();
  }
  // nothing of the previous run was touched
  EXPECT_EQ(file_bytes(dir + "/trajectory.h5"), before);
  EXPECT_EQ(file_bytes(dir + "/run.json"), record);
  EXPECT_FALSE(fs::exists(dir + "/previous.1"));
  fs::remove(edited);
  fs::remove_all(dir);
  (void)rec;
}

// ---- forged checkpoints ------------------------------------------------------
// The checksums and the content hash catch damage, not a deliberate edit:
// write_checkpoint recomputes the hash, so each file below passes every
// integrity check. The value rules refuse it at restart, naming the file, the
// dataset or attribute, the first offending entry and the rule, before the
// output folder is touched.

namespace {

// The runner's checkpoint at step 500: inside stage 2 ("free"), one stage
// record in the history. Every forgery edits a copy.
const io::CheckpointData& runner_checkpoint() {
  static const io::CheckpointData c = [] {
    const Scene sc = parse_paper_scene(kScene, "restart.toml");
    const std::string dir = temp_path("forge_base");
    fs::remove_all(dir);
    RunOptions o = quiet_run(dir);
    o.checkpoint_every = 250;
    run_scene(sc, o);
    io::CheckpointData d = io::read_checkpoint(dir + "/checkpoint.h5");
    fs::remove_all(dir);
    return d;
  }();
  return c;
}

io::CheckpointArray& array_named(io::CheckpointData& c, const std::string& name) {
  for (auto& a : c.arrays)
    if (a.name == name) return a;
  throw std::logic_error("the checkpoint has no array " + name);
}

double& integrator_value(io::CheckpointData& c, const std::string& name) {
  for (auto& [n, v] : c.integrator)
    if (n == name) return v;
  throw std::logic_error("the checkpoint has no integrator value " + name);
}

// Writes `forged` (hash recomputed), reads it back (it passes the integrity
// checks), restarts the runner from it and expects a CheckpointError naming
// the file and each fragment, with nothing written.
void expect_forgery_refused(const io::CheckpointData& forged, const std::vector<std::string>& fragments) {
  const std::string path = temp_path("forged.h5"), dir = temp_path("forged_run");
  fs::remove_all(dir);
  io::write_checkpoint(path, forged);
  ASSERT_NO_THROW(io::read_checkpoint(path));
  RunOptions r = quiet_run(dir);
  r.restart = path;
  try {
    run_scene(parse_paper_scene(kScene, "restart.toml"), r);
    ADD_FAILURE() << "a forged checkpoint was accepted; expected: " << fragments.front();
  } catch (const io::CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("checkpoint " + path + ": ", 0), 0u) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
  EXPECT_FALSE(fs::exists(dir)) << "a refused restart wrote output";
  fs::remove(path);
  fs::remove_all(dir);
}

// Edits one array entry of the runner's checkpoint and expects the refusal.
void expect_entry_refused(const std::string& name, std::size_t flat, double value,
                          const std::vector<std::string>& fragments) {
  io::CheckpointData c = runner_checkpoint();
  io::CheckpointArray& a = array_named(c, name);
  ASSERT_LT(flat, a.size()) << name;
  if (a.is_integer)
    a.integer[flat] = static_cast<std::int64_t>(value);
  else
    a.real[flat] = value;
  expect_forgery_refused(c, fragments);
}

}  // namespace

// The base itself, rewritten unchanged through read and write (a recomputed
// hash), still restarts and ends exactly like the straight run.
TEST(ForgedCheckpoint, UntouchedRewrittenCheckpointStillRestartsExactly) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string straight = temp_path("forge_straight"), cont = temp_path("forge_cont");
  const std::string path = temp_path("rewritten.h5");
  fs::remove_all(straight);
  fs::remove_all(cont);
  RunOptions o = quiet_run(straight);
  o.checkpoint_every = 250;
  const auto ref = run_scene(sc, o);
  io::write_checkpoint(path, io::read_checkpoint(straight + "/checkpoint.h5"));
  RunOptions r = quiet_run(cont);
  r.restart = path;
  const auto rr = run_scene(sc, r);
  EXPECT_EQ(rr["restarted_from"]["step"], 500);
  EXPECT_EQ(rr["final"], ref["final"]);
  EXPECT_EQ(last_frame(cont + "/trajectory.h5", "position"), last_frame(straight + "/trajectory.h5", "position"));
  fs::remove_all(straight);
  fs::remove_all(cont);
  fs::remove(path);
}

TEST(ForgedCheckpoint, BondEndOutOfRange) {
  expect_entry_refused("bond.ends", 17 * 2 + 1, 5000,
                       {"/views/bond.ends[17,1] = 5000 is not an element index (0 <= i < 36)"});
  // beyond 32 bits: would wrap to a valid index in the int View
  expect_entry_refused("bond.ends", 3 * 2, 4294967296.0 + 5,
                       {"/views/bond.ends[3,0] = 4294967301 is not an element index"});
}

TEST(ForgedCheckpoint, BondEndsOfAnotherSystem) {
  // a valid element, but not the one the scene bonds: another system
  expect_entry_refused("bond.ends", 0, 20,
                       {"/views/bond.ends[0,0] = 20 is not what this scene builds (0)", "a restart needs the scene"});
}

TEST(ForgedCheckpoint, TubeThatDoesNotExist) {
  expect_entry_refused("element.tube", 5, 7, {"/views/element.tube[5] = 7 is not a tube index (0 <= t < 3)"});
  expect_entry_refused("element.tube", 5, 2, {"/views/element.tube[5] = 2 is not what this scene builds (0)"});
  expect_entry_refused("element.index", 30, 12,
                       {"/views/element.index[30] = 12 is not an element index within a tube (0 <= i < 12)"});
}

TEST(ForgedCheckpoint, NegativeOrChangedMass) {
  expect_entry_refused("element.mass", 4, -1.0, {"/views/element.mass[4] = -1 is not a positive finite number"});
  const double m = runner_checkpoint().find("element.mass")->real[4];
  expect_entry_refused("element.mass", 4, m * (1 + 1e-9),
                       {"/views/element.mass[4] = ",
                        "is not what this scene builds (" + exact_number_text(m) + " to a relative 1e-12)"});
  expect_entry_refused("element.inertia", 0, 0.0, {"/views/element.inertia[0] = 0 is not a positive finite number"});
  expect_entry_refused("element.radius", 35, std::nan(""),
                       {"/views/element.radius[35] = nan is not a positive finite number"});
  const double k = runner_checkpoint().find("bond.stiffness")->real[9];
  expect_entry_refused("bond.stiffness", 9, 2 * k, {"/views/bond.stiffness[2,1] = ", "is not what this scene builds"});
}

TEST(ForgedCheckpoint, NonFiniteDynamicState) {
  expect_entry_refused("element.x", 3 * 3 + 1, std::nan(""), {"/views/element.x[3,1] = nan is not finite"});
  expect_entry_refused("element.v", 0, HUGE_VAL, {"/views/element.v[0,0] = inf is not finite"});
  expect_entry_refused("element.torque", 5, -HUGE_VAL, {"/views/element.torque[1,2] = -inf is not finite"});
  expect_entry_refused("bond.incremental.shear_force", 4, std::nan(""),
                       {"/views/bond.incremental.shear_force[1,1] = nan is not finite"});
  expect_entry_refused("vdw.neighbor_list.build_positions", 2, std::nan(""),
                       {"/views/vdw.neighbor_list.build_positions[0,2] = nan is not finite"});
}

TEST(ForgedCheckpoint, QuaternionThatCannotBeNormalised) {
  io::CheckpointData c = runner_checkpoint();
  io::CheckpointArray& q = array_named(c, "element.q");
  for (int k = 0; k < 4; ++k) q.real[7 * 4 + k] = 0;
  expect_forgery_refused(
      c, {"/views/element.q[7] = (0, 0, 0, 0) is not a unit quaternion (norm 0, must be 1 within 1e-06)"});
  c = runner_checkpoint();
  array_named(c, "element.q").real[2 * 4] *= 1.001;  // off the unit sphere by far more than renormalisation leaves
  expect_forgery_refused(c, {"/views/element.q[2] = (", "is not a unit quaternion"});
  c = runner_checkpoint();
  io::CheckpointArray& n = array_named(c, "bond.incremental.normal");
  n.real[0] = n.real[1] = n.real[2] = 0;
  expect_forgery_refused(c, {"/views/bond.incremental.normal[0] = (0, 0, 0) is not a unit vector"});
}

TEST(ForgedCheckpoint, BadDofMask) {
  expect_entry_refused("element.dof_mask", 2, 64,
                       {"/views/element.dof_mask[2] = 64 is not a DOF mask of kDof* bits (0 <= v <= 63)"});
  expect_entry_refused("element.dof_mask", 2, -1, {"/views/element.dof_mask[2] = -1 is not a DOF mask"});
}

TEST(ForgedCheckpoint, GuardTripInACheckedState) {
  expect_entry_refused("integrator.guard_tripped", 9, 120,
                       {"/views/integrator.guard_tripped[9] = 120 is not -1 (never tripped"});
}

TEST(ForgedCheckpoint, NegativeNeighbourBuildCount) {
  expect_entry_refused("vdw.neighbor_list.builds", 0, -3,
                       {"/views/vdw.neighbor_list.builds[0] = -3 is not a build count (v >= 0)"});
}

TEST(ForgedCheckpoint, RunAttributes) {
  io::CheckpointData c = runner_checkpoint();
  c.last_frame_step = c.step + 1;
  expect_forgery_refused(c, {"/run@last_frame_step = 501 is not -1 (no frame yet) or a step up to /run@step = 500"});
  c = runner_checkpoint();
  c.last_frame_step = -2;
  expect_forgery_refused(c, {"/run@last_frame_step = -2"});
  c = runner_checkpoint();
  c.dt = -c.dt;
  expect_forgery_refused(c, {"/run@dt_ps = -", "is not a positive finite time step"});
  c = runner_checkpoint();
  c.dt *= 10;
  expect_forgery_refused(c, {"/run@dt_ps = ", "exceeds this scene's critical time step"});
  c = runner_checkpoint();
  c.time += 1;
  expect_forgery_refused(c, {"/run@time_ps = ", "is not /run@step * /run@dt_ps"});
  c = runner_checkpoint();
  c.stage_index = 2;
  expect_forgery_refused(c, {"/run@stage_index = 2 is not a stage of this scene (0 <= s < 2)"});
  c = runner_checkpoint();
  c.stage_start = 0;  // stage 2 then would have ended at step 200
  expect_forgery_refused(
      c, {"/run@step = 500 does not lie in stage 1 (\"free\", 200 steps) starting at /run@stage_start = 0"});
}

TEST(ForgedCheckpoint, IntegratorValues) {
  io::CheckpointData c = runner_checkpoint();
  integrator_value(c, "fire.dt") = std::nan("");
  expect_forgery_refused(c, {"/run/integrator@fire.dt = nan is not finite"});
  c = runner_checkpoint();
  integrator_value(c, "fire.n_pos") = 2.5;
  expect_forgery_refused(c, {"/run/integrator@fire.n_pos = 2.5 is not a count of steps"});
  c = runner_checkpoint();
  integrator_value(c, "pending_close") = 1;  // a leapfrog scene
  expect_forgery_refused(c, {"/run/integrator@pending_close = 1", "this scene integrates with leapfrog"});
  c = runner_checkpoint();
  integrator_value(c, "last_move_dt") = -1;
  expect_forgery_refused(c, {"/run/integrator@last_move_dt = -1 is not a time step"});
  c = runner_checkpoint();
  c.integrator.emplace_back("extra", 0.0);
  expect_forgery_refused(c, {"holds the integrator value 'extra' that this run does not have"});
}

TEST(ForgedCheckpoint, RunHistory) {
  io::CheckpointData c = runner_checkpoint();
  ASSERT_EQ(c.stage_index, 1);
  ASSERT_EQ(nlohmann::json::parse(c.history).size(), 1u);
  c.history = "{\"name\": \"push\"}";
  expect_forgery_refused(c, {"/run/history is not a list of stage records"});
  c.history = "[{\"name\": ";
  expect_forgery_refused(c, {"/run/history is not valid JSON"});
  // more records than stages before the checkpoint's stage
  nlohmann::json h = nlohmann::json::parse(runner_checkpoint().history);
  h.push_back(h[0]);
  c.history = h.dump();
  expect_forgery_refused(
      c, {"/run/history holds 2 stage records, but a checkpoint in stage /run@stage_index = 1 follows at most 1"});
  // a record of another stage, a missing field, a first step past the checkpoint's stage
  h = nlohmann::json::parse(runner_checkpoint().history);
  h[0]["name"] = "free";
  c.history = h.dump();
  expect_forgery_refused(c,
                         {"/run/history[0] records stage \"free\" (dynamics), but stage 0 of this scene is \"push\""});
  h = nlohmann::json::parse(runner_checkpoint().history);
  h[0].erase("steps");
  c.history = h.dump();
  expect_forgery_refused(c, {"/run/history[0] has no integer field 'steps'"});
  h = nlohmann::json::parse(runner_checkpoint().history);
  h[0]["first_step"] = 450;
  c.history = h.dump();
  expect_forgery_refused(c, {"/run/history[0].first_step = 450 is not in [0, /run@stage_start = 400]"});
  h = nlohmann::json::parse(runner_checkpoint().history);
  h[0]["steps"] = 401;
  c.history = h.dump();
  expect_forgery_refused(c, {"/run/history[0].steps = 401 is not in [0, 400]"});
}

// The total formulation's bond reference, through Simulation::restore.
TEST(ForgedCheckpoint, TotalBondReference) {
  std::string text = kScene;
  text.replace(text.find("[vdw]"), 5, "[bonds]\nformulation = \"total\"\n[vdw]");
  const Scene sc = parse_paper_scene(text, "total.toml");
  const io::CheckpointData good = small_checkpoint(sc);
  auto expect_refused = [&](const io::CheckpointData& c, const std::string& fragment) {
    const HostSystem h = build_system(sc);
    Simulation<Kokkos::DefaultHostExecutionSpace> sim(sc, h);
    try {
      sim.restore(c, "memory");
      ADD_FAILURE() << "accepted; expected " << fragment;
    } catch (const io::CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  {
    const HostSystem h = build_system(sc);
    Simulation<Kokkos::DefaultHostExecutionSpace> sim(sc, h);
    EXPECT_NO_THROW(sim.restore(good, "memory"));
  }
  io::CheckpointData c = good;
  io::CheckpointArray& f = array_named(c, "bond.total.reference_frame_j");
  for (int k = 0; k < 4; ++k) f.real[4 * 3 + k] = 0;
  expect_refused(c,
                 "checkpoint memory: /views/bond.total.reference_frame_j[3] = (0, 0, 0, 0) is not a unit quaternion");
  c = good;
  array_named(c, "bond.total.reference_length").real[1] = -2;
  expect_refused(c, "/views/bond.total.reference_length[1] = -2 is not a positive finite number");
}

// A stage index past 32 bits would wrap to a valid one in memory, and the
// content hash is computed over that wrapped value: the reader refuses it.
TEST(ForgedCheckpoint, StageIndexBeyond32Bits) {
  const Scene sc = parse_paper_scene(kScene, "restart.toml");
  const std::string p = temp_path("wrap.h5");
  io::write_checkpoint(p, small_checkpoint(sc));  // stage 0
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  // (replaced, not rewritten in place: HDF5 1.10 cannot write an attribute of this file's layout in place)
  const hid_t run = H5Gopen2(f, "run", H5P_DEFAULT);
  ASSERT_GE(H5Adelete(run, "stage_index"), 0);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(run, "stage_index", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  const std::int64_t wrapped = std::int64_t(1) << 32;
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &wrapped), 0);
  H5Sclose(space);
  H5Gclose(run);
  H5Aclose(a);
  H5Fclose(f);
  expect_checkpoint_error(p, {"/run@stage_index = 4294967296 is not a stage index"});
  fs::remove(p);
}
