#pragma once
// The files a run streams as it goes, behind one interface: each writer
// names its files (so a previous run's copies are kept and planted links
// refused, run_output_files()), takes frames and thermo samples, and is
// finished however the run ends. The run record and the checkpoint are
// rewritten whole (atomically) by the run loop instead.
#include <memory>
#include <string>
#include <vector>

#include "io/frame.hpp"
#include "io/h5md_writer.hpp"
#include "io/lammps_dump.hpp"
#include "io/output_folder.hpp"
#include "io/thermo_log.hpp"
#include "io/xdmf_writer.hpp"
#include "run/simulation.hpp"

namespace cntdem {

class RunWriter {
 public:
  virtual ~RunWriter() = default;
  virtual bool wants_frames() const { return false; }
  virtual void frame(const io::Frame&) {}
  virtual void thermo(const Thermo&) {}
  // An event an effect reports (e.g. a bond that broke), as one line of text.
  virtual void note(const std::string&) {}
  // Brings every file up to date (the end of a run, completed or not).
  virtual void finish() {}
};

// thermo.log's value columns: time, the pipeline's energies, then the rest.
inline std::vector<std::string> thermo_columns(const Thermo& t) {
  std::vector<std::string> c{"time[ps]"};
  for (const auto& [name, e] : t.energies) c.push_back("E_" + name + "[eV]");
  for (const auto& x : t.extras) c.push_back(x.name + "[" + x.unit + "]");
  for (const char* rest :
       {"E_kin_trans[eV]", "E_kin_rot[eV]", "E_total[eV]", "F_max[eV/A]", "F_rms[eV/A]", "M_max[eV]"})
    c.push_back(rest);
  return c;
}
inline std::vector<double> thermo_values(const Thermo& t) {
  std::vector<double> v{t.time};
  for (const auto& [name, e] : t.energies) v.push_back(e);
  for (const auto& x : t.extras) v.push_back(x.value);
  for (double x : {t.obs.kinetic_translational, t.obs.kinetic_rotational, t.total(), t.obs.max_residual_force,
                   t.obs.rms_residual_force, t.obs.max_residual_torque})
    v.push_back(x);
  return v;
}

// trajectory.h5 (H5MD: frames and observables) with its XDMF sidecar.
class H5mdRunWriter final : public RunWriter {
 public:
  static std::vector<std::string> file_names() { return {"trajectory.h5", "trajectory.xdmf", "trajectory.xdmf.tmp"}; }
  H5mdRunWriter(const io::OutputFolder& folder, const io::StaticData& st)
      : h5_(folder.file("trajectory.h5"), st), xdmf_(folder.file("trajectory.xdmf"), "trajectory.h5", st.n) {}
  bool wants_frames() const override { return true; }
  void frame(const io::Frame& f) override {
    h5_.write_frame(f);
    xdmf_.add_frame(f.step, f.time);
  }
  void thermo(const Thermo& t) override {
    std::vector<std::pair<std::string, double>> obs;
    std::vector<std::string> units;
    for (const auto& [name, e] : t.energies) obs.push_back({name + "_energy", e}), units.push_back("eV");
    obs.push_back({"kinetic_energy", t.kinetic()}), units.push_back("eV");
    obs.push_back({"total_energy", t.total()}), units.push_back("eV");
    obs.push_back({"max_residual_force", t.obs.max_residual_force}), units.push_back("eV Angstrom-1");
    for (const auto& x : t.extras) obs.push_back({x.name, x.value}), units.push_back(x.unit);
    h5_.write_observables(t.step, t.time, obs, units);
  }
  void finish() override {
    xdmf_.flush();  // first: it may be what failed, and the .h5 must close either way
    h5_.close();
  }

 private:
  io::H5mdWriter h5_;
  io::XdmfWriter xdmf_;
};

// trajectory.dump, LAMMPS dump custom.
class DumpRunWriter final : public RunWriter {
 public:
  static std::vector<std::string> file_names() { return {"trajectory.dump"}; }
  DumpRunWriter(const io::OutputFolder& folder, const io::StaticData& st)
      : dump_(folder.create_stream("trajectory.dump"), folder.file("trajectory.dump"), st) {}
  bool wants_frames() const override { return true; }
  void frame(const io::Frame& f) override { dump_.write_frame(f); }

 private:
  io::LammpsDump dump_;
};

// thermo.log, fixed columns.
class ThermoRunWriter final : public RunWriter {
 public:
  static std::vector<std::string> file_names() { return {"thermo.log"}; }
  ThermoRunWriter(const io::OutputFolder& folder, const Thermo& layout)
      : log_(folder.create_stream("thermo.log"), folder.file("thermo.log"), thermo_columns(layout)) {}
  void thermo(const Thermo& t) override { log_.write(t.step, thermo_values(t)); }
  void note(const std::string& text) override { log_.note(text); }

 private:
  io::ThermoLog log_;
};

// Every file a run may write into its folder (temporary names included):
// the records the loop rewrites whole, the writers' files, the pictures.
inline const std::vector<std::string>& run_output_files() {
  static const std::vector<std::string> files = [] {
    std::vector<std::string> f{"run.json",
                               "run.json.tmp",
                               "scene.toml",
                               "scene.toml.tmp",
                               "kokkos_configuration.txt",
                               "kokkos_configuration.txt.tmp",
                               "checkpoint.h5",
                               "checkpoint.h5.tmp"};
    for (const auto& names : {H5mdRunWriter::file_names(), DumpRunWriter::file_names(), ThermoRunWriter::file_names()})
      f.insert(f.end(), names.begin(), names.end());
    for (const char* png : {"energy_history.png", "energy_history.png.tmp", "configuration.png",
                            "configuration.png.tmp", "force_strain.png", "force_strain.png.tmp"})
      f.push_back(png);
    return f;
  }();
  return files;
}

}  // namespace cntdem
