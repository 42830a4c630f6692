#pragma once
// Geometry of a tube closed into a ring: best-fit circle (plane by PCA, then a
// geometric least-squares circle), curvature, overlap of the two ends.
#include <vector>

namespace cntdem {

struct RingAnalysis {
  double radius = 0;                  // A, fitted circle through the element centres
  double curvature = 0;               // 1/A, = 1/radius
  double max_local_curvature = 0;     // 1/A, largest bend angle per spacing along the chain
  double turning_angle = 0;           // rad, polar angle swept by the chain around the centre
  double overlap_length = 0;          // A, (turning angle - 2 pi) * radius
  int elements_in_contact = 0;        // elements with a vdW pair
  double contact_overlap_length = 0;  // A, half the contact elements times the spacing
  double out_of_plane_rms = 0;        // A
  double fit_rms = 0;                 // A, rms distance of centres from the circle (in plane)
  bool closed = false;                // turning angle > 2 pi and ends in vdW contact
};

// x: n*3 element centres of the whole system; the tube occupies ids
// [first, first + count). contacts: per-element vdW pair counts (may be empty).
RingAnalysis analyze_ring(const std::vector<double>& x, int first, int count, double spacing,
                          const std::vector<int>& contacts);

// Mean centre distance between two parallel tubes, over the elements of tube a
// away from its ends (the middle half), to the nearest element of tube b.
double mean_pair_spacing(const std::vector<double>& x, int first_a, int count_a, int first_b, int count_b);

}  // namespace cntdem
