// cntdem command line: run scenes, print tube parameters, make Fig. 3.
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "system/host_system.hpp"
#include "effects/effect_catalog.hpp"
#include "io/checkpoint_file.hpp"
#include "params/fig3.hpp"
#include "params/params_report.hpp"
#include "params/tube_params.hpp"
#include "run/bandwidth.hpp"
#include "run/device_info.hpp"
#include "run/kokkos_runtime.hpp"
#include "run/runner.hpp"
#include "run/subprocess.hpp"
#include "scene/scene.hpp"

#ifndef CNTDEM_TOOLS_DIR
#define CNTDEM_TOOLS_DIR "tools"
#endif

using namespace cntdem;

namespace {

const char* kUsage =
    "cntdem - distinct-element simulation of carbon nanotube systems\n"
    "\n"
    "usage: cntdem <command> [options]\n"
    "\n"
    "commands:\n"
    "  run [SCENE.toml]   run a scene (no argument: the paper's ring, Fig. 2)\n"
    "  params             print every derived parameter of a tube (Tables 1-3)\n"
    "  fig3               write the data and picture of the paper's Fig. 3\n"
    "  generate SCENE     build a generator scene's system and report it (no run)\n"
    "  accuracy           the accuracy/cost study of the model options\n"
    "  effects            list the effects a scene can ask for: sections, keys, units, energies\n"
    "  backends           list the backends compiled into this binary, and their hardware\n"
    "  bandwidth          measure the memory copy bandwidth of a backend (GPU: device to device)\n"
    "\n"
    "'cntdem <command> --help' describes each command's options.\n";

const char* kRunUsage =
    "usage: cntdem run [SCENE.toml] [options]\n"
    "\n"
    "Runs a scene file (see configs/ and docs/scene_reference.md): a regular\n"
    "file of at most 64 MiB. Without a scene it runs the built-in paper ring\n"
    "(configs/ring.toml).\n"
    "\n"
    "options:\n"
    "  --backend B    serial | openmp | cuda (default: the best CPU backend)\n"
    "  --threads N    host threads for the openmp backend (default: all cores)\n"
    "  --out DIR      output folder (default: out/<scene name>; not empty); a previous\n"
    "                 run's files there are moved into DIR/previous.N first\n"
    "  --overwrite    delete a previous run's files in DIR instead of keeping them\n"
    "  --restart CKPT continue from a checkpoint (DIR/checkpoint.h5 of a run); without\n"
    "                 SCENE the scene stored in the checkpoint is used, with SCENE it\n"
    "                 must be the same scene\n"
    "  --checkpoint-every N  steps between checkpoints (default: [output]\n"
    "                 checkpoint_every, or about 10 over the run)\n"
    "  --quiet        no progress lines\n"
    "  --no-plots     skip the PNG pictures (tools/plot_run.py, run by /usr/bin/python3\n"
    "                 or python3 from PATH; if it fails, a warning, and the run still\n"
    "                 succeeds)\n"
    "  --profile      per-kernel times in run.json (\"kernels\"); fences every kernel\n"
    "                 group, which slows GPU runs (also [output] profile = true)\n"
    "  --set K=V      override a scene value before validation (repeatable), e.g.\n"
    "                 --set generator.elements=1000000  --set stage[0].steps=200\n"
    "                 --set output.h5md=false  --set 'vdw.skin=\"5 A\"' (a value that\n"
    "                 is not TOML, like 5 A, is taken as a string). V is one value:\n"
    "                 no newlines or other control characters. DIR/scene.toml holds\n"
    "                 the scene with the overrides, so it reruns the same scene\n"
    "\n"
    "outputs in DIR: trajectory.h5 (H5MD 1.1), trajectory.xdmf (ParaView),\n"
    "trajectory.dump (LAMMPS dump for OVITO), thermo.log, run.json (run record),\n"
    "scene.toml (the scene as run), checkpoint.h5 (the last checkpoint; on a\n"
    "failure, the last good state), energy_history.png, configuration.png,\n"
    "  force_strain.png (scenes with fracture: the pulled end's force against the strain),\n"
    "  moment_curvature.png (analysis bending: the end moment against the curvature),\n"
    "  stress_strain.png (scenes with deform_box: the stress against the box strain)\n";

const char* kParamsUsage =
    "usage: cntdem params [--preset NAME | --walls \"n,m n,m ...\"] [--cells N]\n"
    "\n"
    "Prints the element, parallel-bond and vdW parameters derived from the\n"
    "inputs, with units. Default: --preset paper-mwcnt (the paper's Tables 1-3).\n"
    "  --preset NAME   a tube preset (paper-mwcnt)\n"
    "  --walls LIST    wall chiralities, inner to outer, e.g. \"5,5 10,10 15,15\"\n"
    "                  (moduli from shell theory)\n"
    "  --cells N       translational cells per element (default 2)\n";

const char* kFig3Usage =
    "usage: cntdem fig3 [--out DIR]\n"
    "\n"
    "Writes DIR/fig3.csv (V(D) by Eq. 2, numerical integration, and Eq. 1 for three\n"
    "tube radii) and DIR/fig3.png (tools/plot_fig3.py, run by /usr/bin/python3 or\n"
    "python3 from PATH; if it fails, a warning, and the command still succeeds).\n"
    "Default DIR: out/fig3; --out needs a non-empty folder name.\n";

const char* kGenerateUsage =
    "usage: cntdem generate SCENE.toml [--set K=V]...\n"
    "\n"
    "Builds the system of a scene (a [generator] scene: film, bundle, agglomerate)\n"
    "on the host and prints what was made: elements, tubes, box, generation time.\n"
    "--set overrides scene values as for 'cntdem run'.\n";
const char* kAccuracyUsage =
    "usage: cntdem accuracy [--quick] [--out DIR] [--jobs N] [--threads N] [--settings a,b] [--observables a,b]\n"
    "\n"
    "Runs every knob setting (vdW energy, pair rule, cutoff, skin, bond formulation,\n"
    "integrator, time step, coarse-graining, relaxation, precision) on the study's\n"
    "observables and writes DIR/accuracy.{md,csv,json}, pareto.png and fig3.png.\n"
    "Full mode takes ~15-25 min on 2 cores; --quick (~1-2 min) is the CI smoke test.\n"
    "Default DIR: out/accuracy (out/accuracy-quick). The driver is\n"
    "perf/accuracy/accuracy.py (Python 3, numpy, matplotlib; /usr/bin/python3 or\n"
    "python3 from PATH); it runs this binary. The options are passed to it as\n"
    "given, and its exit status is this command's.\n";
const char* kBandwidthUsage =
    "usage: cntdem bandwidth [--backend B] [--mib N] [--reps R] [--threads N] [--out FILE]\n"
    "\n"
    "Copies a View of N MiB into another one in the backend's memory space, R times\n"
    "after a warm-up, by Kokkos::deep_copy and by a Kokkos copy kernel, checks the\n"
    "copies, and reports bytes read + written per second (median and best).\n"
    "The ceiling that per-kernel bandwidths are compared with.\n"
    "  --backend B   serial | openmp | cuda (default: the best CPU backend)\n"
    "  --mib N       size of each View in MiB (default 1024 on cuda, 256 on CPUs); the\n"
    "                two Views must fit in the backend's free memory (host: MemAvailable;\n"
    "                cuda: the GPU's free memory), else it is refused before allocating\n"
    "  --reps R      timed repetitions (default 20)\n"
    "  --out FILE    also write the JSON record to FILE (not empty)\n";

[[noreturn]] void usage_error(const std::string& msg, const char* usage) {
  std::cerr << "cntdem: " << msg << "\n\n" << usage;
  std::exit(2);
}

bool wants_help(const std::vector<std::string>& a) {
  for (const auto& s : a)
    if (s == "--help" || s == "-h") return true;
  return false;
}

int cmd_run(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kRunUsage;
    return 0;
  }
  RunOptions opts;
  std::string scene_path, out;
  std::vector<std::string> overrides;
  int threads = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) usage_error(a + " needs a value", kRunUsage);
      return args[++i];
    };
    if (a == "--backend")
      opts.backend = value();
    else if (a == "--threads") {
      const std::string v = value();
      char* end = nullptr;
      const long t = std::strtol(v.c_str(), &end, 10);
      if (*end || t < 1 || t > 4096)
        usage_error("--threads must be an integer in [1, 4096], got '" + v + "'", kRunUsage);
      threads = static_cast<int>(t);
    } else if (a == "--out") {
      out = value();
      if (out.empty()) usage_error("--out needs a folder name, got an empty one", kRunUsage);
    } else if (a == "--restart") {
      opts.restart = value();
      if (opts.restart.empty()) usage_error("--restart needs a checkpoint file, got an empty name", kRunUsage);
    } else if (a == "--overwrite")
      opts.overwrite = true;
    else if (a == "--checkpoint-every") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 1)
        usage_error("--checkpoint-every must be a positive integer, got '" + v + "'", kRunUsage);
      opts.checkpoint_every = n;
    } else if (a == "--quiet")
      opts.quiet = true;
    else if (a == "--no-plots")
      opts.plots = false;
    else if (a == "--profile")
      opts.profile = true;
    else if (a == "--set")
      overrides.push_back(value());
    else if (a.empty())
      usage_error("the scene file name is empty", kRunUsage);
    else if (a[0] == '-')
      usage_error("unknown option " + a, kRunUsage);
    else if (scene_path.empty())
      scene_path = a;
    else
      usage_error("more than one scene given", kRunUsage);
  }
  try {
    resolve_backend(opts.backend);
    // a restart without a scene continues the scene stored in the checkpoint
    const Scene scene = !scene_path.empty()     ? load_scene_file(scene_path, overrides)
                        : !opts.restart.empty() ? parse_scene(io::read_checkpoint(opts.restart).scene_text,
                                                              opts.restart + " (its stored scene)", overrides)
                                                : builtin_ring_scene(overrides);
    opts.out_dir = out.empty() ? "out/" + scene.name : out;
    initialize_kokkos(threads);
    int rc = 0;
    try {
      const auto rec = run_scene(scene, opts);
      if (rec.contains("interrupted")) {
        // the shell's convention: 128 + the signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP)
        const int sig = rec["interrupted"]["signal_number"].get<int>();
        std::cerr << "cntdem: " << rec["status"].get<std::string>() << "; "
                  << (rec["interrupted"]["checkpoint"].is_null()
                          ? std::string("checkpoints are off, so it cannot be continued")
                          : "continue it with: cntdem run --restart " +
                                rec["interrupted"]["checkpoint"].get<std::string>() + " --out " + opts.out_dir +
                                " (this run's files are then kept in previous.N)")
                  << "\n";
        rc = 128 + sig;
      } else if (!opts.quiet) {
        std::cout << "\nrun record: " << opts.out_dir << "/run.json\n";
        std::cout << "element-steps/s: " << rec.value("element_steps_per_s", 0.0) << " on "
                  << rec["backend"].get<std::string>() << " (" << rec["threads"] << " threads), wall "
                  << rec.value("wall_time_s", 0.0) << " s\n";
        if (rec.contains("analysis")) std::cout << "analysis: " << rec["analysis"].dump(2) << "\n";
      }
    } catch (const std::exception& e) {
      std::cerr << "cntdem: run failed: " << e.what() << "\n";
      if (std::filesystem::exists(opts.out_dir + "/run.json"))
        std::cerr << "(outputs so far are in " << opts.out_dir << ")\n";
      rc = 1;
    }
    finalize_kokkos();
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "cntdem: " << e.what() << "\n";
    return 1;
  }
}

