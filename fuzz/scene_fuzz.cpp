// Scene TOML with --set overrides (pipeline/src/scene_config.cpp). The input is the TOML text,
// then, after each NUL byte, one --set argument. Every getter is called on every key, so type
// mismatches in the file are exercised as well as parsing; only ConfigError may come out.
#include "fracture/pipeline/scene_config.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace {

void visit(const fracture::pipeline::SceneConfig& config, const toml::table& table,
           const std::string& prefix) {
  for (const auto& [name, node] : table) {
    const std::string key =
        prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const toml::table* sub = node.as_table()) {
      visit(config, *sub, key);
      continue;
    }
    const auto attempt = [&](auto getter) {
      try {
        getter();
      } catch (const fracture::pipeline::ConfigError&) {
      }
    };
    attempt([&] { (void)config.number(key, "m"); });
    attempt([&] { (void)config.integer(key); });
    attempt([&] { (void)config.string(key); });
    attempt([&] { (void)config.boolean_or(key, false); });
    attempt([&] { (void)config.string_list_or(key, {}); });
  }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t end = input.find('\0');
  const std::string_view text = input.substr(0, end);
  std::vector<std::string> overrides;
  for (std::size_t start = end; start != std::string_view::npos && start < input.size();) {
    const std::size_t next = input.find('\0', start + 1);
    overrides.emplace_back(input.substr(
        start + 1, next == std::string_view::npos ? std::string_view::npos : next - start - 1));
    start = next;
  }
  try {
    const auto config = fracture::pipeline::SceneConfig::parse(text, "fuzz.toml", overrides);
    visit(config, config.table(), "");
    config.check_all_used();
  } catch (const fracture::pipeline::ConfigError&) {
  }
  return 0;
}
