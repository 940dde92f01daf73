// The test rig the HIL suite runs on: a GPIO backend, a board on it, the recorded waveform and
// fault injection. Two rigs: MockChip (hil_mock_test) and a real gpiochip via libgpiod
// (hil_gpiod_test); the test bodies (hil_suite.cpp) are shared.
#pragma once

#include "facebooth/board/board_config.hpp"
#include "facebooth/gpio/line.hpp"

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace facebooth::hil {

class Rig {
 public:
  virtual ~Rig() = default;
  virtual gpio::GpioBackend& backend() = 0;
  // Six lines on the rig's chip: enable, advance, three triggers, LED.
  virtual board::BoardConfig board() const = 0;
  // Every edge written since the last clearEdges(), in write order.
  virtual std::vector<gpio::Edge> edges() const = 0;
  virtual void clearEdges() = 0;
  // Counting from now, the k-th edge on `offset` fails / is delayed (one-shot).
  virtual void failOnEdge(unsigned offset, int k) = 0;
  virtual void delayOnEdge(unsigned offset, int k, std::chrono::nanoseconds delay) = 0;
  // Another consumer holds the line until vacate().
  virtual Status occupy(unsigned offset, const std::string& consumer) = 0;
  virtual void vacate(unsigned offset) = 0;
  // Electrical level of a line as the chip sees it, when the rig can observe it.
  virtual std::optional<int> level(unsigned offset) const = 0;
};

struct RigParam {
  std::string name;
  std::function<std::unique_ptr<Rig>()> make;
};
inline std::ostream& operator<<(std::ostream& os, const RigParam& p) { return os << p.name; }

}  // namespace facebooth::hil
