#include "map/projective_traversal.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include "map/voxel_blocks.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace nbv {

namespace {

constexpr std::uint32_t kNoCell = ~std::uint32_t(0);
// Boxes are clipped at this camera depth (m). A ray whose part inside a box lies nearer the image
// plane enters and leaves the box within kNear / kMinAxial of the origin, through two different
// faces; only the origin's own voxel allows that unless the origin lies within that distance of
// two faces of its voxel (an edge): such scans are declined (kOriginMargin).
constexpr double kNear = 1e-7;
constexpr double kOriginMargin = 1e-5;
// Rays more than ~78 degrees off the view axis are walked: the image would stretch too much there.
constexpr double kMinAxial = 0.2;
constexpr double kPixelMargin = 1e-3;
// Distance margins: the float direction has |d| = 1 +- 2e-7 and the walk's voxel borders differ
// from k * res by ~1e-8 m.
constexpr double kRelative = 1e-6, kAbsolute = 1e-6;
// A voxel whose centre is at distance D covers a whole cell when f * (res / 2) / D >= sqrt(2) (the
// projection of its inscribed ball holds a disc of that radius in pixels, and a disc of radius
// sqrt(2) holds the cell of its centre).
constexpr double kCover = 1.4143;

struct Point2 {
  double x, y;
};

// Camera-frame view of the scan and everything a box test needs.
struct View {
  double r[3][3];
  double fx, fy, cx, cy;
  int width, height;
  double resolution;
  double origin[3];
  int origin_key[3];
  double min_focal;
  // Unit normals (world frame) of the four planes through the origin that bound the image: a
  // direction with c_z > 0 projects inside [0, width] x [0, height] iff it lies on the non-negative
  // side of all four. A box wholly on the negative side of one holds no point of a ray with a cell.
  double side[4][3];
  float farthest = 0.0f;  // the longest ray with a cell
};

ScanProjection virtualProjection(const PreparedRays& rays) {
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  // The rays the cells decide: traced and near-face ones.
  auto celled = [&](std::size_t i) {
    return rays.kind[i] == PreparedRays::kTraced || rays.kind[i] == PreparedRays::kNearFace;
  };
  for (std::size_t i = 0; i < rays.kind.size(); ++i)
    if (celled(i)) {
      const auto& d = rays.direction[i];
      axis += Eigen::Vector3d(d[0], d[1], d[2]);
      ++count;
    }
  ScanProjection p;
  if (count == 0 || axis.norm() < 1e-9) return p;
  axis.normalize();
  const Eigen::Vector3d helper =
      std::fabs(axis[2]) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = axis.cross(helper).normalized(), e2 = axis.cross(e1);
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (std::size_t i = 0; i < rays.kind.size(); ++i) {
    if (!celled(i)) continue;
    const auto& df = rays.direction[i];
    const Eigen::Vector3d d(df[0], df[1], df[2]);
    const double z = d.dot(axis);
    if (z < kMinAxial * d.norm()) continue;
    const double u = d.dot(e1) / z, v = d.dot(e2) / z;
    u_lo = std::min(u_lo, u), u_hi = std::max(u_hi, u);
    v_lo = std::min(v_lo, v), v_hi = std::max(v_hi, v);
  }
  if (!(u_hi >= u_lo)) return p;
  // About one ray per cell, at most 2^22 cells.
  const double area = std::max((u_hi - u_lo) * (v_hi - v_lo), 1e-12);
  const double f = std::clamp(std::sqrt(double(count) / area), 1.0, 2048.0);
  p.camera_R_world.row(0) = e1;
  p.camera_R_world.row(1) = e2;
  p.camera_R_world.row(2) = axis;
  p.fx = p.fy = f;
  p.cx = -u_lo * f + 0.5;
  p.cy = -v_lo * f + 0.5;
  p.width = int(std::min(std::ceil((u_hi - u_lo) * f) + 1.0, 2048.0));
  p.height = int(std::min(std::ceil((v_hi - v_lo) * f) + 1.0, 2048.0));
  return p;
}

void buildPyramid(ProjectiveScratch& s, int width, int height) {
  // Levels are kept between scans (resized, not reallocated).
  std::size_t count = 1;
  for (int w = width, h = height; w > 1 || h > 1; w = (w + 1) / 2, h = (h + 1) / 2) ++count;
  s.levels.resize(count);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  ProjectiveScratch::Level& base = s.levels[0];
  base.width = width;
  base.height = height;
  const std::size_t cells = std::size_t(width) * height;
  base.lo.resize(cells);
  base.hi.resize(cells);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 16384),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t c = range.begin(); c < range.end(); ++c) {
                        const std::uint32_t a = s.cell_start[c], b = s.cell_start[c + 1];
                        float lo = a == b ? 0.0f : kInf, hi = 0.0f;
                        for (std::uint32_t j = a; j < b; ++j) {
                          const float len = s.prepared.length[s.sorted[j]];
                          lo = std::min(lo, len);
                          hi = std::max(hi, len);
                        }
                        base.lo[c] = lo;
                        base.hi[c] = hi;
                      }
                    });
  for (std::size_t l = 1; l < count; ++l) {
    const ProjectiveScratch::Level& f = s.levels[l - 1];
    ProjectiveScratch::Level& c = s.levels[l];
    c.width = (f.width + 1) / 2;
    c.height = (f.height + 1) / 2;
    c.lo.resize(std::size_t(c.width) * c.height);
    c.hi.resize(std::size_t(c.width) * c.height);
    tbb::parallel_for(tbb::blocked_range<int>(0, c.height, 16),
                      [&](const tbb::blocked_range<int>& rows) {
                        for (int y = rows.begin(); y < rows.end(); ++y)
                          for (int x = 0; x < c.width; ++x) {
                            float lo = kInf, hi = 0.0f;
                            for (int fy = 2 * y; fy < std::min(2 * y + 2, f.height); ++fy)
                              for (int fx = 2 * x; fx < std::min(2 * x + 2, f.width); ++fx) {
                                const std::size_t from = std::size_t(fy) * f.width + fx;
                                lo = std::min(lo, f.lo[from]);
                                hi = std::max(hi, f.hi[from]);
                              }
                            c.lo[std::size_t(y) * c.width + x] = lo;
                            c.hi[std::size_t(y) * c.width + x] = hi;
                          }
                      });
  }
}

