// The random tree of the receding-horizon NBV planner (Bircher et al. 2016) and its node value,
// eq. 11 of the paper. Header-only and SDK-only so the plugin and the unit tests share it.
#pragma once

#include <nbv/services.h>
#include <nbv/types.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace nbv::rrt {

// Eq. 11: Gain(n_k) = Gain(n_{k-1}) + G(Visible(m, xi_k)) * exp(-lambda * cost).
inline double nodeValue(double parent_value, double gain, double lambda, double cost) {
  return parent_value + gain * std::exp(-lambda * cost);
}

// What "cost" in eq. 11 means. nbvplanner discounts by the path length from the root to the new
// node (the default: later views on a long branch are worth less); the equation as printed writes
// the cost of the edge sigma_{k-1}^k alone.
enum class DiscountCost { kPathLength, kEdgeLength };

struct Node {
  Pose pose;
  int parent = -1;           // -1 for the root
  double edge_length = 0.0;  // metres, from the parent
  double path_length = 0.0;  // metres, from the root
  double gain = 0.0;         // G(Visible(m, xi_k)) of this node's view
  double value = 0.0;        // Gain(n_k) of eq. 11
};

class Tree {
 public:
  // Drops every node and starts again from `root`, whose value is `root_value` (nbvplanner uses its
  // zero_gain; we use 0 and compare values against zero_gain).
  void reset(const Pose& root, double root_value = 0.0) {
    nodes_.clear();
    Node n;
    n.pose = root;
    n.value = root_value;
    nodes_.push_back(n);
    best_ = 0;
  }

  // Appends a child of `parent` at `pose` whose view is not valued yet; returns its index. Its
  // value is set by setView(), which must come after its parent's.
  int grow(int parent, const Pose& pose) {
    const Node& p = nodes_.at(std::size_t(parent));
    Node n;
    n.pose = pose;
    n.parent = parent;
    n.edge_length = (pose.position - p.pose.position).norm();
    n.path_length = p.path_length + n.edge_length;
    nodes_.push_back(n);
    return int(nodes_.size()) - 1;
  }

  // Node i's view is worth `gain` seen at heading `yaw`: its value by eq. 11 from its parent's.
  void setView(int i, double gain, double yaw, double lambda,
               DiscountCost discount = DiscountCost::kPathLength) {
    Node& n = nodes_.at(std::size_t(i));
    n.gain = gain;
    n.pose.yaw = yaw;
    const double cost = discount == DiscountCost::kPathLength ? n.path_length : n.edge_length;
    n.value = nodeValue(nodes_[std::size_t(n.parent)].value, gain, lambda, cost);
    // Strictly greater: among equal values the earliest node wins (nodes are valued in index
    // order), so results do not depend on anything but the sample order.
    if (n.value > nodes_[std::size_t(best_)].value) best_ = i;
  }

  // Appends a child of `parent` at `pose` whose view is worth `gain`; returns its index.
  int add(int parent, const Pose& pose, double gain, double lambda,
          DiscountCost discount = DiscountCost::kPathLength) {
    const int index = grow(parent, pose);
    setView(index, gain, pose.yaw, lambda, discount);
    return index;
  }

  // Index of the node nearest to p (Euclidean); the lowest index among equals.
  int nearest(const Vec3& p) const {
    int best = 0;
    double best_d2 = (nodes_[0].pose.position - p).squaredNorm();
    for (std::size_t i = 1; i < nodes_.size(); ++i) {
      const double d2 = (nodes_[i].pose.position - p).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = int(i);
      }
    }
    return best;
  }

  // The node with the highest value (the root while no node beats it).
  int best() const { return best_; }

  // Node indices from the root's child down to `node`, root excluded; empty for the root.
  std::vector<int> branch(int node) const {
    std::vector<int> out;
    for (int i = node; i > 0; i = nodes_[std::size_t(i)].parent) out.push_back(i);
    std::reverse(out.begin(), out.end());
    return out;
  }

  const Node& node(int i) const { return nodes_.at(std::size_t(i)); }
  std::size_t size() const { return nodes_.size(); }  // including the root

 private:
  std::vector<Node> nodes_;
  int best_ = 0;
};

// The point at most `range` from `from` on the way to `to`.
inline Vec3 steer(const Vec3& from, const Vec3& to, double range) {
  const Vec3 d = to - from;
  const double n = d.norm();
  return n > range ? Vec3(from + d * (range / n)) : to;
}

// The box shrunk by `margin` on every side; an axis narrower than 2 * margin collapses to its
// middle, so the result always lies inside the original box.
inline Bounds shrink(const Bounds& b, double margin) {
  Bounds out;
  for (int i = 0; i < 3; ++i) {
    if (b.max[i] - b.min[i] >= 2.0 * margin) {
      out.min[i] = b.min[i] + margin;
      out.max[i] = b.max[i] - margin;
    } else {
      out.min[i] = out.max[i] = 0.5 * (b.min[i] + b.max[i]);
    }
  }
  return out;
}

// A point drawn uniformly from the box (x, y, z drawn in that order).
inline Vec3 sampleUniform(Rng& rng, const Bounds& b) {
  Vec3 p;
  for (int i = 0; i < 3; ++i) p[i] = rng.uniform(b.min[i], b.max[i]);
  return p;
}

}  // namespace nbv::rrt
