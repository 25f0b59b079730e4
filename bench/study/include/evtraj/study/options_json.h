// JSON of the options the study passes to its stages, field for field with the structs of core/
// and emulator/ (same names, units and defaults): the bench config's `tracker` and `emulation`
// sections are read with them, results.json records them, and every stage key holds them whole,
// so a new field listed here is in the key (and configurable) at once.
//
// Reading is strict (ReadOptions): unknown keys and wrong types are errors naming the file, the
// JSON path and what was expected; values then go through the struct's own Validate().
#pragma once

#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "evtraj/core/track/com_tracker.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/tracker.h"
#include "evtraj/core/util/error.h"
#include "evtraj/emulator/emulation.h"

namespace evtraj {
NLOHMANN_JSON_SERIALIZE_ENUM(SamplingStrategy, {{SamplingStrategy::kRaw, "raw"},
                                                {SamplingStrategy::kFixedRate, "fixed"},
                                                {SamplingStrategy::kSpatial, "spatial"}})
NLOHMANN_JSON_SERIALIZE_ENUM(SpatialMode, {{SpatialMode::kCrossing, "crossing"},
                                           {SpatialMode::kFirstPast, "first-past"}})
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(SamplerOptions, strategy, period_us, distance_px,
                                                spatial_mode)
NLOHMANN_JSON_SERIALIZE_ENUM(TrackerKind,
                             {{TrackerKind::kRoi, "roi"}, {TrackerKind::kCenterOfMass, "com"}})
NLOHMANN_JSON_SERIALIZE_ENUM(ComStamp, {{ComStamp::kNewestEvent, "newest"},
                                        {ComStamp::kOldestEvent, "oldest"}})
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(CenterOfMassOptions, queue_events,
                                                events_per_update, roi_size_px, delta_px,
                                                activation_fraction, reset_time_us, stamp)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(TrackerOptions, kind, roi_size_px,
                                                events_per_update, window_events, max_event_age_us,
                                                min_events, lost_timeout_us, com)
}  // namespace evtraj

namespace evtraj::emulator {
NLOHMANN_JSON_SERIALIZE_ENUM(RendererKind, {{RendererKind::kOsmesa, "osmesa"},
                                            {RendererKind::kAnalytic, "analytic"}})
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(FrameTimingOptions, adaptive, frame_rate_hz,
                                                adaptive_lambda, adaptive_max_motion_px,
                                                min_frame_interval_us, max_frame_interval_us)
// The pixel model's seed and threads are set per trajectory / machine by the emulator: neither is
// an option of a study (the seed derives from dataset.seed; results do not depend on threads).
inline void to_json(nlohmann::json& j, const PixelModelOptions& o) {
  j = {{"on_threshold", o.on_threshold},
       {"off_threshold", o.off_threshold},
       {"threshold_sigma", o.threshold_sigma},
       {"min_threshold", o.min_threshold},
       {"linear_below_luminance", o.linear_below_luminance},
       {"cutoff_hz", o.cutoff_hz},
       {"lowpass_luminance_offset", o.lowpass_luminance_offset},
       {"lowpass_full_scale_luminance", o.lowpass_full_scale_luminance},
       {"refractory_period_us", o.refractory_period_us},
       {"leak_rate_hz", o.leak_rate_hz},
       {"shot_noise_rate_hz", o.shot_noise_rate_hz},
       {"shot_noise_bright_factor", o.shot_noise_bright_factor}};
}
inline void from_json(const nlohmann::json& j, PixelModelOptions& o) {
  const PixelModelOptions d;
  o.on_threshold = j.value("on_threshold", d.on_threshold);
  o.off_threshold = j.value("off_threshold", d.off_threshold);
  o.threshold_sigma = j.value("threshold_sigma", d.threshold_sigma);
  o.min_threshold = j.value("min_threshold", d.min_threshold);
  o.linear_below_luminance = j.value("linear_below_luminance", d.linear_below_luminance);
  o.cutoff_hz = j.value("cutoff_hz", d.cutoff_hz);
  o.lowpass_luminance_offset = j.value("lowpass_luminance_offset", d.lowpass_luminance_offset);
  o.lowpass_full_scale_luminance =
      j.value("lowpass_full_scale_luminance", d.lowpass_full_scale_luminance);
  o.refractory_period_us = j.value("refractory_period_us", d.refractory_period_us);
  o.leak_rate_hz = j.value("leak_rate_hz", d.leak_rate_hz);
  o.shot_noise_rate_hz = j.value("shot_noise_rate_hz", d.shot_noise_rate_hz);
  o.shot_noise_bright_factor = j.value("shot_noise_bright_factor", d.shot_noise_bright_factor);
}
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(ClockJitterOptions, sigma_us, correlation_us)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(ThresholdSpreadOptions, log_sigma,
                                                polarity_log_sigma)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(EmulationOptions, renderer, timing, pixel,
                                                clock_jitter, threshold_spread)
}  // namespace evtraj::emulator

namespace evtraj::study {

namespace detail {
// Fails unless `value` has the shape of `schema` (the defaults' JSON): the same keys (a subset),
// and at each key a value of the same kind (number, integer, boolean, string, object).
void CheckShape(const nlohmann::json& value, const nlohmann::json& schema,
                const std::string& source, const std::string& path);
// Fails where a string of `value` did not survive the round trip through T (an enum name that
// nlohmann's enum mapping silently replaced by its first value).
void CheckNames(const nlohmann::json& value, const nlohmann::json& back, const std::string& source,
                const std::string& path);
}  // namespace detail

// Reads T from the JSON object `value` at `path` of file `source`: absent fields keep T's
// defaults; an unknown key, a wrong type or a value T::Validate() refuses is an evtraj::Error
// naming source and path.
template <typename T>
T ReadOptions(const nlohmann::json& value, const std::string& source, const std::string& path) {
  const T defaults;
  const nlohmann::json schema = defaults;
  detail::CheckShape(value, schema, source, path);
  nlohmann::json merged = schema;
  merged.merge_patch(value);
  T out;
  try {
    out = merged.get<T>();
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": ", path, ": ", e.what());
  }
  detail::CheckNames(value, nlohmann::json(out), source, path);
  try {
    out.Validate();
  } catch (const Error& e) {
    Fail(source, ": ", path, ": ", e.what());
  }
  return out;
}

}  // namespace evtraj::study

#include "evtraj/core/learn/adam.h"
#include "evtraj/core/learn/seq2seq.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/learn/windows.h"

namespace evtraj {
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(WindowOptions, w_in, w_out)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(SplitOptions, train_fraction, validation_fraction,
                                                seed)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(DatasetOptions, windows, split, flip_x, width_px)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(AdamOptions, learning_rate, beta1, beta2, epsilon)
NLOHMANN_JSON_SERIALIZE_ENUM(DecoderInput, {{DecoderInput::kRepeat, "repeat"},
                                            {DecoderInput::kAutoregressive, "ar"},
                                            {DecoderInput::kZeros, "zeros"}})
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(Seq2SeqShape, input_size, hidden_size, output_size,
                                                w_in, w_out, decoder)
// What a training's result depends on: not threads (results do not depend on them), checkpoint
// folder, resume or quiet.
inline void to_json(nlohmann::json& j, const TrainOptions& o) {
  j = {{"epochs", o.epochs}, {"batch_windows", o.batch_windows}, {"adam", o.adam},
       {"seed", o.seed},     {"chunk_windows", o.chunk_windows}, {"fine_tune", o.fine_tune}};
}
}  // namespace evtraj