// Smallest and largest ray length over the cells [x0, x1] x [y0, y1] (conservative: a pyramid
// level where the rectangle spans at most 4 x 4 entries).
void lengthBounds(const ProjectiveScratch& s, int x0, int y0, int x1, int y1, float& lo,
                  float& hi) {
  std::size_t l = 0;
  while (l + 1 < s.levels.size() && ((x1 >> l) - (x0 >> l) > 3 || (y1 >> l) - (y0 >> l) > 3)) ++l;
  const ProjectiveScratch::Level& level = s.levels[l];
  lo = std::numeric_limits<float>::infinity();
  hi = 0.0f;
  for (int y = y0 >> l; y <= (y1 >> l); ++y)
    for (int x = x0 >> l; x <= (x1 >> l); ++x) {
      const std::size_t c = std::size_t(y) * level.width + x;
      lo = std::min(lo, level.lo[c]);
      hi = std::max(hi, level.hi[c]);
    }
}

// A box of voxels seen from the origin: the projections of its part at depth >= kNear, and its
// nearest and farthest distances.
struct BoxView {
  Point2 points[14];
  int count = 0;
  double z_min = 0.0;
  double d_min = 0.0, d_max = 0.0;
  // For a single voxel: the distance to the nearest face a ray from the origin can leave it
  // through. A walk visits a voxel only by leaving it within its length (ray_times.h), so rays
  // shorter than this cannot visit it; for a voxel just behind a surface this rejects the rays
  // that end on the surface, which d_min (its nearest point) does not.
  double exit_min = 0.0;
};

// The box's corners relative to the origin (lo, hi per axis) and its distances d_min, d_max and,
// for a single voxel, exit_min.
void boxDistances(const View& v, const int key[3], int size, double lo[3], double hi[3],
                  BoxView& out) {
  double d_min2 = 0.0, d_max2 = 0.0, gap2[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = double(key[a] - KeyCoder::kMaxValue) * v.resolution - v.origin[a];
    hi[a] = lo[a] + size * v.resolution;
    const double nearest = lo[a] > 0.0 ? lo[a] : (hi[a] < 0.0 ? hi[a] : 0.0);
    gap2[a] = nearest * nearest;
    d_min2 += gap2[a];
    d_max2 += std::max(lo[a] * lo[a], hi[a] * hi[a]);
  }
  out.d_min = std::sqrt(d_min2);
  out.d_max = std::sqrt(d_max2);
  if (size == 1) {
    // Leaving through the face at hi[a] needs a positive step on axis a, so the origin below it;
    // through lo[a] the origin above it. Distance to a face: its plane, plus the gaps to the
    // face's extent on the other two axes.
    double exit2 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double others = d_min2 - gap2[a];
      if (hi[a] > 0.0) exit2 = std::min(exit2, hi[a] * hi[a] + others);
      if (lo[a] < 0.0) exit2 = std::min(exit2, lo[a] * lo[a] + others);
    }
    out.exit_min = std::sqrt(exit2);
  }
}

// In the camera frame: the corner lo (relative to the origin) and the steps of `size` voxels along
// the three world axes (step[axis]).
void cameraCorner(const View& v, const double lo[3], int size, double c0[3], double step[3][3]) {
  for (int i = 0; i < 3; ++i) {
    c0[i] = v.r[i][0] * lo[0] + v.r[i][1] * lo[1] + v.r[i][2] * lo[2];
    for (int a = 0; a < 3; ++a) step[a][i] = v.r[i][a] * size * v.resolution;
  }
}

// The image point of a camera-frame point in front of the near plane.
Point2 project(const View& v, const double p[3]) {
  const double inv = 1.0 / p[2];
  return {v.fx * p[0] * inv + v.cx, v.fy * p[1] * inv + v.cy};
}

// The box's projection; its distances must be set already (boxDistances, with the same lo).
void viewBox(const View& v, const double lo[3], int size, BoxView& out) {
  double c0[3], step[3][3];
  cameraCorner(v, lo, size, c0, step);
  double corner[8][3];
  out.z_min = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) {
    for (int i = 0; i < 3; ++i)
      corner[c][i] = c0[i] + ((c & 1) ? step[0][i] : 0.0) + ((c & 2) ? step[1][i] : 0.0) +
                     ((c & 4) ? step[2][i] : 0.0);
    out.z_min = std::min(out.z_min, corner[c][2]);
  }
  out.count = 0;
  auto add = [&](const double p[3]) { out.points[out.count++] = project(v, p); };
  for (int c = 0; c < 8; ++c)
    if (corner[c][2] >= kNear) add(corner[c]);
  if (out.z_min >= kNear || out.count == 0) return;
  // Straddles the near plane: add where the edges cross it.
  for (int c = 0; c < 8; ++c)
    for (int a = 0; a < 3; ++a) {
      const int d = c | (1 << a);
      if (d == c) continue;
      const double zc = corner[c][2] - kNear, zd = corner[d][2] - kNear;
      if ((zc < 0.0) == (zd < 0.0)) continue;
      const double t = zc / (zc - zd);
      double p[3];
      for (int i = 0; i < 3; ++i) p[i] = corner[c][i] + t * (corner[d][i] - corner[c][i]);
      p[2] = kNear;
      add(p);
    }
}