int cmd_generate(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kGenerateUsage;
    return 0;
  }
  std::string scene_path;
  std::vector<std::string> overrides;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--set") {
      if (i + 1 >= args.size()) usage_error("--set needs a value", kGenerateUsage);
      overrides.push_back(args[++i]);
    } else if (args[i].empty())
      usage_error("the scene file name is empty", kGenerateUsage);
    else if (args[i][0] == '-')
      usage_error("unknown option " + args[i], kGenerateUsage);
    else if (scene_path.empty())
      scene_path = args[i];
    else
      usage_error("more than one scene given", kGenerateUsage);
  }
  if (scene_path.empty()) usage_error("a scene file is required", kGenerateUsage);
  try {
    const Scene scene = load_scene_file(scene_path, overrides);
    const auto t0 = std::chrono::steady_clock::now();
    const HostSystem h = build_system(scene);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "elements: " << h.n << "\ntubes: " << h.tubes.size() << "\nbonds: " << h.bonds.size()
              << "\nbuild time: " << seconds << " s\n";
    if (h.box.given) {
      std::cout << "box:";
      for (int c = 0; c < 3; ++c)
        std::cout << " [" << h.box.lo[c] << ", " << h.box.hi[c] << ")" << (h.box.periodic[c] ? "p" : "");
      std::cout << " A (p: periodic)\n";
    }
    if (!h.generated.type.empty())
      std::cout << "generator: " << h.generated.type << ", requested " << h.generated.requested << ", seed "
                << h.generated.seed << "; " << h.generated.notes << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cntdem generate: " << e.what() << "\n";
    return 1;
  }
}

