// Registration of the subcommands of the evtraj program, one file per stage (cmd_<stage>.cc).
#pragma once

#include <CLI/CLI.hpp>

namespace evtraj::app {

// Each adds its subcommand to `app`; the callback runs the stage and throws evtraj::Error on
// bad input (reported by main with exit code 1).

// `evtraj simulate` (cmd_simulate.cc): Bullet throws to a directory of ground-truth CSVs.
void AddSimulateCommand(CLI::App& app);

// `evtraj calibrate` (cmd_calibrate.cc): fit recorded throws, write a calibrated scene.
void AddCalibrateCommand(CLI::App& app);

// `evtraj info FILE [--json]` (cmd_info.cc): counts and ranges of an event file.
void AddInfoCommand(CLI::App& app);

// `evtraj convert IN OUT [--format F]` (cmd_convert.cc): event files between formats.
void AddConvertCommand(CLI::App& app);

// `evtraj track` (cmd_track.cc): the ROI tracker over event files to trajectory CSVs.
void AddTrackCommand(CLI::App& app);

// `evtraj sample` (cmd_sample.cc): raw/fixed-rate/spatial sub-sampling and the rate table.
void AddSampleCommand(CLI::App& app);

// `evtraj emulate` (cmd_emulate.cc): renderer + pixel model over a SIMDIR, a video or frames.
void AddEmulateCommand(CLI::App& app);

// `evtraj bench --config F` (cmd_bench.cc): a whole study, cached by stage, with the RMSE
// regression check against a baseline.
void AddBenchCommand(CLI::App& app);

// `evtraj train` (cmd_train.cc): the seq2seq LSTM on sampled trajectories to a model folder.
void AddTrainCommand(CLI::App& app);

// `evtraj compare` (cmd_compare.cc): the study's paired comparison of two results rows.
void AddCompareCommand(CLI::App& app);

// `evtraj evaluate` (cmd_evaluate.cc): spatial/temporal RMSE of a model, as JSON.
void AddEvaluateCommand(CLI::App& app);

// `evtraj baseline` (cmd_baseline.cc): constant velocity / ballistic + bounce, as JSON.
void AddBaselineCommand(CLI::App& app);

// `evtraj predict` (cmd_predict.cc): asynchronous predictions along one trajectory, as CSV.
void AddPredictCommand(CLI::App& app);

}  // namespace evtraj::app

namespace evtraj::app {

// `evtraj export` (cmd_export.cc): a study run's windows for predictors outside evtraj.
void AddExportCommand(CLI::App& app);

// `evtraj score` (cmd_score.cc): a submission or an online predictor, with the study's scorer.
void AddScoreCommand(CLI::App& app);

}  // namespace evtraj::app
