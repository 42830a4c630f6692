// A run that goes unstable midway (a time step forced above the critical one)
// is stopped (stability guard or NaN trap) with the step and element named, and leaves
// readable outputs: run.json says why, the H5MD file opens with the frames
// written so far, the thermo log has its lines.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "paper_scene.hpp"
#include "run/runner.hpp"
#include "scene/scene.hpp"

using namespace cntdem;

TEST(FailedRun, LeavesReadableOutputs) {
  const std::string text =
      "[scene]\nname = \"unstable\"\neffects = [\"bonds\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 20\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[time]\ndt = \"22 fs\"\nallow_above_critical = true\n"  // 1.2 x the 18 fs limit
      "[[stage]]\nsteps = 100000\n"
      "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"1 eV/A\", \"0.5 eV/A\", \"0 eV/A\"]\n"
      "[output]\nframe_every = 20\nthermo_every = 20\nlammps_dump = false\n";
  const Scene sc = parse_paper_scene(text, "unstable.toml");
  RunOptions opts;
  opts.out_dir = (std::filesystem::temp_directory_path() / "cntdem_failed_run").string();
  opts.backend = "serial";
  opts.quiet = true;
  opts.plots = false;
  std::filesystem::remove_all(opts.out_dir);
  EXPECT_THROW(run_scene(sc, opts), std::runtime_error);

  std::ifstream rf(opts.out_dir + "/run.json");
  ASSERT_TRUE(rf.good());
  const auto rec = nlohmann::json::parse(rf);
  const std::string status = rec["status"];
  // stopped by the stability guard before the state overflows (or, should it
  // ever slip past the guard, by the NaN trap)
  EXPECT_TRUE(status.rfind("failed: unstable integration at step", 0) == 0 ||
              status.rfind("failed: non-finite state at step", 0) == 0)
      << status;
  EXPECT_TRUE(rec.contains("failed_element"));
  EXPECT_LT(rec["failed_at_step"].get<long>(), 100000);

  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen((opts.out_dir + "/trajectory.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0) << "trajectory.h5 not readable";
  const hid_t d = H5Dopen2(f, "/particles/tubes/position/value", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[3];
  ASSERT_EQ(H5Sget_simple_extent_ndims(sp), 3);
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  EXPECT_GE(dims[0], 2u);  // frames up to the failure
  EXPECT_EQ(dims[1], 20u);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);

  std::ifstream log(opts.out_dir + "/thermo.log");
  int lines = 0;
  for (std::string l; std::getline(log, l);) ++lines;
  EXPECT_GE(lines, 2);  // header and the rows before the failure
}
