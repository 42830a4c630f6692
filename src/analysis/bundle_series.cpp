#include "analysis/bundle_series.hpp"

namespace cntdem {

BundleSeries::BundleSeries(const Scene& scene, const HostSystem& host) : tube_(host.tube) {
  const TubeParams& p = host.types.at(0);
  // a little above the side-by-side spacing L0, well below a packed bundle's next shell (sqrt 3 L0)
  params_.contact_distance = scene.bundles.contact_distance > 0 ? scene.bundles.contact_distance : 1.1 * p.L0;
  params_.min_fraction = scene.bundles.min_fraction;
  for (int c = 0; c < 3; ++c) {
    box_.periodic[c] = host.box.given && host.box.periodic[c];
    box_.lo[c] = host.box.lo[c];
    box_.length[c] = host.box.hi[c] - host.box.lo[c];
  }
  n_tubes_ = static_cast<int>(host.tubes.size());
}

void BundleSeries::add(long step, double time_ps, const std::vector<double>& x,
                       const std::array<double, 3>& box_length) {
  BundleBox b = box_;
  for (int c = 0; c < 3; ++c)
    if (b.periodic[c]) b.length[c] = box_length[c];  // deform_box may have strained it
  last_ = find_bundles(x, tube_, n_tubes_, b, params_);
  steps_.push_back(step);
  times_.push_back(time_ps);
  bundles_.push_back(last_.bundles);
  largest_.push_back(last_.largest);
  mean_.push_back(last_.mean_tubes_per_bundle);
  fraction_.push_back(last_.fraction_in_bundles);
}

std::vector<std::pair<std::string, double>> BundleSeries::columns() const {
  return {{"bundles", static_cast<double>(last_.bundles)},
          {"tubes_per_bundle", last_.mean_tubes_per_bundle},
          {"bundled_fraction", last_.fraction_in_bundles}};
}

nlohmann::json BundleSeries::record() const {
  nlohmann::json j;
  j["type"] = "bundles";
  j["contact_distance_A"] = params_.contact_distance;
  j["min_fraction"] = params_.min_fraction;
  j["rule"] =
      "two tubes are bundled when at least min_fraction of either tube's elements lie within contact_distance of an "
      "element of the other (centre distance, minimum image); bundles are the connected components of 2 or more "
      "tubes";
  j["tubes"] = n_tubes_;
  j["samples"] = steps_.size();
  j["step"] = steps_;
  j["time_ps"] = times_;
  j["bundle_count"] = bundles_;
  j["largest_bundle"] = largest_;
  j["mean_tubes_per_bundle"] = mean_;
  j["fraction_in_bundles"] = fraction_;
  if (!steps_.empty()) {
    j["final"] = {{"bundles", last_.bundles},
                  {"largest", last_.largest},
                  {"mean_tubes_per_bundle", last_.mean_tubes_per_bundle},
                  {"fraction_in_bundles", last_.fraction_in_bundles},
                  {"bundled_pairs", last_.contact_pairs},
                  {"size_histogram", last_.size_histogram},
                  {"bundle_of_tube", last_.bundle_of_tube}};
  }
  return j;
}

std::optional<BundleSeries> bundle_series_for(const Scene& scene, const HostSystem& host) {
  if (scene.analysis != Analysis::Bundles) return std::nullopt;
  return BundleSeries(scene, host);
}

}  // namespace cntdem
