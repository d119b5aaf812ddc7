// A scene file (TOML) with command-line overrides, read key by key.
//
// Every getter records the dotted key it read; check_all_used() then reports any key in the
// file or in --set that no getter asked for, so a misspelt key is an error, never silently
// ignored. Errors name the file and line (or the --set argument), the key, what was expected
// and what was found. Values are SI: each getter takes the unit only to put it in messages.
#pragma once

#include <filesystem>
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
