#include "evtraj/core/learn/model_file.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/json_fields.h"

namespace evtraj {

namespace {

static_assert(std::endian::native == std::endian::little,
              "weights are stored little-endian; add byte swapping for this machine");

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kModelFormat = "evtraj-seq2seq-lstm";
constexpr const char* kCheckpointFormat = "evtraj-seq2seq-checkpoint";

// Model files are read with the strict JSON reader (util/json_fields.h): `path` is the JSON path
// of object `j` ("" = the root), errors name the file and the member's path.
const json& Field(const json& j, const std::string& key, const std::string& path,
                  const fs::path& file) {
  const std::string source = file.string();
  return JsonFields(j, path, source).Require(key, "a value");
}

template <typename V>
V Get(const json& j, const std::string& key, const std::string& path, const fs::path& file) {
  const std::string source = file.string();
  JsonFields f(j, path, source);
  if constexpr (std::is_same_v<V, double>) {
    // JSON has no infinity: null stands for it (a loss before training).
    if (f.Require(key, "a number or null").is_null())
      return std::numeric_limits<double>::infinity();
    return f.Number(key, AnyFinite(), key);
  } else if constexpr (std::is_same_v<V, std::string>) {
    return f.String(key, key);
  } else if constexpr (std::is_unsigned_v<V>) {
    return static_cast<V>(f.Unsigned(key, key));
  } else {
    return static_cast<V>(
        f.Integer(key, std::numeric_limits<V>::min(), std::numeric_limits<V>::max(), key));
  }
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json ShapeToJson(const Seq2SeqShape& shape) {
  json params = json::array();
  for (const auto& t : ParamLayout(shape)) {
    params.push_back(
        {{"name", t.name}, {"shape", t.cols == 1 ? json{t.rows} : json{t.rows, t.cols}}});
  }
  return {{"type", "seq2seq_lstm"},
          {"input_size", shape.input_size},
          {"hidden_size", shape.hidden_size},
          {"output_size", shape.output_size},
          {"w_in", shape.w_in},
          {"w_out", shape.w_out},
          {"decoder_input", DecoderInputName(shape.decoder)},
          {"gate_order", "i,f,g,o"},
          {"parameters", params}};
}

Seq2SeqShape ShapeFromJson(const json& j, const fs::path& file) {
  const std::string p = "/architecture";
  EVTRAJ_CHECK(Get<std::string>(j, "type", p, file) == "seq2seq_lstm", file.string(), ": ", p,
               "/type must be \"seq2seq_lstm\"");
  Seq2SeqShape shape;
  shape.input_size = Get<int>(j, "input_size", p, file);
  shape.hidden_size = Get<int>(j, "hidden_size", p, file);
  shape.output_size = Get<int>(j, "output_size", p, file);
  shape.w_in = Get<int>(j, "w_in", p, file);
  shape.w_out = Get<int>(j, "w_out", p, file);
  try {
    shape.decoder = ParseDecoderInput(Get<std::string>(j, "decoder_input", p, file));
    shape.Validate();
  } catch (const Error& e) {
    Fail(file.string(), ": ", p, ": ", e.what());
  }
  // the stored tensor list must be exactly the layout this architecture implies.
  const json& list = Field(j, "parameters", p, file);
  const auto layout = ParamLayout(shape);
  EVTRAJ_CHECK(list.is_array() && list.size() == layout.size(), file.string(), ": ", p,
               "/parameters must list ", layout.size(), " tensors");
  for (size_t k = 0; k < layout.size(); ++k) {
    const std::string path = p + "/parameters/" + std::to_string(k);
    const auto& t = layout[k];
    const json expected_shape = t.cols == 1 ? json{t.rows} : json{t.rows, t.cols};
    EVTRAJ_CHECK(Get<std::string>(list[k], "name", path, file) == t.name, file.string(), ": ", path,
                 "/name is ", list[k]["name"].dump(), ", expected \"", t.name, "\"");
    EVTRAJ_CHECK(Field(list[k], "shape", path, file) == expected_shape, file.string(), ": ", path,
                 "/shape of ", t.name, " is ", list[k]["shape"].dump(), ", expected ",
                 expected_shape.dump(), " for this architecture");
  }
  return shape;
}

json TrainingToJson(const TrainingRecord& r) {
  return {{"epochs", r.epochs},
          {"batch_windows", r.batch_windows},
          {"learning_rate", r.learning_rate},
          {"beta1", r.beta1},
          {"beta2", r.beta2},
          {"epsilon", r.epsilon},
          {"seed", r.seed},
          {"chunk_windows", r.chunk_windows},
          {"threads", r.threads},
          {"epochs_done", r.epochs_done},
          {"best_epoch", r.best_epoch},
          {"best_val_loss", NumberOrNull(r.best_val_loss)},
          {"final_train_loss", NumberOrNull(r.final_train_loss)},
          {"train_windows", r.train_windows},
          {"validation_windows", r.validation_windows}};
}

TrainingRecord TrainingFromJson(const json& j, const fs::path& file) {
  const std::string p = "/training";
  TrainingRecord r;
  r.epochs = Get<int>(j, "epochs", p, file);
  r.batch_windows = Get<int>(j, "batch_windows", p, file);
  r.learning_rate = Get<double>(j, "learning_rate", p, file);
  r.beta1 = Get<double>(j, "beta1", p, file);
  r.beta2 = Get<double>(j, "beta2", p, file);
  r.epsilon = Get<double>(j, "epsilon", p, file);
  r.seed = Get<uint64_t>(j, "seed", p, file);
  r.chunk_windows = Get<int>(j, "chunk_windows", p, file);
  r.threads = Get<int>(j, "threads", p, file);
  r.epochs_done = Get<int>(j, "epochs_done", p, file);
  r.best_epoch = Get<int>(j, "best_epoch", p, file);
  r.best_val_loss = Get<double>(j, "best_val_loss", p, file);
  r.final_train_loss = Get<double>(j, "final_train_loss", p, file);
  r.train_windows = Get<size_t>(j, "train_windows", p, file);
  r.validation_windows = Get<size_t>(j, "validation_windows", p, file);
  return r;
}

// Concatenated arrays as little-endian float64.
std::string PackBlob(std::initializer_list<const std::vector<double>*> arrays) {
  std::string bytes;
  for (const auto* a : arrays) {
    const size_t offset = bytes.size();
    bytes.resize(offset + a->size() * sizeof(double));
    if (!a->empty()) std::memcpy(bytes.data() + offset, a->data(), a->size() * sizeof(double));
  }
  return bytes;
}

json BlobDescriptor(const std::string& file, size_t count, const std::string& bytes) {
  return {{"file", file},
          {"dtype", "float64"},
          {"byte_order", "little"},
          {"count", count},
          {"fnv1a64", ContentHash(bytes)}};
}

// Reads the blob described by `desc` (beside `json_file`), checking count, size and hash.
std::vector<double> ReadBlob(const json& desc, const std::string& path, size_t expected_count,
                             const fs::path& json_file) {
  const auto name = Get<std::string>(desc, "file", path, json_file);
  EVTRAJ_CHECK(name.find('/') == std::string::npos && !name.empty() && name != "..",
               json_file.string(), ": ", path, "/file must be a file name beside it, got \"", name,
               "\"");
  EVTRAJ_CHECK(Get<std::string>(desc, "dtype", path, json_file) == "float64", json_file.string(),
               ": ", path, "/dtype must be \"float64\"");
  EVTRAJ_CHECK(Get<std::string>(desc, "byte_order", path, json_file) == "little",
               json_file.string(), ": ", path, "/byte_order must be \"little\"");
  const auto count = Get<size_t>(desc, "count", path, json_file);
  EVTRAJ_CHECK(count == expected_count, json_file.string(), ": ", path, "/count is ", count,
               ", expected ", expected_count, " for this architecture");
  const fs::path blob_file = json_file.parent_path() / name;
  const std::string bytes = ReadFile(blob_file);
  EVTRAJ_CHECK(bytes.size() == count * sizeof(double), blob_file.string(), ": ",
               bytes.size() < count * sizeof(double) ? "truncated" : "too long", ": ", bytes.size(),
               " bytes, expected ", count * sizeof(double), " (", count, " float64 values)");
  const auto hash = Get<std::string>(desc, "fnv1a64", path, json_file);
  EVTRAJ_CHECK(ContentHash(bytes) == hash, blob_file.string(), ": content hash ",
               ContentHash(bytes), " does not match ", path, "/fnv1a64 = ", hash, " in ",
               json_file.string(), " (corrupt or from another model)");
  std::vector<double> values(count);
  if (count > 0) std::memcpy(values.data(), bytes.data(), bytes.size());
  for (size_t k = 0; k < count; ++k) {
    EVTRAJ_CHECK(std::isfinite(values[k]), blob_file.string(), ": value ", k, " at byte offset ",
                 k * sizeof(double), " is not finite");
  }
  return values;
}

json ParseJsonFile(const fs::path& file) {
  const std::string text = ReadFile(file);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    Fail(file.string(), ": invalid JSON at byte ", e.byte, ": ", e.what());
  }
}

void CheckFormat(const json& j, const char* format, const fs::path& file) {
  const auto f = Get<std::string>(j, "format", "", file);
  EVTRAJ_CHECK(f == format, file.string(), ": field .format is \"", f, "\", expected \"", format,
               "\"");
  const int version = Get<int>(j, "format_version", "", file);
  EVTRAJ_CHECK(version == kModelFormatVersion, file.string(), ": field .format_version is ",
               version, ", this build reads version ", kModelFormatVersion);
}

json ModelHeader(const Seq2SeqModel& model, const char* format) {
  return {{"format", format},
          {"format_version", kModelFormatVersion},
          {"architecture", ShapeToJson(model.shape)},
          {"normalization", NormalizationToJson(model.normalization)},
          {"training", TrainingToJson(model.training)}};
}

Seq2SeqModel ModelFromHeader(const json& j, const fs::path& file) {
  Seq2SeqModel model;
  model.shape = ShapeFromJson(Field(j, "architecture", "", file), file);
  try {
    model.normalization = NormalizationFromJson(Field(j, "normalization", "", file), file.string());
  } catch (const Error& e) {
    Fail(file.string(), ": field .normalization: ", e.what());
  }
  model.training = TrainingFromJson(Field(j, "training", "", file), file);
  return model;
}

fs::path ModelJsonPath(const fs::path& path) {
  return fs::is_directory(path) ? path / "model.json" : path;
}

}  // namespace

void SaveModel(const Seq2SeqModel& model, const fs::path& dir) {
  model.shape.Validate();
  EVTRAJ_CHECK(model.params.size() == model.shape.parameter_count(),
               "SaveModel: ", model.params.size(), " parameters, expected ",
               model.shape.parameter_count());
  fs::create_directories(dir);
  const std::string bytes = PackBlob({&model.params});
  WriteFileAtomic(dir / "weights.bin", bytes);
  json j = ModelHeader(model, kModelFormat);
  j["weights"] = BlobDescriptor("weights.bin", model.params.size(), bytes);
  WriteFileAtomic(dir / "model.json", j.dump(2) + "\n");
}

Seq2SeqModel LoadModel(const fs::path& path) {
  const fs::path file = ModelJsonPath(path);
  const json j = ParseJsonFile(file);
  CheckFormat(j, kModelFormat, file);
  Seq2SeqModel model = ModelFromHeader(j, file);
  model.params =
      ReadBlob(Field(j, "weights", "", file), "/weights", model.shape.parameter_count(), file);
  return model;
}

bool CheckpointExists(const fs::path& dir) { return fs::exists(dir / "checkpoint.json"); }

void SaveCheckpoint(const TrainingCheckpoint& c, const fs::path& dir) {
  const size_t n = c.model.shape.parameter_count();
  EVTRAJ_CHECK(c.model.params.size() == n && c.best_params.size() == n && c.adam_m.size() == n &&
                   c.adam_v.size() == n,
               "SaveCheckpoint: state arrays must each hold ", n, " values");
  fs::create_directories(dir);
  const std::string bytes = PackBlob({&c.model.params, &c.best_params, &c.adam_m, &c.adam_v});
  WriteFileAtomic(dir / "checkpoint.bin", bytes);
  json j = ModelHeader(c.model, kCheckpointFormat);
  j["state"] = BlobDescriptor("checkpoint.bin", 4 * n, bytes);
  j["state"]["arrays"] = {"params", "best_params", "adam_m", "adam_v"};
  j["adam_step"] = c.adam_step;
  j["train_loss"] = json::array();
  j["val_loss"] = json::array();
  for (double v : c.train_loss) j["train_loss"].push_back(NumberOrNull(v));
  for (double v : c.val_loss) j["val_loss"].push_back(NumberOrNull(v));
  WriteFileAtomic(dir / "checkpoint.json", j.dump(2) + "\n");
}

TrainingCheckpoint LoadCheckpoint(const fs::path& dir) {
  const fs::path file = dir / "checkpoint.json";
  const json j = ParseJsonFile(file);
  CheckFormat(j, kCheckpointFormat, file);
  TrainingCheckpoint c;
  c.model = ModelFromHeader(j, file);
  const size_t n = c.model.shape.parameter_count();
  const auto state = ReadBlob(Field(j, "state", "", file), "/state", 4 * n, file);
  c.model.params.assign(state.begin(), state.begin() + n);
  c.best_params.assign(state.begin() + n, state.begin() + 2 * n);
  c.adam_m.assign(state.begin() + 2 * n, state.begin() + 3 * n);
  c.adam_v.assign(state.begin() + 3 * n, state.end());
  c.adam_step = Get<int64_t>(j, "adam_step", "", file);
  const json& tl = Field(j, "train_loss", "", file);
  const json& vl = Field(j, "val_loss", "", file);
  const size_t epochs = static_cast<size_t>(c.model.training.epochs_done);
  EVTRAJ_CHECK(tl.is_array() && vl.is_array() && tl.size() == epochs && vl.size() == epochs,
               file.string(), ": .train_loss and .val_loss must list ", epochs, " epochs");
  const auto loss = [&](const json& e, const char* name, size_t k) {
    if (e.is_null()) return std::numeric_limits<double>::infinity();
    EVTRAJ_CHECK(e.is_number(), file.string(), ": .", name, "[", k, "] must be a number, got ",
                 e.dump());
    return e.get<double>();
  };
  for (size_t k = 0; k < epochs; ++k) {
    c.train_loss.push_back(loss(tl[k], "train_loss", k));
    c.val_loss.push_back(loss(vl[k], "val_loss", k));
  }
  return c;
}

}  // namespace evtraj
