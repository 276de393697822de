#pragma once
// Runs a RANSAC fitter object and copies its inliers into the test's own vector, so the tests
// compare them with the ground truth in one line.
#include <cstdint>
#include <utility>
#include <vector>

namespace lidarloc_test {

template <typename Fitter, typename... Args>
auto fit_into(Fitter&& fitter, std::vector<std::uint32_t>& inliers, Args&&... args) {
  auto r = fitter.fit(std::forward<Args>(args)...);
  inliers = fitter.inliers();
  return r;
}

}  // namespace lidarloc_test
