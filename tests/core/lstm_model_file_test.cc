// Model files: a saved model loads back to identical predictions; another format version, a
// wrong shape, a truncated or corrupt weights file give an evtraj::Error naming file and field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "lstm_test_data.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Seq2SeqModel SomeModel(DecoderInput decoder) {
  Seq2SeqModel model;
  model.shape.w_in = 8;
  model.shape.w_out = 6;
  model.shape.hidden_size = 12;
  model.shape.decoder = decoder;
  model.params = InitParams(model.shape, 5);
  model.normalization.input_mean = {150.3, 120.1, 4.51};
  model.normalization.input_std = {40.2, 30.7, 0.86};
  model.normalization.target_mean = {151.0, 121.9, 14.2};
  model.normalization.target_std = {41.0, 31.5, 8.3};
  model.training.epochs = 200;
  model.training.seed = 0xFFFFFFFFFFFFFFF1ull;
  model.training.best_val_loss = 0.0123456789012345;
  model.training.epochs_done = 17;
  return model;
}

fs::path Saved(const Seq2SeqModel& model, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("evtraj_lstm_model_" + name);
  fs::remove_all(dir);
  SaveModel(model, dir);
  return dir;
}

// The message of the evtraj::Error that loading `dir` throws ("" if none).
std::string LoadError(const fs::path& dir) {
  try {
    LoadModel(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void EditJson(const fs::path& dir, const std::function<void(json&)>& edit) {
  json j = json::parse(ReadFile(dir / "model.json"));
  edit(j);
  WriteFileAtomic(dir / "model.json", j.dump(2));
}

TEST(LstmModelFile, RoundTripGivesIdenticalPredictions) {
  const auto windows = testing::Windows(testing::BouncingParabolas(3, 40, 9), 8, 6);
  for (DecoderInput decoder :
       {DecoderInput::kRepeat, DecoderInput::kAutoregressive, DecoderInput::kZeros}) {
    const Seq2SeqModel model = SomeModel(decoder);
    const Seq2SeqModel loaded = LoadModel(Saved(model, "roundtrip"));
    EXPECT_EQ(loaded.shape, model.shape);
    EXPECT_EQ(loaded.params, model.params);
    EXPECT_EQ(loaded.normalization.target_std, model.normalization.target_std);
    EXPECT_EQ(loaded.training.seed, model.training.seed);
    EXPECT_EQ(loaded.training.best_val_loss, model.training.best_val_loss);
    EXPECT_EQ(loaded.training.epochs_done, 17);
    EXPECT_EQ(PredictWindows(loaded, windows), PredictWindows(model, windows));
  }
}

TEST(LstmModelFile, RejectsAnotherFormatVersion) {
  const fs::path dir = Saved(SomeModel(DecoderInput::kRepeat), "version");
  EditJson(dir, [](json& j) { j["format_version"] = 2; });
  const std::string message = LoadError(dir);
  EXPECT_NE(message.find("model.json"), std::string::npos) << message;
  EXPECT_NE(message.find("format_version"), std::string::npos) << message;
}

TEST(LstmModelFile, RejectsAWrongShape) {
  const fs::path dir = Saved(SomeModel(DecoderInput::kRepeat), "shape");
  EditJson(dir, [](json& j) { j["architecture"]["parameters"][1]["shape"] = {48, 11}; });
  std::string message = LoadError(dir);
  EXPECT_NE(message.find("encoder.weight_hh_l0"), std::string::npos) << message;
  EXPECT_NE(message.find("shape"), std::string::npos) << message;

  // a hidden size that does not match the stored tensors or weights.
  const fs::path dir2 = Saved(SomeModel(DecoderInput::kRepeat), "hidden");
  EditJson(dir2, [](json& j) { j["architecture"]["hidden_size"] = 11; });
  message = LoadError(dir2);
  EXPECT_NE(message.find("/architecture/parameters"), std::string::npos) << message;

  const fs::path dir3 = Saved(SomeModel(DecoderInput::kRepeat), "type");
  EditJson(dir3, [](json& j) { j["architecture"]["w_in"] = "twenty"; });
  message = LoadError(dir3);
  EXPECT_NE(message.find("/architecture/w_in"), std::string::npos) << message;
}

TEST(LstmModelFile, RejectsTruncatedOrCorruptWeights) {
  const fs::path dir = Saved(SomeModel(DecoderInput::kRepeat), "truncated");
  std::string bytes = ReadFile(dir / "weights.bin");
  WriteFileAtomic(dir / "weights.bin", bytes.substr(0, bytes.size() - 5));
  std::string message = LoadError(dir);
  EXPECT_NE(message.find("weights.bin"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;

  bytes[100] ^= 0x10;
  WriteFileAtomic(dir / "weights.bin", bytes);
  message = LoadError(dir);
  EXPECT_NE(message.find("hash"), std::string::npos) << message;

  fs::remove(dir / "weights.bin");
  message = LoadError(dir);
  EXPECT_NE(message.find("weights.bin"), std::string::npos) << message;
}

TEST(LstmModelFile, RejectsMalformedJson) {
  const fs::path dir = Saved(SomeModel(DecoderInput::kRepeat), "malformed");
  const std::string text = ReadFile(dir / "model.json");
  WriteFileAtomic(dir / "model.json", text.substr(0, text.size() / 2));
  EXPECT_NE(LoadError(dir).find("invalid JSON"), std::string::npos);

  const fs::path dir2 = Saved(SomeModel(DecoderInput::kRepeat), "missing");
  EditJson(dir2, [](json& j) { j.erase("normalization"); });
  EXPECT_NE(LoadError(dir2).find("normalization"), std::string::npos);

  const fs::path dir3 = Saved(SomeModel(DecoderInput::kRepeat), "decoder");
  EditJson(dir3, [](json& j) { j["architecture"]["decoder_input"] = "teacher"; });
  EXPECT_NE(LoadError(dir3).find("teacher"), std::string::npos);

  EXPECT_NE(LoadError(fs::temp_directory_path() / "evtraj_no_such_model").find("cannot open"),
            std::string::npos);
}

}  // namespace
}  // namespace evtraj
