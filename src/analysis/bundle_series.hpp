#pragma once
// The bundle statistics of a run over time (scene.analysis = "bundles"): at
// every thermo row, find_bundles on the positions then (bundle_analysis.hpp),
// giving thermo columns and, at the end, run.json "bundles": the series, the
// final bundle of each tube and the final size distribution. plot_run draws
// bundles.png (the series) and network.png (the final network by bundle).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/bundle_analysis.hpp"
#include "scene/scene.hpp"
#include "system/host_system.hpp"

namespace cntdem {

class BundleSeries {
 public:
  BundleSeries(const Scene& scene, const HostSystem& host);
  // Samples the positions (3n, A) in the box of those edges (A, periodic axes).
  void add(long step, double time_ps, const std::vector<double>& x, const std::array<double, 3>& box_length);
  // The thermo columns (name, unit, value) of the last sample (zeros before any).
  std::vector<std::pair<std::string, double>> columns() const;
  static std::vector<std::string> column_names() { return {"bundles", "tubes_per_bundle", "bundled_fraction"}; }
  nlohmann::json record() const;

 private:
  BundleParams params_;
  BundleBox box_;
  std::vector<int> tube_;
  int n_tubes_ = 0;
  std::vector<long> steps_;
  std::vector<double> times_, mean_, fraction_;
  std::vector<int> bundles_, largest_;
  BundleStats last_;
};

// The series for a scene with analysis = "bundles", else none.
std::optional<BundleSeries> bundle_series_for(const Scene& scene, const HostSystem& host);

}  // namespace cntdem
