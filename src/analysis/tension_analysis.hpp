#pragma once
// The stress-strain record of a run whose stages strain the box (deform_box):
// at every health check of a deforming stage, the box's engineering strain
// along the deformed axis (from its length at the first such check) and the
// stress along it; at the end the modulus (the least-squares slope of the
// first fifth of the curve up to its peak), the strength (the peak stress)
// and the strain there. run.json "tension"; stress_strain.png.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace cntdem {

class TensionSeries {
 public:
  explicit TensionSeries(int axis) : axis_(axis) {}
  int axis() const { return axis_; }
  void add(long step, double box_length, double stress_GPa);
  nlohmann::json record() const;

 private:
  int axis_;
  double length0_ = 0;
  std::vector<long> steps_;
  std::vector<double> strain_, stress_;
};

// The series for a scene with a deform_box stage (its first one's axis), else none.
std::optional<TensionSeries> tension_series_for(const Scene& scene);

}  // namespace cntdem