// The 27 corners of the eight voxels of a 2^3 box, projected once for all eight (a voxel's own
// viewBox would project its 8 corners: 64 projections against 27). Only when every corner lies in
// front of the near plane; otherwise each voxel takes viewBox. The corners are the box's corner
// plus whole voxel steps, so they differ from a voxel's own viewBox by rounding only (~1e-13 px,
// far inside kPixelMargin, which every test built on a projection keeps).
struct Lattice {
  Point2 points[27];
  double z[27];
  bool valid = false;
};

void viewLattice(const View& v, const double lo[3], Lattice& out) {
  double c0[3], step[3][3];
  cameraCorner(v, lo, 1, c0, step);
  out.valid = false;
  for (int n = 0; n < 27; ++n) {
    const int d[3] = {n % 3, (n / 3) % 3, n / 9};
    double p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = c0[i] + d[0] * step[0][i] + d[1] * step[1][i] + d[2] * step[2][i];
    if (!(p[2] >= kNear)) return;
    out.points[n] = project(v, p);
    out.z[n] = p[2];
  }
  out.valid = true;
}

// A voxel's projection from its 2^3 box's lattice (`child`: bit 0 x, bit 1 y, bit 2 z), the corners
// in viewBox's order.
void viewFromLattice(const Lattice& l, int child, BoxView& out) {
  const int base = (child & 1) + 3 * ((child >> 1) & 1) + 9 * ((child >> 2) & 1);
  out.count = 8;
  out.z_min = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) {
    const int n = base + (c & 1) + 3 * ((c >> 1) & 1) + 9 * ((c >> 2) & 1);
    out.points[c] = l.points[n];
    out.z_min = std::min(out.z_min, l.z[n]);
  }
}

// The cells [x0, x1] x [y0, y1] a point set's bounding box touches (with the margin), clipped to
// the image; false when it misses the image. `inside`: no clipping was needed.
bool cellRect(const View& v, const BoxView& b, int r[4], bool& inside) {
  double u_lo = 1e300, u_hi = -1e300, w_lo = 1e300, w_hi = -1e300;
  for (int i = 0; i < b.count; ++i) {
    u_lo = std::min(u_lo, b.points[i].x), u_hi = std::max(u_hi, b.points[i].x);
    w_lo = std::min(w_lo, b.points[i].y), w_hi = std::max(w_hi, b.points[i].y);
  }
  u_lo -= kPixelMargin, u_hi += kPixelMargin, w_lo -= kPixelMargin, w_hi += kPixelMargin;
  inside = b.z_min >= kNear && u_lo >= 0.0 && w_lo >= 0.0 && u_hi < v.width && w_hi < v.height;
  if (u_hi < 0.0 || w_hi < 0.0 || u_lo >= v.width || w_lo >= v.height) return false;
  r[0] = int(std::floor(std::max(u_lo, 0.0)));
  r[1] = int(std::floor(std::max(w_lo, 0.0)));
  r[2] = int(std::floor(std::min(u_hi, double(v.width) - 0.5)));
  r[3] = int(std::floor(std::min(w_hi, double(v.height) - 0.5)));
  return true;
}

double cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Convex hull (counter-clockwise) of up to 14 points, clipped to [lo_x, hi_x] x [lo_y, hi_y].
int clippedHull(const BoxView& b, double hi_x, double hi_y, Point2* out) {
  Point2 p[14];
  const int n = b.count;
  std::copy(b.points, b.points + n, p);
  for (int i = 1; i < n; ++i)  // insertion sort: at most 10 points (8 corners or a cut box)
    for (int j = i; j > 0 && (p[j].x < p[j - 1].x || (p[j].x == p[j - 1].x && p[j].y < p[j - 1].y));
         --j)
      std::swap(p[j], p[j - 1]);
  Point2 hull[30];
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0.0) --k;
    hull[k++] = p[i];
  }
  for (int i = n - 2, t = k + 1; i >= 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i]) <= 0.0) --k;
    hull[k++] = p[i];
  }
  int m = std::max(k - 1, 1);
  if (n == 1) hull[0] = p[0], m = 1;
  const double m0 = -kPixelMargin;
  bool within = true;
  for (int i = 0; i < m; ++i)
    within = within && hull[i].x >= m0 && hull[i].y >= m0 && hull[i].x <= hi_x && hull[i].y <= hi_y;
  if (within) {
    std::copy(hull, hull + m, out);
    return m;
  }
  // Sutherland-Hodgman against the four sides of the (margin-widened) image.
  Point2 a[40], c[40];
  std::copy(hull, hull + m, a);
  auto clip = [&](int count, Point2* in, Point2* res, int axis, double bound, bool keep_below) {
    auto inside = [&](const Point2& q) {
      const double x = axis == 0 ? q.x : q.y;
      return keep_below ? x <= bound : x >= bound;
    };
    int r = 0;
    for (int i = 0; i < count; ++i) {
      const Point2& s = in[i];
      const Point2& e = in[(i + 1) % count];
      const bool si = inside(s), ei = inside(e);
      if (si) res[r++] = s;
      if (si != ei) {
        const double sv = axis == 0 ? s.x : s.y, ev = axis == 0 ? e.x : e.y;
        const double t = (bound - sv) / (ev - sv);
        res[r++] = {s.x + t * (e.x - s.x), s.y + t * (e.y - s.y)};
      }
    }
    return r;
  };
  int count = m;
  count = clip(count, a, c, 0, m0, false);
  count = clip(count, c, a, 0, hi_x, true);
  count = clip(count, a, c, 1, m0, false);
  count = clip(count, c, a, 1, hi_y, true);
  std::copy(a, a + count, out);
  return count;
}

