// Cell grids built in code for tests (1 mm cells, alpha 30 deg, origin 0).
#pragma once
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"

namespace sfcarve::testing {

inline std::shared_ptr<CellGrid> makeGrid(std::vector<Ijk> cells) {
  auto g = std::make_shared<CellGrid>();
  g->geom = LatticeGeometry::make(1.0, 30.0);
  g->cells = std::move(cells);
  g->rebuildLookup();
  return g;
}

// Random shapes in an n^3 block moved by `offset`: a blob keeping 85% of the cells (shape 0),
// or a ball with random holes (non-carvable cells inside, shape 1).
inline std::shared_ptr<CellGrid> randomGrid(std::mt19937* rng, int n, int shape, const Ijk& offset) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ijk> cells;
  const double r = 0.5 * n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const double x = i + 0.5 - r, y = j + 0.5 - r, z = k + 0.5 - r;
        const bool keep =
            shape == 0 ? u(*rng) < 0.85 : (x * x + y * y + z * z < r * r && u(*rng) < 0.97);
        if (keep) cells.push_back(Ijk(i, j, k) + offset);
      }
  return makeGrid(cells);
}

}  // namespace sfcarve::testing
