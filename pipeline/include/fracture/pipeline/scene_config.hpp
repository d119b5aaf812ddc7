// A scene file (TOML) with command-line overrides, read key by key.
//
// Every getter records the dotted key it read; check_all_used() then reports any key in the
// file or in --set that no getter asked for, so a misspelt key is an error, never silently
// ignored. Errors name the file and line (or the --set argument), the key, what was expected
// and what was found. Values are SI: each getter takes the unit only to put it in messages.
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace fracture::pipeline {

/// A scene file or override that cannot be used; what() is the full message.
class ConfigError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

class SceneConfig {
public:
  /// Parses `file` and applies each "key.path=value" override (value read as TOML; a bare
  /// word that is not a number or boolean is taken as a string).
  static SceneConfig load(const std::filesystem::path& file,
                          const std::vector<std::string>& overrides = {});
  /// Same, from TOML text (tests); `origin` stands for the file name in messages.
  static SceneConfig parse(std::string_view text, std::string origin,
                           const std::vector<std::string>& overrides = {});

  bool has(std::string_view key) const;

  double number(std::string_view key, std::string_view unit) const;
  double number_or(std::string_view key, double fallback, std::string_view unit) const;
  std::optional<double> optional_number(std::string_view key, std::string_view unit) const;
  std::int64_t integer(std::string_view key) const;
  std::int64_t integer_or(std::string_view key, std::int64_t fallback) const;
  std::string string(std::string_view key) const;
  std::string string_or(std::string_view key, std::string fallback) const;
  bool boolean_or(std::string_view key, bool fallback) const;
  std::vector<std::string> string_list_or(std::string_view key,
                                          std::vector<std::string> fallback) const;

  // --- Checked getters: the one set every scene kind uses. Each reads like number_or /
  // integer_or (so a non-finite number is already refused) and then checks a range; a value out
  // of range fails naming the key, the expected range with its unit and the value found. The
  // forms without a fallback make the key required ("missing: ...").
  double positive(std::string_view key, std::string_view unit) const;
  double positive_or(std::string_view key, double fallback, std::string_view unit) const;
  std::optional<double> optional_positive(std::string_view key, std::string_view unit) const;
  double non_negative_or(std::string_view key, double fallback, std::string_view unit) const;
  /// In [lo, hi] (both finite).
  double number_in_or(std::string_view key, double fallback, double lo, double hi,
                      std::string_view unit) const;
  /// An integer in [lo, hi].
  std::int64_t integer_in_or(std::string_view key, std::int64_t fallback, std::int64_t lo,
                             std::int64_t hi) const;
  std::optional<std::int64_t> optional_integer_in(std::string_view key, std::int64_t lo,
                                                  std::int64_t hi) const;
  /// A count of things, >= 1 (0 is refused: a count never means "all"); absent: nullopt.
  std::optional<std::int64_t> optional_count(std::string_view key, std::int64_t hi) const;
  /// A random seed in [0, 2^53] (exact as a TOML integer and as a double).
  std::uint64_t seed_or(std::string_view key, std::uint64_t fallback) const;
  /// One of `choices`; the message lists them.
  std::string choice_or(std::string_view key, std::string fallback,
                        std::initializer_list<std::string_view> choices) const;
  /// A key that was renamed: fails, naming `new_key`, when `old_key` is present.
  void refuse_renamed(std::string_view old_key, std::string_view new_key) const;

  /// Throws ConfigError naming `key` and where it was set: "<where>: key 'k': <message>".
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;

  /// Throws ConfigError listing every key that no getter read.
  void check_all_used() const;

  const std::filesystem::path& file() const { return file_; }
  /// Directory of the scene file, to resolve relative paths inside it.
  std::filesystem::path directory() const;
  /// Every key and value as read (after overrides), for summaries.
  const toml::table& table() const { return table_; }

private:
  const toml::node* find(std::string_view key) const;
  std::string where(std::string_view key) const;

  toml::table table_;
  std::filesystem::path file_;
  std::string origin_;
  std::set<std::string, std::less<>> overridden_;
  mutable std::set<std::string, std::less<>> used_;
};

} // namespace fracture::pipeline
