#include "tmls/io/static_spans.hpp"

#include <cstddef>
#include <algorithm>
#include <vector>

namespace tmls {

namespace {

// A double-ended queue of indices on one vector whose front only moves forward (the
// window's start): no allocation per restart, as std::deque's assign had.
class IndexQueue {
 public:
  bool empty() const { return head_ == v_.size(); }
  std::size_t front() const { return v_[head_]; }
  std::size_t back() const { return v_.back(); }
  void pop_front() { ++head_; }
  void pop_back() { v_.pop_back(); }
  void push_back(std::size_t i) {
    if (head_ > 4096 && 2 * head_ > v_.size()) {  // drop the consumed front
      v_.erase(v_.begin(), v_.begin() + static_cast<std::ptrdiff_t>(head_));
      head_ = 0;
    }
    v_.push_back(i);
  }
  void restart(std::size_t i) {
    v_.assign(1, i);
    head_ = 0;
  }

 private:
  std::vector<std::size_t> v_;
  std::size_t head_ = 0;
};

}  // namespace

// Two pointers with monotonic deques (sliding-window min and max): for each start
// index l the furthest end r(l) with max - min <= tolerance, r(l) non-decreasing in l.
// Every window [l, r(l)] lasting min_duration_s or more is static; overlapping ones
// are merged, so a span is the union of such windows (SPEC 2).
std::vector<TimeSpan> find_static_spans(const OdometerSeries& odometer, double tolerance_m,
                                        double min_duration_s) {
  std::vector<TimeSpan> spans;
  const auto& t = odometer.time_s;
  const auto& d = odometer.distance_m;
  const std::size_t n = std::min(t.size(), d.size());
  if (n == 0) return spans;

  IndexQueue max_q;  // indices, distance decreasing
  IndexQueue min_q;  // indices, distance increasing
  std::size_t r = 0;              // one past the window end
  bool open = false;
  std::size_t span_begin = 0, span_end = 0;  // indices of the open span

  for (std::size_t l = 0; l < n; ++l) {
    while (!max_q.empty() && max_q.front() < l) max_q.pop_front();
    while (!min_q.empty() && min_q.front() < l) min_q.pop_front();
    if (r <= l) {  // empty window: restart it at l
      r = l + 1;
      max_q.restart(l);
      min_q.restart(l);
    }
    while (r < n) {
      const double hi = std::max(d[max_q.front()], d[r]);
      const double lo = std::min(d[min_q.front()], d[r]);
      if (hi - lo > tolerance_m) break;
      while (!max_q.empty() && d[max_q.back()] <= d[r]) max_q.pop_back();
      max_q.push_back(r);
      while (!min_q.empty() && d[min_q.back()] >= d[r]) min_q.pop_back();
      min_q.push_back(r);
      ++r;
    }
    const std::size_t last = r - 1;
    if (t[last] - t[l] >= min_duration_s) {
      if (open && l <= span_end) {
        span_end = std::max(span_end, last);
      } else {
        if (open) spans.push_back({t[span_begin], t[span_end]});
        open = true;
        span_begin = l;
        span_end = last;
      }
    }
  }
  if (open) spans.push_back({t[span_begin], t[span_end]});
  return spans;
}

}  // namespace tmls
