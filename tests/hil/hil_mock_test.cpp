// The HIL suite on the MockChip backend, with the shipped mock board file.
#include "hil_rig.hpp"

#include "facebooth/gpio/mock_chip.hpp"

#include <gtest/gtest.h>

namespace facebooth::hil {
namespace {

class MockRig final : public Rig {
 public:
  MockRig() {
    auto b = board::loadBoard(std::string(FACEBOOTH_SOURCE_DIR) + "/firmware/board/boards/mock.json");
    if (!b) throw std::runtime_error(b.error().what());
    board_ = *b;
    chip_ = backend_.addChip(board_.projectorEnable.chip, 8);
  }
  gpio::GpioBackend& backend() override { return backend_; }
  board::BoardConfig board() const override { return board_; }
  std::vector<gpio::Edge> edges() const override { return chip_->edges(); }
  void clearEdges() override { chip_->clearEdges(); }
  void failOnEdge(unsigned offset, int k) override { chip_->failOnEdge(offset, k); }
  void delayOnEdge(unsigned offset, int k, std::chrono::nanoseconds d) override {
    chip_->delayOnEdge(offset, k, d);
  }
  Status occupy(unsigned offset, const std::string& consumer) override {
    chip_->setBusy(offset, consumer);
    return {};
  }
  void vacate(unsigned offset) override { chip_->releaseBusy(offset); }
  std::optional<int> level(unsigned offset) const override { return chip_->level(offset); }

 private:
  gpio::MockBackend backend_;
  std::shared_ptr<gpio::MockChip> chip_;
  board::BoardConfig board_;
};

}  // namespace

std::vector<RigParam> hilRigs() {
  return {{"mock", [] { return std::unique_ptr<Rig>(new MockRig()); }}};
}

}  // namespace facebooth::hil
