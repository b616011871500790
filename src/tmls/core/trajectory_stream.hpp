#pragma once
// A trajectory as a stream of epochs in time order: what the estimator's passes
// produce (TrajectorySink) and what the writers, the evaluation and the point stage
// consume (TrajectorySource), so that a 20 M-epoch trajectory need not be held whole
// (docs/architecture.md "Memory"). The in-memory Trajectory is one form of each
// (TrajectoryCollector, TrajectoryView); io/trajectory_spill.hpp is the file form.
#include <cstddef>

#include "tmls/core/trajectory.hpp"

namespace tmls {

// One epoch of a Trajectory (core/trajectory.hpp, the same fields).
struct TrajectoryEpoch {
  double time_s = 0.0;
  double chainage_m = 0.0;            // unused when the stream has no chainage
  Vec3 position_nav = Vec3::Zero();
  Attitude attitude;
  Vec3 sigma_nav = Vec3::Zero();      // unused when the stream has no sigmas
};

// What every epoch of a stream carries besides time, position and attitude.
struct TrajectoryLayout {
  bool chainage = true;
  bool sigma = false;
};

// Takes epochs in time order.
class TrajectorySink {
 public:
  virtual ~TrajectorySink() = default;
  // Before the first push; `size_hint` is the number of epochs to come (0: unknown).
  virtual void start(const TrajectoryLayout& layout, std::size_t size_hint) = 0;
  virtual void push(const TrajectoryEpoch& epoch) = 0;
};

// Gives epochs in time order, once.
class TrajectorySource {
 public:
  virtual ~TrajectorySource() = default;
  virtual TrajectoryLayout layout() const = 0;
  virtual std::size_t size() const = 0;  // epochs in the whole stream
  // Up to `max` next epochs into `out`; the number given, 0 at the end.
  virtual std::size_t read(TrajectoryEpoch* out, std::size_t max) = 0;
  bool next(TrajectoryEpoch& epoch) { return read(&epoch, 1) == 1; }
};

// Appends the epochs to a Trajectory (sigma_nav filled when the layout has sigmas).
class TrajectoryCollector : public TrajectorySink {
 public:
  explicit TrajectoryCollector(Trajectory& trajectory) : trajectory_(trajectory) {}
  void start(const TrajectoryLayout& layout, std::size_t size_hint) override;
  void push(const TrajectoryEpoch& epoch) override;

 private:
  Trajectory& trajectory_;
  TrajectoryLayout layout_;
};

// The epochs of a Trajectory: every `decimation`-th and the last.
class TrajectoryView : public TrajectorySource {
 public:
  explicit TrajectoryView(const Trajectory& trajectory, std::size_t decimation = 1);
  TrajectoryLayout layout() const override;
  std::size_t size() const override { return rows_; }
  std::size_t read(TrajectoryEpoch* out, std::size_t max) override;

 private:
  const Trajectory& trajectory_;
  std::size_t decimation_;
  std::size_t rows_ = 0;
  std::size_t next_row_ = 0;
};

// Epoch i of a Trajectory.
TrajectoryEpoch epoch_of(const Trajectory& trajectory, std::size_t i);

// The whole stream into memory.
Trajectory collect(TrajectorySource& source);

// The first and last epoch of a stream and its size, for what needs only those
// (report.json's span, the survey's duration and length).
struct TrajectoryEnds {
  std::size_t size = 0;
  TrajectoryLayout layout;
  TrajectoryEpoch first, last;
};

}  // namespace tmls
