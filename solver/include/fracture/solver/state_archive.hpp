// A world's dynamic state as bytes, for checkpoints that restore a run instead of replaying it.
//
// StateWriter appends fixed-width little-endian fields (the bits of every double, so a restored
// state is the saved one bit for bit); StateReader reads them back in the same order and throws
// StateError on a truncated buffer, a section tag that is not the expected one, or a count that
// does not fit the world it is read into. The format carries no type information beyond the
// section tags: the reader and the writer are the same code (World::save_state /
// restore_state, FragmentWorld::save_state / restore_state). Pure computation, no I/O: the
// pipeline writes the bytes to a file (atomically) and reads them back.
#pragma once

#include <bit>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fracture/solver/vec2.hpp"

namespace fracture::solver {

/// A state buffer that cannot be read into this world: truncated, another section where one
/// was expected, or a size that does not match.
struct StateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class StateWriter {
public:
  void u64(std::uint64_t x) {
    for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<char>((x >> (8 * i)) & 0xffu));
  }
  void i64(std::int64_t x) { u64(static_cast<std::uint64_t>(x)); }
  void f64(double x) { u64(std::bit_cast<std::uint64_t>(x)); }
  void boolean(bool x) { u64(x ? 1u : 0u); }
  void vec2(Vec2 p) {
    f64(p.x);
    f64(p.y);
  }
  /// A section tag: the reader checks it, so a reader and writer out of step fail loudly.
  void tag(std::string_view name) {
    u64(name.size());
    bytes_.append(name);
  }
  void size(std::size_t n) { u64(n); }

  const std::string& bytes() const { return bytes_; }

private:
  std::string bytes_;
};

class StateReader {
public:
  explicit StateReader(std::string_view bytes) : bytes_(bytes) {}

  std::uint64_t u64() {
    need(8, "a number");
    std::uint64_t x = 0;
    for (int i = 0; i < 8; ++i) {
      x |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[at_ + i])) << (8 * i);
    }
    at_ += 8;
    return x;
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  bool boolean() {
    const std::uint64_t x = u64();
    if (x > 1) throw StateError("state: a flag is " + std::to_string(x) + ", expected 0 or 1");
    return x == 1;
  }
  Vec2 vec2() {
    const double x = f64();
    return {x, f64()};
  }
  /// Throws StateError unless the next section is `name`.
  void tag(std::string_view name) {
    const std::uint64_t n = u64();
    if (n > 64) throw StateError("state: expected section '" + std::string(name) + "'");
    need(static_cast<std::size_t>(n), "a section name");
    const std::string_view found = bytes_.substr(at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    if (found != name) {
      throw StateError("state: expected section '" + std::string(name) + "', found '" +
                       std::string(found) + "'");
    }
  }
  /// A count, refused above `limit` (what the world holds, or what the bytes left could hold).
  std::size_t size(std::size_t limit, std::string_view what) {
    const std::uint64_t n = u64();
    if (n > limit) {
      throw StateError("state: " + std::string(what) + " count " + std::to_string(n) +
                       ", at most " + std::to_string(limit) + " expected");
    }
    return static_cast<std::size_t>(n);
  }
  /// A count that must equal `expected` (a size fixed by the world's definition).
  void expect_size(std::size_t expected, std::string_view what) {
    const std::uint64_t n = u64();
    if (n != expected) {
      throw StateError("state: " + std::string(what) + " count " + std::to_string(n) +
                       ", the world has " + std::to_string(expected));
    }
  }
  /// Bytes not read yet (a count can hold at most this many 8-byte fields).
  std::size_t left() const { return bytes_.size() - at_; }
  bool done() const { return at_ == bytes_.size(); }

private:
  void need(std::size_t n, const char* what) {
    if (bytes_.size() - at_ < n) {
      throw StateError(std::string("state: truncated (") + what + " expected at byte " +
                       std::to_string(at_) + " of " + std::to_string(bytes_.size()) + ")");
    }
  }

  std::string_view bytes_;
  std::size_t at_ = 0;
};

} // namespace fracture::solver