class BlockDecider {
 public:
  BlockDecider(const View& view, const ProjectiveScratch& s, const Eigen::Vector3f& origin,
               const MarkGrid* hits, MarkGrid& grid)
      : v_(view), s_(s), origin_(origin), hits_(hits), grid_(grid) {}

  ProjectiveStats counters;  // boxes, voxel_tests, ray_tests and exact

  void block(std::size_t index) {
    const VoxelKey origin = grid_.blockOrigin(index);
    const int key[3] = {origin.k[0], origin.k[1], origin.k[2]};
    words_ = &grid_.words[index * MarkGrid::kWordsPerBlock];
    base_[0] = key[0], base_[1] = key[1], base_[2] = key[2];
    // The whole image bounds a block's footprint: nothing beyond the longest ray is reached.
    node(key, kBlockSide, Inherited{0.0f, v_.farthest, false});
  }

 private:
  // What a parent box's footprint told: its cells' smallest and largest ray lengths (they bound a
  // child's, whose footprint lies inside) and whether it lay wholly in the image.
  struct Inherited {
    float lo = 0.0f, hi = std::numeric_limits<float>::infinity();
    bool inside = false;
  };

  // Skip (0), mark all (1) or undecided (-1) from length bounds over a footprint holding the box's.
  int decide(const BoxView& b, int size, float lo, float hi, bool inside) const {
    const double reach = size == 1 ? b.exit_min : b.d_min;
    if (double(hi) < reach * (1.0 - kRelative) - kAbsolute) return 0;  // no ray gets this far
    if (inside && double(lo) > b.d_max * (1.0 + kRelative) + kAbsolute &&
        v_.min_focal * 0.5 * v_.resolution >= kCover * b.d_max)
      return 1;
    return -1;
  }

  // `lattice`: for a voxel, the projected corners of its 2^3 box (or null), `child` its place there.
  void node(const int key[3], int size, const Inherited& parent, const Lattice* lattice = nullptr,
            int child = 0) {
    ++counters.boxes;
    if (size == 1) {
      VoxelKey k;
      for (int a = 0; a < 3; ++a) k.k[a] = std::uint16_t(key[a]);
      if (k == prepared_origin()) return;     // the caller marks the origin's voxel
      if (hits_ && hits_->marked(k)) return;  // gets the occupied update: no free mark needed
    }
    BoxView b;
    double lo3[3], hi3[3];
    boxDistances(v_, key, size, lo3, hi3, b);
    // The parent's bounds first: no projection needed when they already decide.
    int verdict = decide(b, size, parent.lo, parent.hi, parent.inside);
    if (verdict < 0) {
      if (outsideImage(lo3, size)) return;
      if (lattice && lattice->valid)
        viewFromLattice(*lattice, child, b);
      else
        viewBox(v_, lo3, size, b);
      if (b.count == 0) return;
      int r[4];
      bool inside;
      if (!cellRect(v_, b, r, inside)) return;
      float lo, hi;
      lengthBounds(s_, r[0], r[1], r[2], r[3], lo, hi);
      verdict = decide(b, size, lo, hi, inside);
      if (verdict < 0 && size > 1) {
        const int h = size / 2;
        const Inherited mine{lo, hi, inside};
        Lattice corners;
        if (size == 2) viewLattice(v_, lo3, corners);
        for (int c = 0; c < 8; ++c) {
          const int child[3] = {key[0] + (c & 1 ? h : 0), key[1] + (c & 2 ? h : 0),
                                key[2] + (c & 4 ? h : 0)};
          node(child, h, mine, size == 2 ? &corners : nullptr, c);
        }
        return;
      }
    }
    if (verdict == 1 || (verdict < 0 && voxelVisited(key, b))) markBox(key, size);
  }

  const VoxelKey& prepared_origin() const { return s_.prepared.origin_key; }

