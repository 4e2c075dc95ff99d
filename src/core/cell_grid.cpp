#include "vibrobed/core/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vibrobed {

void CellGrid::reset(std::size_t n, double width_m, double min_cell_m, double y_bottom_m,
                     double y_top_m, bool periodic_x, double x_left_m) {
  cols_ = std::max(1, static_cast<int>(std::floor(width_m / min_cell_m)));
  if (periodic_x && cols_ < 3) throw std::invalid_argument("periodic box narrower than 3 cells");
  width_ = width_m;
  x_left_ = x_left_m;
  cell_m_ = width_m / cols_;
  y_bottom_ = y_bottom_m;
  rows_ = std::max(1, static_cast<int>(std::ceil((y_top_m - y_bottom_m) / cell_m_)));
  periodic_ = periodic_x;
  head_.assign(static_cast<std::size_t>(cols_) * rows_, kNone);
  count_.assign(static_cast<std::size_t>(cols_) * rows_, 0);
  max_count_ = 0;
  next_.assign(n, kNone);
  prev_.assign(n, kNone);
  cell_of_.assign(n, kNone);
  big_.assign(head_.size(), {});
}

void CellGrid::remove_big(std::uint32_t disk, int c) {
  auto& list = big_[c];
  const auto it = std::find(list.begin(), list.end(), disk);
  if (it == list.end()) return;
  *it = list.back();
  list.pop_back();
}

int CellGrid::col_of(double x) const {
  const double c = std::floor((x - x_left_) / cell_m_);
  if (!(c >= 0.0)) return 0;  // also NaN-safe
  return c >= cols_ - 1 ? cols_ - 1 : static_cast<int>(c);
}

int CellGrid::row_of(double y) const {
  const double r = std::floor((y - y_bottom_) / cell_m_);
  if (!(r >= 0.0)) return 0;  // also NaN-safe
  return r >= rows_ - 1 ? rows_ - 1 : static_cast<int>(r);
}

void CellGrid::insert(std::int32_t d, int c) {
  cell_of_[d] = c;
  prev_[d] = kNone;
  next_[d] = head_[c];
  if (head_[c] != kNone) prev_[head_[c]] = d;
  head_[c] = d;
  if (++count_[c] > max_count_) max_count_ = count_[c];
}

void CellGrid::remove(std::int32_t d) {
  const int c = cell_of_[d];
  if (c == kNone) return;
  if (prev_[d] != kNone) {
    next_[prev_[d]] = next_[d];
  } else {
    head_[c] = next_[d];
  }
  if (next_[d] != kNone) prev_[next_[d]] = prev_[d];
  next_[d] = prev_[d] = kNone;
  cell_of_[d] = kNone;
  --count_[c];
}

}  // namespace vibrobed
