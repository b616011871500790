#pragma once
// Symbols of a layer whose field has not changed yet in the chunk, kept instead of
// coded. The layered compressor leaves out a layer whose field never changed (its
// size is 0, docs/formats.md#laz), so coding such symbols is wasted unless the field
// changes later; then they are coded first, in their order, which gives the very
// bytes that coding each at its point would (a model changes only by the symbols
// coded with it, and each model belongs to one layer). Kept as runs of the same
// symbol with the same model, so a field that never changes costs a count.
#include <cstdint>
#include <vector>

#include "tmls/io/laz/arithmetic_encoder.hpp"
#include "tmls/io/laz/arithmetic_model.hpp"

namespace tmls::laz {

class DeferredSymbols {
 public:
  // The common case, the same symbol with the same model as the last one, is a count
  // (inline); a new run goes to the list.
  void add(SymbolModel& model, std::uint32_t symbol, std::uint32_t count = 1) {
    if (&model == run_.model && symbol == run_.symbol) {
      run_.count += count;
    } else {
      start_run(model, symbol, count);
    }
  }
  // Codes the kept symbols into `enc` and forgets them.
  void flush(ArithmeticEncoder& enc) {
    if (run_.count > 0) runs_.push_back(run_);
    for (const Run& r : runs_) enc.encode_repeated(*r.model, r.symbol, r.count);
    clear();
  }
  void clear() {
    runs_.clear();
    run_ = Run{};
  }

 private:
  struct Run {
    SymbolModel* model = nullptr;
    std::uint32_t symbol = 0;
    std::uint32_t count = 0;
  };
  void start_run(SymbolModel& model, std::uint32_t symbol, std::uint32_t count) {
    if (run_.count > 0) runs_.push_back(run_);
    run_ = Run{&model, symbol, count};
  }
  Run run_;                // the current run
  std::vector<Run> runs_;  // the runs before it
};

}  // namespace tmls::laz
