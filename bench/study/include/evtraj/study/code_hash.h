// What code and which program made a result. The stage cache puts the code hashes of the modules
// a stage runs into its key, so a cached result never outlives the code that computed it.
// The table is generated at build time (cmake/CodeHash.cmake) from the bytes and paths of every
// source and header of each module; it changes with any edit, comments included.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace evtraj::study {

namespace detail {
struct CodeHashEntry {
  const char* module;
  const char* hash;
};
extern const CodeHashEntry kCodeHashes[];
extern const int kCodeHashCount;
extern const char* const kToolchain;
}  // namespace detail

// The hash (16 hex digits) of one module's sources: "core_util", "core_events", "core_track",
// "core_learn", "scene", "sim", "emulator", or a study stage's own source ("stage_simulate", ...).
// Throws evtraj::Error for an unknown module (a stage naming a module the build does not hash).
std::string CodeHash(std::string_view module);

// The build the hashes' "toolchain" entry is made of, readable: compiler and version, build type,
// flags and instruction set, Eigen version.
std::string Toolchain();

// {module: hash} for the given modules and "toolchain" (the build's compiler, type and flags,
// which change roundings): the "code" part of a stage key.
nlohmann::json CodeHashes(const std::vector<std::string_view>& modules);

// Every module's hash (for results.json).
nlohmann::json AllCodeHashes();

// The program version (CMake project version) and the git commit of the build ("unknown" outside
// a git checkout; "-dirty" when built with uncommitted changes).
const char* ProgramVersion();
const char* ProgramCommit();

}  // namespace evtraj::study
