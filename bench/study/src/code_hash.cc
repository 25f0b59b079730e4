#include "evtraj/study/code_hash.h"

#include "evtraj/core/util/error.h"

namespace evtraj::study {

std::string CodeHash(std::string_view module) {
  for (int i = 0; i < detail::kCodeHashCount; ++i)
    if (module == detail::kCodeHashes[i].module) return detail::kCodeHashes[i].hash;
  Fail("code hash: no module '", std::string(module),
       "' in the build's table (cmake/CodeHash.cmake)");
}

std::string Toolchain() { return detail::kToolchain; }

nlohmann::json CodeHashes(const std::vector<std::string_view>& modules) {
  nlohmann::json out = nlohmann::json::object();
  for (std::string_view m : modules) out[std::string(m)] = CodeHash(m);
  out["toolchain"] = CodeHash("toolchain");
  return out;
}

nlohmann::json AllCodeHashes() {
  nlohmann::json out = nlohmann::json::object();
  for (int i = 0; i < detail::kCodeHashCount; ++i)
    out[detail::kCodeHashes[i].module] = detail::kCodeHashes[i].hash;
  return out;
}

}  // namespace evtraj::study
