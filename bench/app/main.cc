// evtraj: the simulation-backed dataset generator and benchmark for event-camera trajectory
// prediction. One subcommand per stage of the pipeline.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "app/commands.h"
#include "evtraj/core/util/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "evtraj: simulate bouncing-ball throws, emulate an ATIS event camera, track, sample,\n"
      "train a seq2seq LSTM and benchmark sampling strategies (Monforte et al. 2020)."};
  app.set_version_flag("--version", "evtraj " EVTRAJ_VERSION);
  app.require_subcommand(1);
  // --help shows every option's bound value as its default (subcommands inherit this), so the
  // descriptions give the meaning and unit, never a hand-typed default that can drift.
  app.option_defaults()->always_capture_default();
  evtraj::app::AddSimulateCommand(app);
  evtraj::app::AddCalibrateCommand(app);
  evtraj::app::AddEmulateCommand(app);
  evtraj::app::AddInfoCommand(app);
  evtraj::app::AddConvertCommand(app);
  evtraj::app::AddTrackCommand(app);
  evtraj::app::AddSampleCommand(app);
  evtraj::app::AddTrainCommand(app);
  evtraj::app::AddEvaluateCommand(app);
  evtraj::app::AddBaselineCommand(app);
  evtraj::app::AddPredictCommand(app);
  evtraj::app::AddBenchCommand(app);
  evtraj::app::AddExportCommand(app);
  evtraj::app::AddScoreCommand(app);
  evtraj::app::AddCompareCommand(app);
  app.get_formatter()->column_width(40);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const evtraj::Error& e) {
    std::fprintf(stderr, "evtraj: error: %s\n", e.what());
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    // a path we could not create, write or read (not writable, not a directory, disk full):
    // the user's to fix, not a bug
    std::string paths = e.path1().string();
    if (!e.path2().empty()) paths += ", " + e.path2().string();
    std::fprintf(stderr, "evtraj: error: %s: %s\n", paths.c_str(), e.code().message().c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "evtraj: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
