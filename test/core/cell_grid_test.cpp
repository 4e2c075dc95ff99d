// The cell grid: dimensions, row/column lookup with clamping, and the intrusive lists against a
// brute-force model under random insert / move / remove.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "test_util.hpp"
#include "vibrobed/core/cell_grid.hpp"

namespace vibrobed {
namespace {

using test::Rng;

TEST(CellGrid, DimensionsCoverTheBoxWithCellsAtLeastOneDiameter) {
  Rng rng(5);
  for (int k = 0; k < 2000; ++k) {
    const double d = rng.log_uniform(1e-4, 1e-2);
    const double w = d * rng.uniform(3.0, 500.0);
    const double bottom = -rng.uniform(0.0, 0.05);
    const double top = bottom + d * rng.uniform(0.5, 500.0);
    CellGrid grid;
    grid.reset(10, w, d, bottom, top, true);
    EXPECT_EQ(grid.cols(), static_cast<int>(std::floor(w / d)));
    EXPECT_NEAR(grid.cell_m() * grid.cols(), w, 1e-12 * w);
    // Partners of a disk are in the 3x3 neighbourhood only if a cell is at least a diameter
    // wide (to the engine's own 1e-12 slack for "wider than a cell").
    EXPECT_GE(grid.cell_m() * (1.0 + 1e-12), d) << "w = " << w << ", d = " << d;
    EXPECT_GE(grid.rows(), 1);
    EXPECT_GE(grid.rows() * grid.cell_m(), (top - bottom) * (1.0 - 1e-12));
    EXPECT_LT((grid.rows() - 1) * grid.cell_m(), top - bottom + 1e-12 * (top - bottom));
    EXPECT_EQ(grid.y_bottom_m(), bottom);
    EXPECT_TRUE(grid.periodic());
  }
  // The paper's box: 30 d0 wide, 30 columns of exactly d0.
  CellGrid grid;
  grid.reset(180, 30 * 1.5e-3, 1.5e-3, -0.01, 200 * 1.5e-3, true);
  EXPECT_GE(grid.cols(), 29);
  EXPECT_LE(grid.cols(), 30);
}

TEST(CellGrid, PeriodicBoxNeedsThreeColumns) {
  CellGrid grid;
  EXPECT_THROW(grid.reset(4, 2.9e-3, 1e-3, 0.0, 0.01, true), std::invalid_argument);
  EXPECT_NO_THROW(grid.reset(4, 3.0e-3, 1e-3, 0.0, 0.01, true));
  // Aperiodic boxes may be one or two cells wide; narrower than a cell is one column.
  EXPECT_NO_THROW(grid.reset(4, 2.9e-3, 1e-3, 0.0, 0.01, false));
  EXPECT_EQ(grid.cols(), 2);
  grid.reset(4, 0.5e-3, 1e-3, 0.0, 0.01, false);
  EXPECT_EQ(grid.cols(), 1);
}

TEST(CellGrid, RowAndColumnLookupClamps) {
  CellGrid grid;
  const double w = 0.045, d = 1.5e-3, bottom = -0.0123, top = 0.3;
  grid.reset(1, w, d, bottom, top, true);
  const int cols = grid.cols(), rows = grid.rows();
  // Outside the box: clamped to the edge cells (the bottom and top rows extend to -inf / +inf).
  EXPECT_EQ(grid.col_of(-1e-9), 0);
  EXPECT_EQ(grid.col_of(-0.5 * w), 0);
  EXPECT_EQ(grid.col_of(w), cols - 1);
  EXPECT_EQ(grid.col_of(1.5 * w), cols - 1);
  EXPECT_EQ(grid.row_of(bottom - 1.0), 0);
  EXPECT_EQ(grid.row_of(-std::numeric_limits<double>::infinity()), 0);
  EXPECT_EQ(grid.row_of(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(grid.row_of(top + 1.0), rows - 1);
  EXPECT_EQ(grid.row_of(1e300), rows - 1);
  EXPECT_EQ(grid.row_of(std::numeric_limits<double>::infinity()), rows - 1);
  // Inside: the cell's edges bracket the point (away from the edges by round-off).
  Rng rng(6);
  for (int k = 0; k < 100000; ++k) {
    const double x = rng.uniform(0.0, w), y = rng.uniform(bottom, top);
    const int c = grid.col_of(x), r = grid.row_of(y);
    ASSERT_GE(c, 0);
    ASSERT_LT(c, cols);
    ASSERT_GE(r, 0);
    ASSERT_LT(r, rows);
    const double eps = 1e-12 * d;
    if (x > grid.col_left_m(c) + eps && x < grid.col_left_m(c) + grid.cell_m() - eps) continue;
    EXPECT_GE(x, grid.col_left_m(c) - eps) << x;
    EXPECT_LE(x, grid.col_left_m(c) + grid.cell_m() + eps) << x;
    EXPECT_GE(y, grid.row_bottom_m(r) - eps) << y;
    EXPECT_LE(y, grid.row_bottom_m(r) + grid.cell_m() + eps) << y;
  }
  for (int c = 0; c < cols; ++c) {
    EXPECT_EQ(grid.col_of(grid.col_left_m(c) + 0.5 * grid.cell_m()), c);
    for (int r = 0; r < rows; r += 7) {
      const int cell = grid.cell(c, r);
      EXPECT_EQ(grid.col(cell), c);
      EXPECT_EQ(grid.row(cell), r);
      EXPECT_EQ(grid.row_of(grid.row_bottom_m(r) + 0.5 * grid.cell_m()), r);
    }
  }
}

/// Every list against the model: each disk in the grid appears exactly once, in its cell.
::testing::AssertionResult consistent(const CellGrid& grid, const std::vector<int>& model) {
  const auto n = static_cast<std::int32_t>(model.size());
  std::vector<int> seen(model.size(), 0);
  for (int cell = 0; cell < grid.cols() * grid.rows(); ++cell) {
    int length = 0;
    for (std::int32_t d = grid.head(cell); d != CellGrid::kNone; d = grid.next(d)) {
      if (d < 0 || d >= n)
        return ::testing::AssertionFailure() << "bad disk id " << d << " in cell " << cell;
      if (++length > n) return ::testing::AssertionFailure() << "cycle in cell " << cell;
      if (model[static_cast<std::size_t>(d)] != cell)
        return ::testing::AssertionFailure()
               << "disk " << d << " listed in cell " << cell << ", model says "
               << model[static_cast<std::size_t>(d)];
      ++seen[static_cast<std::size_t>(d)];
    }
  }
  for (std::int32_t d = 0; d < n; ++d) {
    const int want = model[static_cast<std::size_t>(d)];
    if (grid.cell_of(d) != want)
      return ::testing::AssertionFailure()
             << "cell_of(" << d << ") = " << grid.cell_of(d) << ", model " << want;
    if (seen[static_cast<std::size_t>(d)] != (want == CellGrid::kNone ? 0 : 1))
      return ::testing::AssertionFailure()
             << "disk " << d << " listed " << seen[static_cast<std::size_t>(d)] << " times";
    if (want == CellGrid::kNone && grid.next(d) != CellGrid::kNone)
      return ::testing::AssertionFailure()
             << "removed disk " << d << " still links to " << grid.next(d);
  }
  return ::testing::AssertionSuccess();
}

TEST(CellGrid, InsertMoveRemoveAgainstAModel) {
  Rng rng(11);
  CellGrid grid;
  const std::size_t n = 400;
  grid.reset(n, 0.02, 1e-3, 0.0, 0.006, false);  // 20 x 6 cells: crowded lists
  const int cells = grid.cols() * grid.rows();
  std::vector<int> model(n, CellGrid::kNone);
  ASSERT_TRUE(consistent(grid, model));
  for (int k = 0; k < 100000; ++k) {
    const auto d = static_cast<std::int32_t>(rng.integer(0, static_cast<int>(n) - 1));
    const int cell = rng.integer(0, cells - 1);
    const double u = rng.uniform(0.0, 1.0);
    if (u < 0.3) {
      if (model[static_cast<std::size_t>(d)] == CellGrid::kNone) {
        grid.insert(d, cell);
        model[static_cast<std::size_t>(d)] = cell;
      }
    } else if (u < 0.8) {  // move: also inserts a disk that is in no cell (the engine relies on it)
      grid.move(d, cell);
      model[static_cast<std::size_t>(d)] = cell;
    } else {  // remove, also of a disk in no cell (a no-op)
      grid.remove(d);
      model[static_cast<std::size_t>(d)] = CellGrid::kNone;
    }
    if (k % 97 == 0) {
      ASSERT_TRUE(consistent(grid, model)) << "after operation " << k;
    }
  }
  EXPECT_TRUE(consistent(grid, model));
  // A reset empties the grid.
  grid.reset(n, 0.02, 1e-3, 0.0, 0.006, false);
  EXPECT_TRUE(consistent(grid, std::vector<int>(n, CellGrid::kNone)));
}

}  // namespace
}  // namespace vibrobed