  // A cheap cull before projecting the box: wholly outside one of the image's side planes (margin
  // of a micrometre: the corners, lo + {0, size} * res, are exact to ~1e-14 m).
  bool outsideImage(const double lo[3], int size) const {
    const double half = 0.5 * size * v_.resolution;
    const double c[3] = {lo[0] + half, lo[1] + half, lo[2] + half};
    for (const auto& n : v_.side) {
      const double top = n[0] * c[0] + n[1] * c[1] + n[2] * c[2] +
                         half * (std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]));
      if (top < -kAbsolute) return true;
    }
    return false;
  }

  void markBox(const int key[3], int size) {
    const int ox = key[0] - base_[0], oy = key[1] - base_[1], oz = key[2] - base_[2];
    const std::uint64_t row = ((std::uint64_t(1) << size) - 1) << ox;
    std::uint64_t mask = 0;
    for (int y = oy; y < oy + size; ++y) mask |= row << (kBlockSide * y);
    for (int z = oz; z < oz + size; ++z) words_[z] |= mask;
  }

  // The voxel's projection (a convex polygon, clipped to the image) searched through the length
  // pyramid: tiles it misses, or whose rays all end before the voxel, are skipped; a tile inside it
  // whose rays all pass beyond the voxel decides "visited"; single cells test their rays with the
  // exact rule.
  bool voxelVisited(const int key[3], const BoxView& b) {
    ++counters.voxel_tests;
    Search q;
    q.reach = float(b.exit_min * (1.0 - kRelative) - kAbsolute);
    q.beyond = b.d_max * (1.0 + kRelative) + kAbsolute;
    for (int a = 0; a < 3; ++a) q.delta[a] = key[a] - v_.origin_key[a];
    // The rays of the cell under the mean of the projected corners (a point of the projection)
    // usually settle it, before the projection's outline is built: any ray that visits the voxel
    // proves it visited.
    Point2 mean{0.0, 0.0};
    for (int i = 0; i < b.count; ++i) mean.x += b.points[i].x, mean.y += b.points[i].y;
    const int cx = std::clamp(int(std::floor(mean.x / b.count)), 0, v_.width - 1);
    const int cy = std::clamp(int(std::floor(mean.y / b.count)), 0, v_.height - 1);
    if (cellRays(q, std::size_t(cy) * v_.width + cx)) return true;
    Point2 poly[40];
    const int n = clippedHull(b, v_.width + kPixelMargin, v_.height + kPixelMargin, poly);
    if (n == 0) return false;
    q.n = n;
    q.x_lo = q.y_lo = 1e300, q.x_hi = q.y_hi = -1e300;
    for (int i = 0; i < n; ++i) {
      q.x_lo = std::min(q.x_lo, poly[i].x), q.x_hi = std::max(q.x_hi, poly[i].x);
      q.y_lo = std::min(q.y_lo, poly[i].y), q.y_hi = std::max(q.y_hi, poly[i].y);
      const Point2& p = poly[i];
      const Point2& r = poly[(i + 1) % n];
      const double nx = -(r.y - p.y), ny = r.x - p.x, len = std::sqrt(nx * nx + ny * ny);
      q.edge[i] = len > 0.0 ? Edge{nx / len, ny / len, -(nx * p.x + ny * p.y) / len}
                            : Edge{0.0, 0.0, 1.0};  // a repeated vertex: no constraint
    }
    q.proper = n >= 3;
    const int c0 = std::max(0, int(std::floor(q.x_lo - kPixelMargin)));
    const int c1 = std::min(v_.width - 1, int(std::floor(q.x_hi + kPixelMargin)));
    const int r0 = std::max(0, int(std::floor(q.y_lo - kPixelMargin)));
    const int r1 = std::min(v_.height - 1, int(std::floor(q.y_hi + kPixelMargin)));
    if (c0 > c1 || r0 > r1) return false;
    // Breadth first through the pyramid, so a tile inside the projection is found at the coarsest
    // level before any cell is opened.
    int l = 0;
    while (l + 1 < int(s_.levels.size()) &&
           ((c1 >> l) - (c0 >> l) > 1 || (r1 >> l) - (r0 >> l) > 1))
      ++l;
    current_.clear();
    for (int ty = r0 >> l; ty <= (r1 >> l); ++ty)
      for (int tx = c0 >> l; tx <= (c1 >> l); ++tx) current_.push_back({tx, ty});
    for (; l >= 0; --l) {
      const ProjectiveScratch::Level& level = s_.levels[std::size_t(l)];
      next_.clear();
      for (const Tile& t : current_) {
        const int verdict = tile(q, l, t);
        if (verdict == 1) return true;
        if (verdict < 0) continue;
        if (l == 0) {
          if (!(t.x == cx && t.y == cy) && cellRays(q, std::size_t(t.y) * level.width + t.x))
            return true;
          continue;
        }
        const ProjectiveScratch::Level& finer = s_.levels[std::size_t(l - 1)];
        for (int y = 2 * t.y; y <= std::min(2 * t.y + 1, finer.height - 1); ++y)
          for (int x = 2 * t.x; x <= std::min(2 * t.x + 1, finer.width - 1); ++x)
            next_.push_back({x, y});
      }
      current_.swap(next_);
    }
    return false;
  }

  struct Edge {
    double nx, ny, c;  // signed distance nx x + ny y + c, positive inside
  };
  struct Search {
    int n;
    Edge edge[40];
    bool proper;
    double x_lo, x_hi, y_lo, y_hi;
    float reach;
    double beyond;
    int delta[3];
  };

  struct Tile {
    int x, y;
  };

  // 1: the tile lies inside the projection and all its rays pass beyond the voxel (visited);
  // -1: it misses the projection or its rays all end before the voxel; 0: open it.
  int tile(const Search& q, int l, const Tile& tl) {
    const ProjectiveScratch::Level& level = s_.levels[std::size_t(l)];
    const std::size_t t = std::size_t(tl.y) * level.width + tl.x;
    if (level.hi[t] < q.reach) return -1;
    const double x0 = double(tl.x << l), y0 = double(tl.y << l);
    const double x1 = std::min(double((tl.x + 1) << l), double(v_.width));
    const double y1 = std::min(double((tl.y + 1) << l), double(v_.height));
    if (x1 < q.x_lo - kPixelMargin || x0 > q.x_hi + kPixelMargin || y1 < q.y_lo - kPixelMargin ||
        y0 > q.y_hi + kPixelMargin)
      return -1;
    if (!q.proper) return 0;
    // "Visited" needs every ray of the tile beyond the voxel and the tile inside the projection;
    // when the rays do not all pass, only "misses the projection" is left to find.
    bool inside = double(level.lo[t]) > q.beyond;
    for (int i = 0; i < q.n; ++i) {
      const Edge& e = q.edge[i];
      // The tile's corners farthest inside and farthest outside the edge (chosen by the normal's
      // signs; the same sums as at all four corners, so the same extremes).
      const double x_in = e.nx > 0.0 ? x1 : x0, y_in = e.ny > 0.0 ? y1 : y0;
      if (e.nx * x_in + e.ny * y_in + e.c < -kPixelMargin) return -1;
      if (!inside) continue;
      const double x_out = e.nx > 0.0 ? x0 : x1, y_out = e.ny > 0.0 ? y0 : y1;
      if (e.nx * x_out + e.ny * y_out + e.c <= kPixelMargin) inside = false;
    }
    return inside ? 1 : 0;
  }

  // The exact rule for the rays of one cell.
  bool cellRays(const Search& q, std::size_t cell) {
    if (s_.levels[0].hi[cell] < q.reach) return false;
    for (std::uint32_t j = s_.cell_start[cell]; j < s_.cell_start[cell + 1]; ++j) {
      const std::uint32_t ray = s_.sorted[j];
      const std::uint8_t octant = s_.prepared.octant[ray];
      int steps[3];
      bool ahead = true;
      for (int a = 0; a < 3; ++a) {
        steps[a] = (octant >> a) & 1 ? q.delta[a] : -q.delta[a];
        ahead = ahead && steps[a] >= 0;
      }
      if (!ahead) continue;
      ++counters.ray_tests;
      if (rayVisits(rayTimes(s_.prepared, origin_, v_.resolution, ray), steps, counters.exact))
        return true;
    }
    return false;
  }

  std::vector<Tile> current_, next_;
  const View& v_;
  const ProjectiveScratch& s_;
  const Eigen::Vector3f origin_;
  const MarkGrid* hits_;
  MarkGrid& grid_;
  std::uint64_t* words_ = nullptr;
  int base_[3] = {0, 0, 0};
};

