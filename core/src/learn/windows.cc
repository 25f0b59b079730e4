#include "evtraj/core/learn/windows.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj {

void WindowOptions::Validate() const {
  EVTRAJ_CHECK(w_in >= 1, "WindowOptions.w_in = ", w_in, ": expected >= 1");
  EVTRAJ_CHECK(w_out >= 1, "WindowOptions.w_out = ", w_out, ": expected >= 1");
}

WindowSet MakeWindows(const std::vector<Track>& tracks, const WindowOptions& options,
                      std::span<const int32_t> ids) {
  options.Validate();
  EVTRAJ_CHECK(ids.empty() || ids.size() == tracks.size(), "MakeWindows: ", ids.size(), " ids for ",
               tracks.size(), " tracks; expected one per track");
  WindowSet set;
  set.w_in = options.w_in;
  set.w_out = options.w_out;
  const size_t w_in = static_cast<size_t>(options.w_in);
  const size_t w_out = static_cast<size_t>(options.w_out);
  size_t total = 0;
  for (const Track& track : tracks) {
    if (track.size() >= w_in + w_out + 1) total += track.size() - w_in - w_out;
  }
  set.inputs.reserve(total * w_in * 3);
  set.targets.reserve(total * w_out * 3);
  set.trajectory.reserve(total);
  set.t_now_us.reserve(total);
  for (size_t k = 0; k < tracks.size(); ++k) {
    const Track& track = tracks[k];
    const int32_t id = ids.empty() ? static_cast<int32_t>(k) : ids[k];
    if (track.size() < w_in + w_out + 1) continue;
    for (size_t i = w_in; i + w_out < track.size(); ++i) {
      for (size_t j = i + 1 - w_in; j <= i; ++j) {
        set.inputs.push_back(track[j].u_px);
        set.inputs.push_back(track[j].v_px);
        set.inputs.push_back(static_cast<double>(track[j].t_us - track[j - 1].t_us) * 1e-3);
      }
      for (size_t j = i + 1; j <= i + w_out; ++j) {
        set.targets.push_back(track[j].u_px);
        set.targets.push_back(track[j].v_px);
        set.targets.push_back(static_cast<double>(track[j].t_us - track[i].t_us) * 1e-3);
      }
      set.trajectory.push_back(id);
      set.t_now_us.push_back(track[i].t_us);
    }
  }
  return set;
}

namespace {

// Mean and population std per channel of a [points][3] array.
void ChannelStats(const std::vector<double>& values, std::array<double, 3>* mean,
                  std::array<double, 3>* std_dev) {
  const size_t points = values.size() / 3;
  if (points == 0) return;
  for (int c = 0; c < 3; ++c) {
    double sum = 0;
    for (size_t p = 0; p < points; ++p) sum += values[3 * p + c];
    const double m = sum / static_cast<double>(points);
    double sq = 0;
    for (size_t p = 0; p < points; ++p) sq += (values[3 * p + c] - m) * (values[3 * p + c] - m);
    const double s = std::sqrt(sq / static_cast<double>(points));
    (*mean)[c] = m;
    (*std_dev)[c] = s > 0 ? s : 1.0;
  }
}

void Affine(std::span<double> values, const std::array<double, 3>& mean,
            const std::array<double, 3>& std_dev, bool forward) {
  EVTRAJ_CHECK(values.size() % 3 == 0, "normalisation: array of ", values.size(),
               " values; expected a multiple of 3 (x, y, time)");
  for (size_t i = 0; i < values.size(); ++i) {
    const int c = static_cast<int>(i % 3);
    values[i] = forward ? (values[i] - mean[c]) / std_dev[c] : values[i] * std_dev[c] + mean[c];
  }
}

}  // namespace

