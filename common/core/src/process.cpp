#include "vantage/core/process.hpp"

#include <cstdio>
#include <exception>

#include "vantage/core/error.hpp"

namespace vantage {

namespace {

int report(std::string_view name, std::string_view what, const char* message, int code) {
  std::fprintf(stderr, "vantage_%.*s: %.*s%s\n", static_cast<int>(name.size()), name.data(),
               static_cast<int>(what.size()), what.data(), message);
  return code;
}

}  // namespace

int run_main(std::string_view name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    return report(name, "", e.what(), kExitConfig);
  } catch (const StartupError& e) {
    return report(name, "DDS start-up failed: ", e.what(), kExitDdsStartup);
  } catch (const std::exception& e) {
    return report(name, "unexpected: ", e.what(), kExitError);
  } catch (...) {
    return report(name, "unexpected: ", "an unknown exception", kExitError);
  }
}

}  // namespace vantage