// The end of OctoMap's walk for a ray whose end point lies near a voxel face (PreparedRays::
// kNearFace): the walk visits every path voxel that exits before `from` (the cells decide those,
// with the ray's length set to `from`, since the end voxel cannot be entered before it) and, from
// the voxel the line is in at time `from`, exactly what OctoMap's loop does: the k-fold sums give
// its crossing times there bit for bit. False when a voxel lies outside the grid.
bool walkTail(const RayTimes& r, const int step[3], const VoxelKey& origin_key,
              const VoxelKey& end_key, double from, MarkGrid& grid) {
  double t[3];
  int k[3];
  for (int a = 0; a < 3; ++a) {
    double time = r.t0[a];
    int n = 0;
    while (time <= from) {
      time += r.td[a];
      ++n;
    }
    t[a] = time;
    k[a] = int(origin_key.k[a]) + step[a] * n;
  }
  for (int guard = 0; guard < 3 * 2 * KeyCoder::kMaxValue; ++guard) {
    VoxelKey key;
    for (int a = 0; a < 3; ++a) key.k[a] = std::uint16_t(k[a]);
    if (key == end_key) return true;
    if (std::min(std::min(t[0], t[1]), t[2]) > r.length) return true;
    if (!grid.contains(key)) return false;
    grid.mark(key);
    // OctoMap: x when t0 < t1 and t0 < t2; else y when t1 < t2; else z.
    const int a = (t[0] < t[1] && t[0] < t[2]) ? 0 : (t[1] < t[2] ? 1 : 2);
    k[a] += step[a];
    t[a] += r.td[a];
  }
  return true;
}

View makeView(const ScanProjection& p, double resolution, const Eigen::Vector3f& origin) {
  View v;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v.r[i][j] = p.camera_R_world(i, j);
  v.fx = p.fx, v.fy = p.fy, v.cx = p.cx, v.cy = p.cy;
  v.width = p.width, v.height = p.height;
  v.resolution = resolution;
  v.min_focal = std::min(std::fabs(p.fx), std::fabs(p.fy));
  for (int a = 0; a < 3; ++a) v.origin[a] = double(origin[a]);
  // u >= 0 <=> fx c_x + cx c_z >= 0, u <= width <=> -fx c_x + (width - cx) c_z >= 0 (for c_z > 0,
  // whatever the signs of the focal lengths); likewise v. c = R d, so the world normal is R^T n.
  const double forms[4][3] = {{p.fx, 0.0, p.cx},
                              {-p.fx, 0.0, double(p.width) - p.cx},
                              {0.0, p.fy, p.cy},
                              {0.0, -p.fy, double(p.height) - p.cy}};
  for (int f = 0; f < 4; ++f) {
    double n[3], norm2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      n[a] = forms[f][0] * v.r[0][a] + forms[f][1] * v.r[1][a] + forms[f][2] * v.r[2][a];
      norm2 += n[a] * n[a];
    }
    const double scale = norm2 > 0.0 ? 1.0 / std::sqrt(norm2) : 0.0;
    for (int a = 0; a < 3; ++a) v.side[f][a] = n[a] * scale;
  }
  return v;
}

// Per ray: its cell (the projection of its float direction; kNoCell for rays walked instead) and,
// for a near-face ray, the shortened length the cells see.
class CellPass : public RayChunkVisitor {
 public:
  CellPass(const View& v, PreparedRays& prepared, ProjectiveScratch& s, double reach,
           double tail_back)
      : v_(v),
        prepared_(prepared),
        s_(s),
        reach_(reach),
        tail_back_(tail_back) {}