WindowSet ConcatWindows(const WindowSet& a, const WindowSet& b) {
  EVTRAJ_CHECK(a.w_in == b.w_in && a.w_out == b.w_out, "ConcatWindows: window lengths differ (",
               a.w_in, "/", a.w_out, " vs ", b.w_in, "/", b.w_out, ")");
  EVTRAJ_CHECK(!a.normalized && !b.normalized, "ConcatWindows: sets must be in original units");
  WindowSet out = a;
  int32_t offset = 0;
  for (int32_t id : a.trajectory) offset = std::max(offset, id + 1);
  out.inputs.insert(out.inputs.end(), b.inputs.begin(), b.inputs.end());
  out.targets.insert(out.targets.end(), b.targets.begin(), b.targets.end());
  for (int32_t id : b.trajectory) out.trajectory.push_back(id + offset);
  out.t_now_us.insert(out.t_now_us.end(), b.t_now_us.begin(), b.t_now_us.end());
  if (out.size() > 0) out.normalization = ComputeNormalization(out);
  return out;
}

Normalization ComputeNormalization(const WindowSet& train) {
  EVTRAJ_CHECK(!train.normalized, "ComputeNormalization: the set is already normalised");
  EVTRAJ_CHECK(train.size() > 0, "ComputeNormalization: the training set has no windows");
  Normalization n;
  ChannelStats(train.inputs, &n.input_mean, &n.input_std);
  ChannelStats(train.targets, &n.target_mean, &n.target_std);
  return n;
}

void Normalize(WindowSet& set, const Normalization& normalization) {
  EVTRAJ_CHECK(!set.normalized, "Normalize: the set is already normalised");
  for (int c = 0; c < 3; ++c) {
    EVTRAJ_CHECK(normalization.input_std[c] > 0 && normalization.target_std[c] > 0,
                 "Normalize: channel ", c, " has a non-positive std; expected > 0");
  }
  Affine(set.inputs, normalization.input_mean, normalization.input_std, true);
  Affine(set.targets, normalization.target_mean, normalization.target_std, true);
  set.normalization = normalization;
  set.normalized = true;
}

void Denormalize(WindowSet& set) {
  EVTRAJ_CHECK(set.normalized, "Denormalize: the set is not normalised");
  Affine(set.inputs, set.normalization.input_mean, set.normalization.input_std, false);
  Affine(set.targets, set.normalization.target_mean, set.normalization.target_std, false);
  set.normalized = false;
}

void NormalizePredictions(std::span<double> predictions, const Normalization& normalization) {
  Affine(predictions, normalization.target_mean, normalization.target_std, true);
}

void DenormalizePredictions(std::span<double> predictions, const Normalization& normalization) {
  Affine(predictions, normalization.target_mean, normalization.target_std, false);
}

nlohmann::json NormalizationToJson(const Normalization& n) {
  return {{"input_mean", n.input_mean},
          {"input_std", n.input_std},
          {"target_mean", n.target_mean},
          {"target_std", n.target_std}};
}

Normalization NormalizationFromJson(const nlohmann::json& json, const std::string& source) {
  EVTRAJ_CHECK(json.is_object(), source, ": normalisation: expected a JSON object");
  Normalization n;
  auto read = [&](const char* key, std::array<double, 3>* out, bool positive) {
    EVTRAJ_CHECK(json.contains(key), source, ": normalisation: missing field '", key, "'");
    const auto& a = json.at(key);
    EVTRAJ_CHECK(a.is_array() && a.size() == 3, source, ": normalisation.", key,
                 ": expected an array of 3 numbers");
    for (size_t i = 0; i < 3; ++i) {
      EVTRAJ_CHECK(a[i].is_number() && std::isfinite(a[i].get<double>()), source,
                   ": normalisation.", key, "[", i, "]: expected a finite number");
      (*out)[i] = a[i].get<double>();
      EVTRAJ_CHECK(!positive || (*out)[i] > 0, source, ": normalisation.", key, "[", i,
                   "] = ", (*out)[i], ": expected > 0");
    }
  };
  read("input_mean", &n.input_mean, false);
  read("input_std", &n.input_std, true);
  read("target_mean", &n.target_mean, false);
  read("target_std", &n.target_std, true);
  return n;
}

