#pragma once
// Bundles: tubes grouped into connected components of the graph whose edges
// join tube pairs in side-by-side contact. Host-side, on element centres only,
// O(n) through a cell list, deterministic.
#include <array>
#include <vector>

namespace cntdem {

struct BundleBox {                                     // the box the positions live in
  std::array<double, 3> lo{0, 0, 0}, length{0, 0, 0};  // A; length only read along periodic axes
  std::array<bool, 3> periodic{false, false, false};
};

struct BundleParams {
  double contact_distance = 0;  // A: elements of two different tubes closer than this (centre distance, minimum
                                // image) are in contact; take it a little above the parallel-tube spacing L0
                                // (about 1.1 L0) and well below the next shell of a packed bundle (sqrt(3) L0)
  double min_fraction = 0.2;    // a tube pair is bundled when at least this fraction of the elements of either
                                // tube has a contact in the other (so a crossing, a few elements, is not)
};

struct BundleStats {
  std::vector<int> bundle_of_tube;   // per tube: its bundle id (0..bundles-1 for bundles of >= 2 tubes, ordered by
                                     // their lowest tube id), -1 for a tube in no bundle
  std::vector<long> size_histogram;  // size_histogram[k] = number of connected components of exactly k tubes
                                     // (k = 1 counts single tubes); size = largest+1
  int bundles = 0;                   // components of >= 2 tubes
  int largest = 0;                   // tubes in the largest component (1 if none bundled, 0 if no tubes)
  double mean_tubes_per_bundle = 0;  // mean size over the components of >= 2 tubes (0 if none)
  double fraction_in_bundles = 0;    // tubes in components of >= 2 tubes / all tubes
  long contact_pairs = 0;            // bundled tube pairs (edges of the graph)
};

// x: 3n positions (A), tube: n tube ids in [0, n_tubes). Throws std::invalid_argument on inconsistent sizes,
// tube ids out of range, non-finite positions, contact_distance <= 0 (or not finite), min_fraction outside
// (0, 1], or a periodic length that is not positive or is smaller than 2*contact_distance (minimum image would
// be ambiguous). The fraction test is inclusive: 6 of 30 elements pass min_fraction 0.2.
BundleStats find_bundles(const std::vector<double>& x, const std::vector<int>& tube, int n_tubes, const BundleBox& box,
                         const BundleParams& p);

}  // namespace cntdem