  void chunk(std::size_t first, std::size_t count, const float (&dir)[3][kRayChunk]) override {
    double u[kRayChunk], w[kRayChunk];
    std::uint8_t in_image[kRayChunk];
    project(count, dir, u, w, in_image);
    const double limit = reach_ + v_.resolution;
    for (std::size_t j = 0; j < count; ++j) {
      const std::size_t i = first + j;
      std::uint32_t& cell = s_.cell_of[i];
      cell = kNoCell;
      const std::uint8_t kind = prepared_.kind[i];
      if (kind != PreparedRays::kTraced && kind != PreparedRays::kNearFace) continue;
      float& length = prepared_.length[i];
      if (kind == PreparedRays::kNearFace) {
        // The cells decide its walk up to `from`, walkTail the rest.
        const float from = length - float(tail_back_);
        if (!(from > 0.0f)) continue;  // short: walked whole
        s_.true_length[i] = length;
        length = from;
      }
      // Longer rays (no cut at the reach) could leave the grid: walked.
      if (length > limit || !in_image[j]) continue;
      cell = std::uint32_t(int(w[j]) * v_.width + int(u[j]));
    }
  }

 private:
  // The image point of each direction, and whether it lies in the image with c_z >= kMinAxial |c|.
  void project(std::size_t count, const float (&dir)[3][kRayChunk], double* u, double* w,
               std::uint8_t* in_image) const {
    std::size_t j = 0;
#if defined(__SSE2__)
    __m128d r[3][3];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r[a][b] = _mm_set1_pd(v_.r[a][b]);
    const __m128d fx = _mm_set1_pd(v_.fx), fy = _mm_set1_pd(v_.fy);
    const __m128d cx = _mm_set1_pd(v_.cx), cy = _mm_set1_pd(v_.cy);
    const __m128d width = _mm_set1_pd(double(v_.width)), height = _mm_set1_pd(double(v_.height));
    const __m128d axial2 = _mm_set1_pd(kMinAxial * kMinAxial), zero = _mm_setzero_pd();
    const __m128d one = _mm_set1_pd(1.0);
    for (; j + 2 <= count; j += 2) {
      __m128d d[3], c[3];
      for (int k = 0; k < 3; ++k)
        d[k] = _mm_cvtps_pd(
            _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&dir[k][j]))));
      for (int k = 0; k < 3; ++k)
        c[k] = _mm_add_pd(_mm_add_pd(_mm_mul_pd(r[k][0], d[0]), _mm_mul_pd(r[k][1], d[1])),
                          _mm_mul_pd(r[k][2], d[2]));
      const __m128d norm2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(c[0], c[0]), _mm_mul_pd(c[1], c[1])),
                                       _mm_mul_pd(c[2], c[2]));
      __m128d ok = _mm_and_pd(_mm_cmpgt_pd(c[2], zero),
                              _mm_cmpge_pd(_mm_mul_pd(c[2], c[2]), _mm_mul_pd(axial2, norm2)));
      const __m128d inv = _mm_div_pd(one, c[2]);
      const __m128d uu = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(fx, c[0]), inv), cx);
      const __m128d ww = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(fy, c[1]), inv), cy);
      ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmpge_pd(uu, zero), _mm_cmpge_pd(ww, zero)));
      ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmplt_pd(uu, width), _mm_cmplt_pd(ww, height)));
      _mm_storeu_pd(u + j, uu);
      _mm_storeu_pd(w + j, ww);
      const int mask = _mm_movemask_pd(ok);
      in_image[j] = mask & 1;
      in_image[j + 1] = (mask >> 1) & 1;
    }
#endif
    for (; j < count; ++j) {
      double c[3];
      for (int k = 0; k < 3; ++k)
        c[k] = v_.r[k][0] * dir[0][j] + v_.r[k][1] * dir[1][j] + v_.r[k][2] * dir[2][j];
      // c_z >= kMinAxial |c|, without the square root.
      const bool axial = c[2] > 0.0 && c[2] * c[2] >= kMinAxial * kMinAxial *
                                                          (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
      const double inv = 1.0 / c[2];
      u[j] = v_.fx * c[0] * inv + v_.cx;
      w[j] = v_.fy * c[1] * inv + v_.cy;
      in_image[j] = axial && u[j] >= 0.0 && w[j] >= 0.0 && u[j] < v_.width && w[j] < v_.height;
    }
  }

  const View& v_;
  PreparedRays& prepared_;
  ProjectiveScratch& s_;
  double reach_, tail_back_;
};