Track FlipX(const Track& track, int width_px) {
  EVTRAJ_CHECK(width_px > 0, "FlipX: width_px = ", width_px, ": expected > 0");
  Track out = track;
  for (TrackPoint& p : out) p.u_px = (width_px - 1) - p.u_px;
  return out;
}

void SplitOptions::Validate() const {
  EVTRAJ_CHECK(train_fraction >= 0 && validation_fraction >= 0 &&
                   train_fraction + validation_fraction <= 1 + 1e-12,
               "SplitOptions: train_fraction = ", train_fraction,
               ", validation_fraction = ", validation_fraction,
               ": expected non-negative fractions summing to at most 1");
}

Split SplitThrows(size_t count, const SplitOptions& options) {
  options.Validate();
  std::vector<int32_t> order(count);
  std::iota(order.begin(), order.end(), 0);
  // Fisher-Yates with the project's RNG: the same seed gives the same split everywhere
  Rng rng(DeriveSeed(options.seed, 0, /*stream=*/0x5317));
  for (size_t i = count; i > 1; --i) std::swap(order[i - 1], order[rng.Below(i)]);
  const auto n = static_cast<double>(count);
  const size_t train =
      std::min(count, static_cast<size_t>(std::llround(n * options.train_fraction)));
  const size_t validation =
      std::min(count - train, static_cast<size_t>(std::llround(n * options.validation_fraction)));
  Split split;
  split.train.assign(order.begin(), order.begin() + train);
  split.validation.assign(order.begin() + train, order.begin() + train + validation);
  split.test.assign(order.begin() + train + validation, order.end());
  for (auto* part : {&split.train, &split.validation, &split.test}) {
    std::sort(part->begin(), part->end());
  }
  return split;
}

void DatasetOptions::Validate() const {
  windows.Validate();
  split.Validate();
  EVTRAJ_CHECK(width_px > 0, "DatasetOptions.width_px = ", width_px, ": expected > 0");
}

void KFoldOptions::Validate() const {
  EVTRAJ_CHECK(folds >= 2, "KFoldOptions.folds = ", folds, ": expected >= 2");
  EVTRAJ_CHECK(validation_fraction >= 0 && validation_fraction < 1,
               "KFoldOptions.validation_fraction = ", validation_fraction,
               ": expected a fraction in [0, 1)");
}

std::vector<Split> KFoldThrows(size_t count, const KFoldOptions& options) {
  options.Validate();
  const auto k = static_cast<size_t>(options.folds);
  EVTRAJ_CHECK(count >= k, "KFoldThrows: ", count, " throws for ", k,
               " folds; expected at least one throw per fold");
  std::vector<int32_t> order(count);
  std::iota(order.begin(), order.end(), 0);
  Rng rng(DeriveSeed(options.seed, 0, /*stream=*/0x6F1D));
  for (size_t i = count; i > 1; --i) std::swap(order[i - 1], order[rng.Below(i)]);
  // dealt round-robin: fold sizes differ by at most one
  std::vector<int32_t> fold_of(count);
  for (size_t p = 0; p < count; ++p) fold_of[static_cast<size_t>(order[p])] = int32_t(p % k);
  return FoldsOf(fold_of, options);
}

