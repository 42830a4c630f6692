// Stability case 10 and the checkpoint file: 2N steps straight equal N steps
// + checkpoint + N steps, bit for bit on Serial and OpenMP (and across them:
// Serial and OpenMP are bitwise identical), within a stated tolerance on other
// backends (CUDA; see kDeviceRestartTolerance); through the command-line runner
// with stage changes after the restart; and a truncated, corrupt,
// wrong-version or wrong-scene checkpoint is refused with the file and the
// problem named, leaving every file already written in place.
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
#include "run/runner.hpp"
#include "scene_fixtures.hpp"
#include "scratch_path.hpp"

using namespace cntdem;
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

RunOptions quiet_run(const std::string& dir) {
  RunOptions o;
  o.out_dir = dir;
  o.backend = "serial";
  o.quiet = true;
  o.plots = false;
  return o;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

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
  const double eb = straight.thermo().bond_energy, ev = straight.thermo().vdw_energy;
  if (host_backend<TypeParam>()) {
    EXPECT_EQ(second.thermo().bond_energy, eb);
    EXPECT_EQ(second.thermo().vdw_energy, ev);
  } else {
    EXPECT_NEAR(second.thermo().bond_energy, eb, kDeviceRestartTolerance * std::fabs(eb));
    EXPECT_NEAR(second.thermo().vdw_energy, ev, kDeviceRestartTolerance * std::fabs(ev));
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
    if (a.arrays[k].name != b.arrays[k].name || a.arrays[k].real != b.arrays[k].real || a.arrays[k].integer != b.arrays[k].integer)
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