int cmd_params(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kParamsUsage;
    return 0;
  }
  std::string preset = "paper-mwcnt", walls;
  int cells = 2;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) usage_error(args[i] + " needs a value", kParamsUsage);
      return args[++i];
    };
    if (args[i] == "--preset")
      preset = value();
    else if (args[i] == "--walls")
      walls = value();
    else if (args[i] == "--cells") {
      const std::string v = value();
      char* end = nullptr;
      cells = static_cast<int>(std::strtol(v.c_str(), &end, 10));
      if (*end || cells < 1 || cells > 64) usage_error("--cells must be an integer in [1, 64]", kParamsUsage);
    } else
      usage_error("unknown option " + args[i], kParamsUsage);
  }
  try {
    TubeParams p;
    if (!walls.empty()) {
      std::vector<std::pair<int, int>> w;
      std::istringstream in(walls);
      std::string tok;
      while (in >> tok) {
        int n = 0, m = 0;
        char comma = 0;
        std::istringstream t(tok);
        if (!(t >> n >> comma >> m) || comma != ',')
          usage_error("--walls expects chiralities like \"5,5 10,10\", got '" + tok + "'", kParamsUsage);
        w.emplace_back(n, m);
      }
      p = tube_from_walls(w, cells, ModuliSource::ShellTheory);
    } else {
      p = tube_preset(preset, cells);
    }
    std::cout << params_report(p);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cntdem params: " << e.what() << "\n";
    return 1;
  }
}

