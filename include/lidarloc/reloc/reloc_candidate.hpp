#pragma once
/// @file
/// RelocCandidate — one validated pose hypothesis of a relocalization request, and the
/// fixed-capacity, best-first list of distinct hypotheses that a RelocalizationResult carries
/// (the answer first when found; the competing places when the answer is `ambiguous`), so that a
/// caller (e.g. a tracker over the following scans) can keep several hypotheses alive without a
/// heap allocation per request.
///
/// Ranking: score × free_space_consistency (the relocalizer's own ranking of validated poses).
/// Two hypotheses are the same place when they are within `separation_m` of each other and their
/// yaws within `separation_rad`; the better one is kept.
///
/// Frames: T_map_base (robot base in the map frame). Heap: none. Thread safety: plain values.

#include <array>
#include <cmath>
#include <cstddef>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"

namespace lidarloc {

/// Capacity of RelocalizationResult::candidates.
inline constexpr std::size_t kMaxRelocCandidates = 8;

template <typename Scalar>
struct RelocCandidate {
  Pose2<Scalar> T_map_base;             ///< robot base in the map frame
  double score = 0.0;                   ///< mean hit of the static end points at T_map_base, [0, 1]
  double free_space_consistency = 0.0;  ///< fraction of checked beams not crossing occupied cells
  /// The relocalizer's ranking of validated hypotheses.
  double rank() const { return score * free_space_consistency; }
};

template <typename Scalar>
using RelocCandidateArray = std::array<RelocCandidate<Scalar>, kMaxRelocCandidates>;

/// Whether two hypotheses describe the same place (closer than separation_m and yaw closer than
/// separation_rad).
template <typename Scalar>
bool same_place(const RelocCandidate<Scalar>& a, const RelocCandidate<Scalar>& b, double separation_m,
                double separation_rad) {
  const double d = double((a.T_map_base.translation() - b.T_map_base.translation()).norm());
  return d <= separation_m && std::abs(angle_diff(double(a.T_map_base.yaw), double(b.T_map_base.yaw))) <= separation_rad;
}

namespace detail {
struct NoPayload {};
}  // namespace detail

/// Inserts `c` into the best-first list [0, count) of distinct places: replaces the entry of the
/// same place when `c` ranks higher (dropped otherwise), else inserts it at its rank; the worst
/// entry falls off a full list. Returns whether `c` was kept. `payload`, when given, is a parallel
/// array of per-entry data that moves with the entries (`p` is the new entry's).
template <typename Scalar, typename Payload = detail::NoPayload>
bool insert_candidate(RelocCandidateArray<Scalar>& list, std::size_t& count, const RelocCandidate<Scalar>& c,
                      double separation_m, double separation_rad,
                      std::array<Payload, kMaxRelocCandidates>* payload = nullptr, const Payload& p = Payload{}) {
  const double r = c.rank();
  for (std::size_t i = 0; i < count; ++i) {
    if (!same_place(list[i], c, separation_m, separation_rad)) continue;
    if (!(r > list[i].rank())) return false;
    for (std::size_t j = i; j + 1 < count; ++j) {  // remove the old entry
      list[j] = list[j + 1];
      if (payload) (*payload)[j] = (*payload)[j + 1];
    }
    --count;
    break;
  }
  std::size_t pos = 0;
  while (pos < count && list[pos].rank() >= r) ++pos;
  if (pos >= list.size()) return false;
  const std::size_t last = count < list.size() ? count : list.size() - 1;
  for (std::size_t j = last; j > pos; --j) {
    list[j] = list[j - 1];
    if (payload) (*payload)[j] = (*payload)[j - 1];
  }
  list[pos] = c;
  if (payload) (*payload)[pos] = p;
  if (count < list.size()) ++count;
  return true;
}

}  // namespace lidarloc