std::vector<Split> FoldsOf(std::span<const int32_t> fold_of, const KFoldOptions& options) {
  options.Validate();
  const auto k = static_cast<size_t>(options.folds);
  const size_t count = fold_of.size();
  std::vector<size_t> sizes(k, 0);
  for (size_t i = 0; i < count; ++i) {
    EVTRAJ_CHECK(fold_of[i] >= 0 && static_cast<size_t>(fold_of[i]) < k, "FoldsOf: throw ", i,
                 " is in fold ", fold_of[i], "; expected 0..", k - 1);
    ++sizes[static_cast<size_t>(fold_of[i])];
  }
  for (size_t f = 0; f < k; ++f)
    EVTRAJ_CHECK(sizes[f] > 0, "FoldsOf: fold ", f, " has no throw; expected at least one");
  const size_t validation_wanted =
      static_cast<size_t>(std::llround(static_cast<double>(count) * options.validation_fraction));
  std::vector<Split> splits(k);
  for (size_t f = 0; f < k; ++f) {
    Split& split = splits[f];
    std::vector<int32_t> rest;
    for (size_t i = 0; i < count; ++i) {
      (static_cast<size_t>(fold_of[i]) == f ? split.test : rest).push_back(static_cast<int32_t>(i));
    }
    Rng fold_rng(DeriveSeed(options.seed, 1 + f, /*stream=*/0x6F1D));
    for (size_t i = rest.size(); i > 1; --i) std::swap(rest[i - 1], rest[fold_rng.Below(i)]);
    const size_t validation = std::min(validation_wanted, rest.size());
    split.validation.assign(rest.begin(), rest.begin() + validation);
    split.train.assign(rest.begin() + validation, rest.end());
    for (auto* part : {&split.train, &split.validation, &split.test}) {
      std::sort(part->begin(), part->end());
    }
  }
  return splits;
}

namespace {

std::vector<std::vector<Track>> OneStretchEach(const std::vector<Track>& throws) {
  std::vector<std::vector<Track>> out;
  out.reserve(throws.size());
  for (const Track& t : throws) out.push_back({t});
  return out;
}

}  // namespace

Dataset BuildDataset(const std::vector<Track>& throws, const DatasetOptions& options) {
  return BuildDataset(OneStretchEach(throws), options);
}

Dataset BuildDataset(const std::vector<Track>& throws, const Split& split,
                     const DatasetOptions& options) {
  return BuildDataset(OneStretchEach(throws), split, options);
}

Dataset BuildDataset(const std::vector<std::vector<Track>>& throws, const DatasetOptions& options) {
  options.Validate();
  return BuildDataset(throws, SplitThrows(throws.size(), options.split), options);
}

Dataset BuildDataset(const std::vector<std::vector<Track>>& throws, const Split& split,
                     const DatasetOptions& options) {
  options.Validate();
  std::vector<char> seen(throws.size(), 0);
  for (const auto* part : {&split.train, &split.validation, &split.test}) {
    for (int32_t i : *part) {
      EVTRAJ_CHECK(i >= 0 && static_cast<size_t>(i) < throws.size(), "BuildDataset: throw ", i,
                   " in the split; expected an index below ", throws.size());
      EVTRAJ_CHECK(!seen[static_cast<size_t>(i)], "BuildDataset: throw ", i,
                   " listed twice in the split");
      seen[static_cast<size_t>(i)] = 1;
    }
  }
  Dataset dataset;
  dataset.split = split;
  auto windows_of = [&](const std::vector<int32_t>& indices) {
    std::vector<Track> tracks;
    std::vector<int32_t> ids;
    for (int32_t i : indices) {
      const std::vector<Track>& stretches = throws[static_cast<size_t>(i)];
      for (const Track& s : stretches) {
        tracks.push_back(s);
        ids.push_back(2 * i);
      }
      if (!options.flip_x) continue;
      for (const Track& s : stretches) {
        tracks.push_back(FlipX(s, options.width_px));
        ids.push_back(2 * i + 1);
      }
    }
    return MakeWindows(tracks, options.windows, ids);
  };
  dataset.train = windows_of(dataset.split.train);
  dataset.validation = windows_of(dataset.split.validation);
  dataset.test = windows_of(dataset.split.test);
  const Normalization n = ComputeNormalization(dataset.train);
  dataset.train.normalization = n;
  dataset.validation.normalization = n;
  dataset.test.normalization = n;
  return dataset;
}

}  // namespace evtraj
