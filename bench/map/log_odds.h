// Log-odds arithmetic shared by the map, its exports and the tests. Occupancy probabilities and
// their log-odds follow OctoMap (octomap_utils.h): logodds(p) = ln(p / (1 - p)).
#pragma once

#include <algorithm>
#include <cmath>

namespace nbv {

inline double logOdds(double p) { return std::log(p / (1.0 - p)); }

inline double probability(double log_odds) { return 1.0 / (1.0 + std::exp(-log_odds)); }

template <typename T>
inline T clampValue(T value, T lo, T hi) {
  return std::min(std::max(value, lo), hi);
}

// Binary (Shannon) entropy of an occupancy probability, nats. Defined as 0 at p = 0 and 1.
inline double entropyBinary(double p) {
  double h = 0.0;
  if (p > 0.0) h -= p * std::log(p);
  if (p < 1.0) h -= (1.0 - p) * std::log1p(-p);
  return h;
}

// The entropy term as printed in eq. 14 of the paper, -p ln p (nats); 0 at p = 0.
inline double entropyPaper(double p) { return p > 0.0 ? -p * std::log(p) : 0.0; }

}  // namespace nbv