int cmd_fig3(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kFig3Usage;
    return 0;
  }
  std::string dir = "out/fig3";
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out") {
      if (i + 1 >= args.size()) usage_error("--out needs a value", kFig3Usage);
      dir = args[++i];
      if (dir.empty()) usage_error("--out needs a folder name, got an empty one", kFig3Usage);
    } else {
      usage_error("unknown option " + args[i], kFig3Usage);
    }
  }
  try {
    std::filesystem::create_directories(dir);
    write_fig3_csv(dir + "/fig3.csv");
    std::cout << "wrote " << dir << "/fig3.csv\n";
    // the picture is optional: a missing interpreter or a failed script is a warning
    const std::string script = std::string(CNTDEM_TOOLS_DIR) + "/plot_fig3.py";
    const std::string py = find_python();
    std::string why;
    if (py.empty())
      std::cerr << "warning: no python3 found (/usr/bin/python3 or in PATH); " << dir << "/fig3.png not written\n";
    else if (run_program({py, script, path_argument(dir + "/fig3.csv"), path_argument(dir + "/fig3.png")}, false,
                         &why) != 0)
      std::cerr << "warning: plotting failed (" << script << ": " << why << "); " << dir << "/fig3.csv is complete\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cntdem fig3: " << e.what() << "\n";
    return 1;
  }
}

