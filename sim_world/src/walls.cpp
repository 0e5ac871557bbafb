#include "hmr/world/walls.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace hmr::world {
namespace {

Eigen::Vector2d closest_in_box(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return p.cwiseMax(lo).cwiseMin(hi);
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len_sq = ab.squaredNorm();
  const double t = len_sq > 0.0 ? std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Liang-Barsky: does the segment a-b meet the closed box?
bool segment_hits_box(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& lo,
                      const Eigen::Vector2d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k];
    double tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

Walls::Walls(OccupancyGrid grid) : grid_(std::move(grid)) {
  border_.assign(static_cast<std::size_t>(grid_.width()) * static_cast<std::size_t>(grid_.height()), 0);
  for (int row = 0; row < grid_.height(); ++row)
    for (int col = 0; col < grid_.width(); ++col)
      border_[grid_.index({col, row})] =
          wall(col, row) && (!wall(col - 1, row) || !wall(col + 1, row) || !wall(col, row - 1) || !wall(col, row + 1));
  // The sides between a free cell and a wall (or the outside), joined into maximal straight
  // pieces: horizontal sides row by row, vertical ones column by column.
  const double res = grid_.resolution();
  const int w = grid_.width(), h = grid_.height();
  for (int side = 0; side < 4; ++side) {
    // side 0: wall below the free cell, 1: above, 2: left, 3: right.
    const int dx = side == 2 ? -1 : side == 3 ? 1 : 0;
    const int dy = side == 0 ? -1 : side == 1 ? 1 : 0;
    const bool horizontal = dy != 0;
    const int lines = horizontal ? h : w;
    const int along = horizontal ? w : h;
    for (int l = 0; l < lines; ++l) {
      int run = -1;
      for (int k = 0; k <= along; ++k) {
        const int col = horizontal ? k : l, row = horizontal ? l : k;
        const bool edge = k < along && !wall(col, row) && wall(col + dx, row + dy);
        if (edge && run < 0) run = k;
        if (!edge && run >= 0) {
          // The shared side of the cells run..k-1 and their neighbours in (dx, dy).
          Piece p;
          const Eigen::Vector2d o = grid_.origin();
          if (horizontal) {
            const double y = o.y() + res * (dy > 0 ? l + 1 : l);
            p.a = {o.x() + res * run, y};
            p.b = {o.x() + res * k, y};
          } else {
            const double x = o.x() + res * (dx > 0 ? l + 1 : l);
            p.a = {x, o.y() + res * run};
            p.b = {x, o.y() + res * k};
          }
          p.normal = Eigen::Vector2d(-dx, -dy);
          pieces_.push_back(p);
          run = -1;
        }
      }
    }
  }
  buckets_.assign(static_cast<std::size_t>(w + 2) * static_cast<std::size_t>(h + 2), {});
  for (std::size_t i = 0; i < pieces_.size(); ++i) {
    const GridCell lo = grid_.cell_of(pieces_[i].a.cwiseMin(pieces_[i].b) - Eigen::Vector2d::Constant(0.5 * res));
    const GridCell hi = grid_.cell_of(pieces_[i].a.cwiseMax(pieces_[i].b) + Eigen::Vector2d::Constant(0.5 * res));
    for (int row = std::max(-1, lo.row); row <= std::min(h, hi.row); ++row)
      for (int col = std::max(-1, lo.col); col <= std::min(w, hi.col); ++col)
        buckets_[static_cast<std::size_t>(row + 1) * static_cast<std::size_t>(w + 2) + static_cast<std::size_t>(col + 1)]
            .push_back(static_cast<int>(i));
  }
  seen_.assign(pieces_.size(), 0);
}

bool Walls::border(int col, int row) const {
  if (grid_.contains({col, row})) return border_[grid_.index({col, row})] != 0;
  // Outside the grid everything is wall; it borders free space only along the grid's edge.
  return !wall(col - 1, row) || !wall(col + 1, row) || !wall(col, row - 1) || !wall(col, row + 1);
}

Eigen::Vector2d Walls::cell_min(int col, int row) const {
  return grid_.origin() + grid_.resolution() * Eigen::Vector2d(col, row);
}

template <typename F>
void Walls::for_border_cells(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, F&& f) const {
  const double res = grid_.resolution();
  const auto index = [&](double v, double o) { return static_cast<int>(std::floor((v - o) / res)); };
  const int c0 = index(lo.x(), grid_.origin().x()), c1 = index(hi.x(), grid_.origin().x());
  const int r0 = index(lo.y(), grid_.origin().y()), r1 = index(hi.y(), grid_.origin().y());
  for (int row = r0; row <= r1; ++row)
    for (int col = c0; col <= c1; ++col)
      if (border(col, row)) {
        const Eigen::Vector2d min = cell_min(col, row);
        f(min, Eigen::Vector2d(min + Eigen::Vector2d::Constant(res)));
      }
}

double Walls::clearance(const Eigen::Vector2d& p, double range) const {
  double best = range;
  if (!grid_.free(grid_.cell_of(p))) return 0.0;
  const Eigen::Vector2d r = Eigen::Vector2d::Constant(range);
  for_border_cells(p - r, p + r, [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
    best = std::min(best, (closest_in_box(p, lo, hi) - p).norm());
  });
  return best;
}

bool Walls::segment_clear(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius) const {
  if (!grid_.free(grid_.cell_of(a)) || !grid_.free(grid_.cell_of(b))) return false;
  const Eigen::Vector2d r = Eigen::Vector2d::Constant(radius);
  bool clear = true;
  for_border_cells(a.cwiseMin(b) - r, a.cwiseMax(b) + r, [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
    if (!clear) return;
    if (segment_hits_box(a, b, lo, hi)) {
      clear = false;
      return;
    }
    // Disjoint convex sets: the distance is attained at a vertex of one of them.
    double d = std::min((closest_in_box(a, lo, hi) - a).norm(), (closest_in_box(b, lo, hi) - b).norm());
    for (const Eigen::Vector2d& corner : {lo, hi, Eigen::Vector2d(lo.x(), hi.y()), Eigen::Vector2d(hi.x(), lo.y())})
      d = std::min(d, point_segment_distance(corner, a, b));
    clear = d >= radius;
  });
  return clear;
}

void Walls::closest_points(const Eigen::Vector2d& p, double range, std::vector<Eigen::Vector2d>& out) const {
  if (++stamp_ == 0) {  // wrapped: forget every old stamp
    std::fill(seen_.begin(), seen_.end(), 0);
    stamp_ = 1;
  }
  const int w = grid_.width(), h = grid_.height();
  const Eigen::Vector2d r = Eigen::Vector2d::Constant(range);
  const GridCell lo = grid_.cell_of(p - r), hi = grid_.cell_of(p + r);
  for (int row = std::max(-1, lo.row); row <= std::min(h, hi.row); ++row)
    for (int col = std::max(-1, lo.col); col <= std::min(w, hi.col); ++col)
      for (int i : buckets_[static_cast<std::size_t>(row + 1) * static_cast<std::size_t>(w + 2) +
                            static_cast<std::size_t>(col + 1)]) {
        if (seen_[static_cast<std::size_t>(i)] == stamp_) continue;
        seen_[static_cast<std::size_t>(i)] = stamp_;
        const Piece& piece = pieces_[static_cast<std::size_t>(i)];
        if ((p - piece.a).dot(piece.normal) <= 0.0) continue;  // seen from behind: another piece is nearer
        const Eigen::Vector2d ab = piece.b - piece.a;
        const Eigen::Vector2d c = piece.a + std::clamp((p - piece.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) * ab;
        if ((c - p).squaredNorm() < range * range) out.push_back(c);
      }
}

}  // namespace hmr::world
