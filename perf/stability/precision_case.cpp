// Stability case 11: what [precision] forces = "mixed" does to long runs, on a
// chosen backend. Writes Markdown to stdout and, with --json FILE, the numbers as JSON;
// perf/stability/case11_precision.sh collects them under perf/results/stability/.
//   precision_case [--backend serial|openmp|cuda] [--quick] [--json FILE]
//   precision_case --refusals DIR    (which scenes in DIR mixed precision refuses, and why)
// (a) the bent tube of case 2, undamped, 10^6 steps at 9 fs, double vs mixed: fluctuation
//     and secular drift of the total energy, both bond formulations;
// (b) the energy fluctuation against dt, double vs mixed, 9 fs down to 0.09 fs: where the
//     float evaluation's noise takes over from the integrator's second-order error.
// The measurement is tests/stability_cases.hpp's bending_energy, the code case 2 uses.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <dirent.h>
#include <cstring>
#include <string>
#include <vector>

#include "run/kokkos_runtime.hpp"
#include "run/precision_policy.hpp"
#include "run/run_environment.hpp"
#include "stability_cases.hpp"

using namespace cntdem;
using namespace cntdem::testing;

namespace {

bool quick = false;
std::string json;

void add_json(const std::string& item) { json += (json.empty() ? "" : ",\n") + item; }

// A run the stability guard stops (the incremental law pumps energy into an undamped bent
// tube, case 2) is a result, not a crash: NaN fields and the guard's message on stderr.
template <class E>
EnergyRun timed(const char* f, double dt_fs, double ps, long every, const char* precision, double& seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  EnergyRun r;
  try {
    r = bending_energy<E>(f, "velocity_verlet", dt_fs, ps, every, precision);
  } catch (const std::exception& e) {
    r.mean = r.fluctuation = r.drift = std::nan("");
    std::fprintf(stderr, "%s/%s at %g fs: %s\n", f, precision, dt_fs, e.what());
    std::printf("\n(%s, %s, %g fs: stopped: %s)\n\n", f, precision, dt_fs, e.what());
  }
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

template <class E>
void long_runs() {
  const double ps = quick ? 90.0 : 9000.0;  // 10^6 steps at 9 fs (quick: 10^4)
  const long every = 10;
  std::printf(
      "### (a) Long undamped run\n\nFree 20-element tube set bending (case 2's scene, E ~ 184 eV), velocity "
      "Verlet at 9 fs, %.0f ps (%ld steps), total energy sampled every %ld steps. Fluctuation = max - min; "
      "drift = fitted linear change over the run; the drift counts as secular when it exceeds 0.1 x the "
      "fluctuation (case 2's criterion).\n\n",
      ps, std::lround(ps / 9e-3), every);
  std::printf(
      "| bonds | forces | E (eV) | fluctuation (eV) | drift (eV) | drift / fluctuation | wall (s) |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const char* f : {"total", "incremental"})
    for (const char* prec : {"double", "mixed"}) {
      double sec = 0;
      const EnergyRun r = timed<E>(f, 9.0, ps, every, prec, sec);
      std::printf("| %s | %s | %.6f | %.3e | %.3e | %.2e | %.1f |\n", f, prec, r.mean, r.fluctuation, r.drift,
                  r.drift / r.fluctuation, sec);
      char b[400];
      std::snprintf(
          b, sizeof b,
          "{\"part\": \"long\", \"bonds\": \"%s\", \"forces\": \"%s\", \"dt_fs\": 9, \"ps\": %.1f, \"steps\": %ld, "
          "\"E\": %.10g, \"fluctuation\": %.6e, \"drift\": %.6e, \"wall_s\": %.3f}",
          f, prec, ps, std::lround(ps / 9e-3), r.mean, r.fluctuation, r.drift, sec);
      add_json(b);
    }
  std::printf("\n");
}

template <class E>
void dt_series() {
  const double ps = quick ? 9.0 : 22.5;  // the same simulated span for every dt
  std::printf(
      "### (b) Energy fluctuation against dt\n\nSame scene, %.0f ps per run, every step sampled. The "
      "integrator's fluctuation falls as dt^2 (ratio 4 per halving); the mixed run's stops falling where the "
      "float laws' energy noise (~gamma E_bond, gamma = 1.4e-6) takes over.\n\n",
      ps);
  std::printf(
      "| bonds | dt (fs) | double fluctuation (eV) | mixed fluctuation (eV) | mixed / double | "
      "double ratio to dt/2 | mixed ratio to dt/2 |\n|---|---|---|---|---|---|---|\n");
  for (const char* f : {"total", "incremental"}) {
    const std::vector<double> dts{9.0, 4.5, 0.9, 0.45, 0.18, 0.09};
    std::vector<double> fd, fm;
    for (double dt : dts) {
      if (quick && dt < 0.4) break;
      double sd = 0, sm = 0;
      fd.push_back(timed<E>(f, dt, ps, 1, "double", sd).fluctuation);
      fm.push_back(timed<E>(f, dt, ps, 1, "mixed", sm).fluctuation);
    }
    for (std::size_t k = 0; k < fd.size(); ++k) {
      const bool pair = k % 2 == 0 && k + 1 < fd.size();
      char rd[32] = "", rm[32] = "";
      if (pair) {
        std::snprintf(rd, sizeof rd, "%.3f", fd[k] / fd[k + 1]);
        std::snprintf(rm, sizeof rm, "%.3f", fm[k] / fm[k + 1]);
      }
      std::printf("| %s | %g | %.3e | %.3e | %.4f | %s | %s |\n", f, dts[k], fd[k], fm[k], fm[k] / fd[k], rd, rm);
      char b[320];
      std::snprintf(b, sizeof b,
                    "{\"part\": \"dt\", \"bonds\": \"%s\", \"dt_fs\": %g, \"ps\": %.1f, \"fluctuation_double\": %.6e, "
                    "\"fluctuation_mixed\": %.6e}",
                    f, dts[k], ps, fd[k], fm[k]);
      add_json(b);
    }
  }
  std::printf("\n");
}

// Every scene in dir, switched to mixed: its stop tolerances against the float floor, and
// whether the run is refused (generator scenes at 1000 elements: the floor does not depend
// on the size).
void refusals(const std::string& dir) {
  std::vector<std::string> files;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.substr(n.size() - 5) == ".toml") files.push_back(n);
    }
    closedir(d);
  }
  std::sort(files.begin(), files.end());
  std::printf(
      "### (c) Where mixed is refused\n\nEvery scene in configs/ with `--set precision.forces=\"mixed\"`: "
      "the stop tolerances it asks for, the float resolution of the residual there "
      "(src/run/precision_policy.hpp), and the verdict.\n\n");
  std::printf("| scene | until_max_force (eV/A) | float floor (eV/A) | mixed |\n|---|---|---|---|\n");
  for (const std::string& f : files) {
    std::vector<std::string> ov{"precision.forces=\"mixed\""};
    Scene sc;
    try {
      sc = load_scene_file(dir + "/" + f, ov);
      if (sc.generator.type != GeneratorType::None) {
        ov.push_back("generator.elements=1000");
        sc = load_scene_file(dir + "/" + f, ov);
      }
    } catch (const std::exception& e) {
      std::printf("| %s | | | scene error: %s |\n", f.c_str(), e.what());
      continue;
    }
    const HostSystem h = build_system(sc);
    double dtc = 1e300;
    for (const auto& t : h.types) dtc = std::min(dtc, t.dt_critical);
    std::string tols, floors, verdict = "runs";
    for (std::size_t k = 0; k < sc.stages.size(); ++k) {
      if (sc.stages[k].until_max_force <= 0) continue;
      char b[64];
      std::snprintf(b, sizeof b, "%s%.0e", tols.empty() ? "" : ", ", sc.stages[k].until_max_force);
      tols += b;
      std::snprintf(b, sizeof b, "%s%.2e", floors.empty() ? "" : ", ", mixed_residual_floor(sc, h, k));
      floors += b;
    }
    try {
      check_mixed_precision(sc, h, choose_time_step(sc, h), dtc);
    } catch (const SceneError& e) {
      const std::string w = e.what();
      verdict = "**refused**: `" + w.substr(w.find(": '") + 2, w.find("': ") - w.find(": '") - 1) + "`";
    }
    std::printf("| %s | %s | %s | %s |\n", f.c_str(), tols.empty() ? "-" : tols.c_str(),
                floors.empty() ? "-" : floors.c_str(), verdict.c_str());
    char b[512];
    std::snprintf(b, sizeof b,
                  "{\"part\": \"refusal\", \"scene\": \"%s\", \"tolerances\": \"%s\", \"floors\": \"%s\", "
                  "\"refused\": %s}",
                  f.c_str(), tols.c_str(), floors.c_str(), verdict == "runs" ? "false" : "true");
    add_json(b);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string backend = "serial", json_path, configs;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[k], "--refusals") && k + 1 < argc)
      configs = argv[++k];
    else if (!std::strcmp(argv[k], "--backend") && k + 1 < argc)
      backend = argv[++k];
    else if (!std::strcmp(argv[k], "--json") && k + 1 < argc)
      json_path = argv[++k];
    else {
      std::fprintf(stderr,
                   "usage: precision_case [--backend serial|openmp|cuda] [--quick] [--json FILE] [--refusals DIR]\n");
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a partial report survives an abort
  initialize_kokkos(-1);
  int rc = -1;
  std::printf("<!-- %s, git %s, %s, backend %s -->\n", cpu_model().c_str(), git_hash().c_str(), now_iso8601().c_str(),
              backend.c_str());
  auto run = [&](auto tag) {
    using E = decltype(tag);
    if (!configs.empty()) {
      refusals(configs);
      return 0;
    }
    long_runs<E>();
    dt_series<E>();
    return 0;
  };
#if defined(KOKKOS_ENABLE_SERIAL)
  if (backend == "serial") rc = run(Kokkos::Serial{});
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
  if (backend == "openmp") rc = run(Kokkos::OpenMP{});
#endif
#if defined(KOKKOS_ENABLE_CUDA)
  if (backend == "cuda") rc = run(Kokkos::Cuda{});
#endif
  if (rc < 0) {
    std::fprintf(stderr, "backend '%s' is not compiled into this binary (serial, openmp, cuda)\n", backend.c_str());
    rc = 2;
  }
  if (!json_path.empty() && rc == 0) {
    if (FILE* f = std::fopen(json_path.c_str(), "w")) {
      std::fprintf(f, "[\n%s\n]\n", json.c_str());
      std::fclose(f);
    }
  }
  finalize_kokkos();
  return rc;
}