// The study is a Python driver that writes scenes and runs this very binary;
// its exit status is this command's.
int cmd_accuracy(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kAccuracyUsage;
    return 0;
  }
  const std::string py = find_python();
  if (py.empty()) {
    std::cerr << "cntdem accuracy: no python3 found (/usr/bin/python3 or in PATH); the study needs Python 3\n";
    return 1;
  }
  std::vector<std::string> argv{py, std::string(CNTDEM_SOURCE_DIR) + "/perf/accuracy/accuracy.py"};
  std::error_code ec;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (!ec) {
    argv.push_back("--cntdem");
    argv.push_back(self);
  }
  argv.insert(argv.end(), args.begin(), args.end());
  std::string why;
  const int rc = run_program(argv, false, &why);
  if (rc != 0) std::cerr << "warning: the accuracy study did not complete (" << argv[1] << ": " << why << ")\n";
  return rc < 0 ? 1 : rc;
}

int cmd_bandwidth(const std::vector<std::string>& args) {
  if (wants_help(args)) {
    std::cout << kBandwidthUsage;
    return 0;
  }
  std::string backend = "default", out;
  double mib = 0;
  int reps = 20, threads = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) usage_error(a + " needs a value", kBandwidthUsage);
      return args[++i];
    };
    auto number = [&](double lo, double hi) {
      const std::string v = value();
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (*end || !(x >= lo && x <= hi))
        usage_error(
            a + " must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'",
            kBandwidthUsage);
      return x;
    };
    if (a == "--backend")
      backend = value();
    else if (a == "--mib")
      mib = number(1, 65536);
    else if (a == "--reps")
      reps = static_cast<int>(number(1, 10000));
    else if (a == "--threads")
      threads = static_cast<int>(number(1, 4096));
    else if (a == "--out") {
      out = value();
      if (out.empty()) usage_error("--out needs a file name, got an empty one", kBandwidthUsage);
    } else
      usage_error("unknown option " + a, kBandwidthUsage);
  }
  try {
    const std::string b = resolve_backend(backend);
    if (mib <= 0) mib = b == "cuda" ? 1024 : 256;
    initialize_kokkos(threads);
    int rc = 0;
    try {
      const auto rec = measure_copy_bandwidth(b, mib, reps);
      std::printf("copy bandwidth on %s (%s), %.0f MiB per View, %d repetitions, bytes read + written:\n", b.c_str(),
                  rec["device"].get<std::string>().c_str(), mib, reps);
      for (const auto& [name, m] : rec["methods"].items())
        std::printf("  %-12s %9.1f GB/s median  %9.1f GB/s best  (%.3f ms median)\n", name.c_str(),
                    m["GB_per_s_median"].get<double>(), m["GB_per_s_best"].get<double>(),
                    1e3 * m["median_s"].get<double>());
      if (!out.empty()) {
        std::ofstream f(out);
        if (!f) throw std::runtime_error("--out " + out + ": cannot write it (" + std::strerror(errno) + ")");
        f << rec.dump(2) << "\n";
      }
    } catch (const std::exception& e) {
      std::cerr << "cntdem bandwidth: " << e.what() << "\n";
      rc = 1;
    }
    finalize_kokkos();
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "cntdem bandwidth: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  if (cmd == "run") return cmd_run(args);
  if (cmd == "params") return cmd_params(args);
  if (cmd == "generate") return cmd_generate(args);
  if (cmd == "fig3") return cmd_fig3(args);
  if (cmd == "accuracy") return cmd_accuracy(args);
  if (cmd == "bandwidth") return cmd_bandwidth(args);
  if (cmd == "effects") {
    if (wants_help(args)) {
      std::cout << "usage: cntdem effects\n\nLists every effect a scene can ask for, with its scene section, keys "
                   "(type, unit, range, default), where it runs and the energies it contributes.\n";
      return 0;
    }
    if (!args.empty()) usage_error("effects takes no arguments", kUsage);
    std::cout << describe_effects();
    return 0;
  }
  if (cmd == "backends") {
    for (const auto& b : available_backends()) std::cout << describe_backend(b) << "\n";
    return 0;
  }
  usage_error("unknown command '" + cmd + "'", kUsage);
}
