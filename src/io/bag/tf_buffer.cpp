#include "lidarloc/io/bag/tf_buffer.hpp"

#include <algorithm>
#include <cmath>

namespace lidarloc {

namespace {
constexpr int kMaxDepth = 64;  // a deeper chain is a cycle (a child re-parented onto its subtree)

bool same(const TfBuffer::Sample& a, const TfBuffer::Sample& b) {
  return (a.translation - b.translation).cwiseAbs().maxCoeff() <= 1e-12 &&
         std::abs(std::abs(a.rotation.dot(b.rotation)) - 1.0) <= 1e-12;
}
}  // namespace

int TfBuffer::index_of(std::string_view child) const {
  child = normalise(child);
  for (std::size_t i = 0; i < edges_.size(); ++i)
    if (edges_[i].child == child) return int(i);
  return -1;
}

void TfBuffer::add(std::string_view parent, std::string_view child, std::int64_t stamp_ns,
                   const Eigen::Vector3d& translation, const Eigen::Quaterniond& rotation, bool is_static) {
  parent = normalise(parent);
  child = normalise(child);
  if (child.empty() || parent == child) return;
  Sample s;
  s.stamp_ns = stamp_ns;
  s.translation = translation;
  const double norm = rotation.norm();
  s.rotation = std::isfinite(norm) && norm > 1e-9 ? Eigen::Quaterniond(rotation.coeffs() / norm) : Eigen::Quaterniond::Identity();
  if (!s.translation.allFinite()) return;
  int i = index_of(child);
  if (i < 0) {
    edges_.emplace_back();
    i = int(edges_.size() - 1);
    edges_.back().child = std::string(child);
  }
  Edge& e = edges_[std::size_t(i)];
  if (e.parent != parent) {  // new, or re-parented: the old samples described another edge
    e.parent = std::string(parent);
    e.samples.clear();
    e.constant = true;
  }
  e.is_static = e.is_static || is_static;
  if (is_static) {
    e.samples.assign(1, s);
    e.constant = true;
    return;
  }
  if (!e.samples.empty() && !same(e.samples.front(), s)) e.constant = false;
  if (e.samples.empty() || e.samples.back().stamp_ns <= stamp_ns) {
    e.samples.push_back(s);
  } else {
    const auto at = std::upper_bound(e.samples.begin(), e.samples.end(), stamp_ns,
                                     [](std::int64_t t, const Sample& x) { return t < x.stamp_ns; });
    e.samples.insert(at, s);
  }
}

bool TfBuffer::has_frame(std::string_view frame) const {
  frame = normalise(frame);
  for (const Edge& e : edges_)
    if (e.child == frame || e.parent == frame) return true;
  return false;
}

const TfBuffer::Edge* TfBuffer::edge(std::string_view child) const {
  const int i = index_of(child);
  return i < 0 ? nullptr : &edges_[std::size_t(i)];
}

bool TfBuffer::value_at(const Edge& e, std::int64_t t, Rigid3d& out) const {
  const auto make = [&out](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    out = Rigid3d::Identity();
    out.linear() = q.toRotationMatrix();
    out.translation() = p;
  };
  const auto& s = e.samples;
  if (s.empty()) return false;
  if (e.is_static || e.constant) {
    make(s.back().translation, s.back().rotation);
    return true;
  }
  const double tol_ns = params_.max_extrapolation_s * 1e9;
  if (t <= s.front().stamp_ns) {
    if (double(s.front().stamp_ns - t) > tol_ns) return false;
    make(s.front().translation, s.front().rotation);
    return true;
  }
  if (t >= s.back().stamp_ns) {
    if (double(t - s.back().stamp_ns) > tol_ns) return false;
    make(s.back().translation, s.back().rotation);
    return true;
  }
  const auto hi = std::upper_bound(s.begin(), s.end(), t, [](std::int64_t v, const Sample& x) { return v < x.stamp_ns; });
  const Sample& b = *hi;
  const Sample& a = *(hi - 1);
  const double span = double(b.stamp_ns - a.stamp_ns);
  const double u = span > 0 ? double(t - a.stamp_ns) / span : 0.0;
  make(a.translation + u * (b.translation - a.translation), a.rotation.slerp(u, b.rotation));
  return true;
}

TfLookup TfBuffer::lookup(std::string_view target, std::string_view source, std::int64_t stamp_ns) const {
  TfLookup r;
  if (const char* why = params_.invalid_reason()) {
    (void)why;
    r.status = TfStatus::invalid_params;
    return r;
  }
  target = normalise(target);
  source = normalise(source);
  if (!has_frame(target) || !has_frame(source)) {
    r.status = target == source ? TfStatus::ok : TfStatus::unknown_frame;
    return r;
  }
  // Chains of edge indices from each frame up to its root.
  int up_s[kMaxDepth], up_t[kMaxDepth];
  std::string_view frame_s[kMaxDepth + 1], frame_t[kMaxDepth + 1];
  const auto chain = [this](std::string_view f, int* up, std::string_view* frames) {
    int n = 0;
    frames[0] = f;
    while (n < kMaxDepth) {
      const int i = index_of(frames[n]);
      if (i < 0) break;
      up[n] = i;
      frames[n + 1] = edges_[std::size_t(i)].parent;
      ++n;
    }
    return n;
  };
  const int ns = chain(source, up_s, frame_s), nt = chain(target, up_t, frame_t);
  int cs = -1, ct = -1;
  for (int a = 0; a <= ns && cs < 0; ++a)
    for (int b = 0; b <= nt; ++b)
      if (frame_s[a] == frame_t[b]) {
        cs = a;
        ct = b;
        break;
      }
  if (cs < 0) {
    r.status = TfStatus::not_connected;
    return r;
  }
  // T_anc_source = T_anc_f(cs-1) · … · T_f1_source, and the same for the target.
  Rigid3d anc_source = Rigid3d::Identity(), anc_target = Rigid3d::Identity(), e;
  for (int k = cs - 1; k >= 0; --k) {
    if (!value_at(edges_[std::size_t(up_s[k])], stamp_ns, e)) {
      r.status = TfStatus::extrapolation;
      return r;
    }
    anc_source = anc_source * e;
  }
  for (int k = ct - 1; k >= 0; --k) {
    if (!value_at(edges_[std::size_t(up_t[k])], stamp_ns, e)) {
      r.status = TfStatus::extrapolation;
      return r;
    }
    anc_target = anc_target * e;
  }
  r.transform = anc_target.inverse() * anc_source;
  r.status = TfStatus::ok;
  return r;
}

}  // namespace lidarloc
