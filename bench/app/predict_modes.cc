#include "app/predict_modes.h"

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "evtraj/core/learn/async_predictor.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/open_bench.h"

namespace evtraj::app {

using json = nlohmann::json;

void PredictExportedSet(const Seq2SeqModel& model, const std::filesystem::path& dir,
                        const std::string& set, const std::filesystem::path& out) {
  const study::ExportedSet s = study::LoadExportedSet(dir, set);
  EVTRAJ_CHECK(s.windows.w_in == model.shape.w_in && s.windows.w_out == model.shape.w_out,
               "predict: the model takes w_in ", model.shape.w_in, " / w_out ", model.shape.w_out,
               ", set '", set, "' of ", dir.string(), " has ", s.windows.w_in, " / ",
               s.windows.w_out);
  study::WriteSubmission(out, s, PredictWindows(model, s.windows));
  std::fprintf(stderr, "predict: %zu windows of set %s -> %s\n", s.windows.size(), set.c_str(),
               out.string().c_str());
}

void ServePredictions(const Seq2SeqModel& model) {
  AsyncPredictor predictor(model);
  int64_t trajectory = -1;
  std::string line;
  for (size_t n = 1; std::getline(std::cin, line); ++n) {
    json q;
    try {
      q = json::parse(line);
    } catch (const json::exception&) {
      Fail("predict --serve: stdin line ", n, " is not JSON: '", line.substr(0, 200), "'");
    }
    const std::string type = q.value("type", "");
    json reply;
    if (type == "hello") {
      EVTRAJ_CHECK(
          q.value("w_in", 0) == model.shape.w_in && q.value("w_out", 0) == model.shape.w_out,
          "predict --serve: the replay asks w_in ", q.value("w_in", 0), " / w_out ",
          q.value("w_out", 0), ", the model takes ", model.shape.w_in, " / ", model.shape.w_out);
      reply = {{"ok", true}, {"predictor", "evtraj AsyncPredictor"}};
    } else if (type == "sample") {
      const int64_t id = q.at("trajectory").get<int64_t>();
      if (id != trajectory || q.value("first", false)) predictor.Reset();
      trajectory = id;
      const auto points = predictor.Push(q.at("t_us").get<int64_t>(), q.at("x_px").get<double>(),
                                         q.at("y_px").get<double>());
      if (points.empty()) {
        reply = {{"prediction", nullptr}};
      } else {
        json p = json::array();
        for (const PredictedPoint& pt : points) p.push_back({pt.x_px, pt.y_px, pt.toa_ms});
        reply = {{"prediction", p}};
      }
    } else {
      Fail("predict --serve: stdin line ", n, ": type '", type, "', expected hello or sample");
    }
    std::fputs((reply.dump() + "\n").c_str(), stdout);
    std::fflush(stdout);
  }
}

}  // namespace evtraj::app
