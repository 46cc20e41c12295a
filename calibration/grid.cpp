// Grid strategy: an n x m (x ...) design over the bounds; the response surfaces of both angles
// are fitted to it (calibrate.cpp reports them) and the best grid point is the result.
#include "calibration/search.hpp"

namespace pb::calibration::detail {

std::vector<std::vector<double>> grid_points(const CalibrateSettings& s) {
  const std::size_t p = s.parameters.size();
  std::vector<std::vector<double>> points{{}};
  for (std::size_t j = 0; j < p; ++j) {
    const int n = j < s.grid_points.size() ? s.grid_points[j] : 3;
    std::vector<std::vector<double>> next;
    for (const auto& prefix : points)
      for (int i = 0; i < n; ++i) {
        auto q = prefix;
        q.push_back(n > 1 ? static_cast<double>(i) / (n - 1) : 0.5);
        next.push_back(q);
      }
    points = std::move(next);
  }
  return points;
}

void run_grid(EvaluationStore& store, CalibrateResult& r) {
  store.evaluate(grid_points(store.settings()), "grid");
  r.converged = true;
  r.stop_reason = "grid evaluated";
}

}  // namespace pb::calibration::detail