// Sorts the rays with a cell into cell order (CSR: scratch.cell_start, scratch.sorted), lists the
// others that leave the origin's voxel as fragile (walked whole) and the near-face rays with a cell
// as tails. A camera's own scan arrives in cell order (one ray per pixel, row by row), which one
// pass recognises; otherwise a counting sort. Returns the number of rays sorted.
std::size_t sortIntoCells(ProjectiveScratch& s, std::size_t cells) {
  const std::size_t n = s.cell_of.size();
  const PreparedRays& prepared = s.prepared;
  s.fragile.clear();
  s.tails.clear();
  s.cell_start.resize(cells + 1);
  s.sorted.resize(n);
  std::size_t traced = 0, filled = 0;  // cell_start[0 .. filled] are final
  bool ordered = true;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t c = s.cell_of[i];
    if (c == kNoCell) {
      if (prepared.kind[i] != PreparedRays::kInOrigin) s.fragile.push_back(std::uint32_t(i));
      continue;
    }
    if (prepared.kind[i] == PreparedRays::kNearFace)
      s.tails.push_back({std::uint32_t(i), s.true_length[i]});
    if (!ordered) continue;
    if (c + 1 < filled) {
      ordered = false;  // out of order: counting sort below
      continue;
    }
    while (filled <= c) s.cell_start[filled++] = std::uint32_t(traced);
    s.sorted[traced++] = std::uint32_t(i);
  }
  if (ordered) {
    while (filled <= cells) s.cell_start[filled++] = std::uint32_t(traced);
    s.sorted.resize(traced);
    return traced;
  }
  std::fill(s.cell_start.begin(), s.cell_start.end(), 0u);
  traced = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (s.cell_of[i] != kNoCell) {
      ++s.cell_start[s.cell_of[i] + 1];
      ++traced;
    }
  for (std::size_t c = 0; c < cells; ++c) s.cell_start[c + 1] += s.cell_start[c];
  s.sorted.resize(traced);
  s.fill.assign(s.cell_start.begin(), s.cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t c = s.cell_of[i];
    if (c != kNoCell) s.sorted[s.fill[c]++] = std::uint32_t(i);
  }
  return traced;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool markRaysProjective(const KeyCoder& coder, const Eigen::Vector3f& origin,
                        std::span<const Eigen::Vector3f> ends,
                        std::span<const VoxelKey> hit_keys, const ScanProjection* projection,
                        double reach, MarkGrid& grid, ProjectiveScratch& scratch) {
  const auto t_start = std::chrono::steady_clock::now();
  const double res = coder.resolution();
  int near_faces = 0;
  for (int a = 0; a < 3; ++a) {
    const double f = double(origin[a]) / res, fraction = (f - std::floor(f)) * res;
    if (fraction < kOriginMargin || res - fraction < kOriginMargin) ++near_faces;
  }
  if (near_faces >= 2) return false;
  if (!grid.reset(coder, origin, reach)) return false;
  PreparedRays& prepared = scratch.prepared;
  const std::size_t n = ends.size();
  const bool use_hits = !hit_keys.empty();
  if (use_hits) {
    scratch.hits.reset(coder, origin, reach);  // the same box as the grid
    for (const VoxelKey& key : hit_keys)
      if (scratch.hits.contains(key)) scratch.hits.markOwned(key);
  }
  scratch.cell_of.resize(n);
  scratch.true_length.resize(n);
  // A near-face ray's end voxel is entered at most a voxel diagonal before its length: its walk is
  // exact up to twice that.
  const double tail_back = 2.0 * std::sqrt(3.0) * res;
  View v;
  CellPass cells(v, prepared, scratch, reach, tail_back);
  if (projection) {
    v = makeView(*projection, res, origin);
    // The cells are found in the same pass as the rays' set-up.
    if (!prepareRays(coder, origin, ends, prepared, false, &cells)) return false;
  } else {
    // A virtual view needs every direction first.
    if (!prepareRays(coder, origin, ends, prepared, false)) return false;
    v = makeView(virtualProjection(prepared), res, origin);
    if (v.width <= 0 || v.height <= 0) return false;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        float dir[3][kRayChunk];
                        for (std::size_t c0 = range.begin(); c0 < range.end(); c0 += kRayChunk) {
                          const std::size_t m = std::min(kRayChunk, range.end() - c0);
                          for (std::size_t j = 0; j < m; ++j)
                            for (int k = 0; k < 3; ++k) dir[k][j] = prepared.direction[c0 + j][k];
                          cells.chunk(c0, m, dir);
                        }
                      });
  }
  if (v.width <= 0 || v.height <= 0) return false;
  for (int a = 0; a < 3; ++a) v.origin_key[a] = prepared.origin_key.k[a];
  const std::size_t traced = sortIntoCells(scratch, std::size_t(v.width) * v.height);
  buildPyramid(scratch, v.width, v.height);
  v.farthest = scratch.levels.back().hi[0];
  ProjectiveStats& stats = scratch.stats;
  stats.rays += traced + scratch.fragile.size();
  stats.fragile += scratch.fragile.size();
  stats.prepare_seconds += secondsSince(t_start);
  const auto t_walk = std::chrono::steady_clock::now();

  std::mutex counters;
  if (traced > 0) {
    const std::size_t blocks = grid.words.size() / MarkGrid::kWordsPerBlock;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 4),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        BlockDecider decider(v, scratch, origin, use_hits ? &scratch.hits : nullptr,
                                             grid);
                        for (std::size_t b = range.begin(); b < range.end(); ++b) decider.block(b);
                        const ProjectiveStats& c = decider.counters;
                        const std::lock_guard<std::mutex> lock(counters);
                        stats.boxes += c.boxes;
                        stats.voxel_tests += c.voxel_tests;
                        stats.ray_tests += c.ray_tests;
                        stats.exact += c.exact;
                      });
    grid.mark(prepared.origin_key);
  }
  std::atomic<bool> outside{false};
  if (!markWalks(coder, origin, ends, scratch.fragile, grid))
    outside.store(true, std::memory_order_relaxed);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, scratch.tails.size(), 64),
      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t j = range.begin(); j < range.end(); ++j) {
          const ProjectiveScratch::Tail& tail = scratch.tails[j];
          if (scratch.cell_of[tail.ray] == kNoCell) continue;  // walked whole
          // The cells saw the ray cut at `from`; the tail walk takes its true length.
          const double from = double(prepared.length[tail.ray]);
          RayTimes r = rayTimes(prepared, origin, res, tail.ray);
          r.length = double(tail.length);
          const std::uint8_t octant = prepared.octant[tail.ray];
          const int step[3] = {octant & 1 ? 1 : -1, octant & 2 ? 1 : -1, octant & 4 ? 1 : -1};
          if (!walkTail(r, step, prepared.origin_key, prepared.end_key[tail.ray], from, grid))
            outside.store(true, std::memory_order_relaxed);
        }
      });
  stats.walk_seconds += secondsSince(t_walk);
  return !outside.load();
}

}  // namespace nbv
