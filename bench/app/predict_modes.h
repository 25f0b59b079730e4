// The open-benchmark modes of `evtraj predict` (cmd_predict.cc): predictions for an exported set in
// the submission layout, and the asynchronous predictor served over stdin/stdout for
// `evtraj score --online`.
#pragma once

#include <filesystem>
#include <string>

#include "evtraj/core/learn/seq2seq_model.h"

namespace evtraj::app {

// PredictWindows on set `set` of the export in `dir` (the predictions the study scores), written
// to `out` (.npz or .csv submission).
void PredictExportedSet(const Seq2SeqModel& model, const std::filesystem::path& dir,
                        const std::string& set, const std::filesystem::path& out);

// The AsyncPredictor behind the online protocol (docs/open_benchmark.md): reads JSON lines on
// stdin until its end, answers each with one line on stdout. A hello whose w_in or w_out differs
// from the model's is an error.
void ServePredictions(const Seq2SeqModel& model);

}  // namespace evtraj::app
