// `evtraj score --online`: the paper's asynchronous setting for a predictor in any language. The
// set's trajectories are replayed sample by sample to a child process (one JSON line in, one
// JSON line out; docs/open_benchmark.md), its replies at the set's windows scored as a
// submission, and the wall time of every query measured.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <map>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/quantile.h"
#include "evtraj/study/open_bench.h"
#include "evtraj/study/score.h"
#include "open_bench_files.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// A predictor process on two pipes. Killed on destruction unless it exited after Finish().
class Child {
 public:
  explicit Child(const std::string& command) : command_(command) {
    int in[2], out[2];
    EVTRAJ_CHECK(pipe2(in, O_CLOEXEC) == 0 && pipe2(out, O_CLOEXEC) == 0,
                 "online replay: pipe: ", std::strerror(errno));
    pid_ = fork();
    EVTRAJ_CHECK(pid_ >= 0, "online replay: fork: ", std::strerror(errno));
    if (pid_ == 0) {
      dup2(in[0], 0);
      dup2(out[1], 1);
      execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(in[0]);
    close(out[1]);
    to_ = in[1];
    from_ = out[0];
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (to_ >= 0) close(to_);
    if (from_ >= 0) close(from_);
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  void WriteLine(const std::string& line, const std::string& what) {
    std::string data = line + "\n";
    size_t done = 0;
    while (done < data.size()) {
      const ssize_t n = write(to_, data.data() + done, data.size() - done);
      if (n < 0 && errno == EINTR) continue;
      EVTRAJ_CHECK(n > 0, "online replay: the predictor (", command_, ") stopped reading at ", what,
                   Status());
      done += static_cast<size_t>(n);
    }
  }

  // The next line of the predictor's stdout, waiting at most `timeout_s`.
  std::string ReadLine(double timeout_s, const std::string& what) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      const size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const double left =
          std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      EVTRAJ_CHECK(left > 0, "online replay: the predictor (", command_, ") gave no reply to ",
                   what, " within ", timeout_s, " s (--timeout)");
      pollfd p{from_, POLLIN, 0};
      const int r = poll(&p, 1, static_cast<int>(std::ceil(left * 1000)));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) continue;
      char chunk[65536];
      const ssize_t n = read(from_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      EVTRAJ_CHECK(n > 0, "online replay: the predictor (", command_,
                   ") closed its output before replying to ", what, Status());
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

  // Closes its input and waits for it to exit; an error unless it exits 0.
  void Finish(double timeout_s) {
    close(to_);
    to_ = -1;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      EVTRAJ_CHECK(std::chrono::steady_clock::now() < deadline, "online replay: the predictor (",
                   command_, ") did not exit within ", timeout_s, " s of the end of its input");
      usleep(2000);
    }
    pid_ = -1;
    EVTRAJ_CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "online replay: the predictor (",
                 command_, ") ended with ",
                 WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                   : "signal " + std::to_string(WTERMSIG(status)));
  }

 private:
  // ", exit status N" when the process has ended.
  std::string Status() {
    int status = 0;
    if (pid_ <= 0 || waitpid(pid_, &status, WNOHANG) != pid_) return "";
    pid_ = -1;
    if (WIFEXITED(status))
      return " (it exited with status " + std::to_string(WEXITSTATUS(status)) + ")";
    return " (it was killed by signal " + std::to_string(WTERMSIG(status)) + ")";
  }

  std::string command_;
  pid_t pid_ = -1;
  int to_ = -1;
  int from_ = -1;
  std::string buffer_;
};

// SIGPIPE ignored while the replay writes to a predictor that may have died (write then fails
// with EPIPE and the error names the predictor).
class IgnoreSigpipe {
 public:
  IgnoreSigpipe() { old_ = std::signal(SIGPIPE, SIG_IGN); }
  ~IgnoreSigpipe() { std::signal(SIGPIPE, old_); }

 private:
  void (*old_)(int);
};

struct Sample {
  int64_t t_us;
  double u_px, v_px;
};

std::map<int32_t, std::vector<Sample>> ParseSamples(const std::string& text,
                                                    const std::string& source) {
  std::map<int32_t, std::vector<Sample>> out;
  size_t line = 0, start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string row = text.substr(start, end - start);
    start = end + 1;
    if (line++ == 0) {
      EVTRAJ_CHECK(row == "trajectory,sample,t_us,u_px,v_px", source, ":1: header '", row,
                   "', expected trajectory,sample,t_us,u_px,v_px");
      continue;
    }
    long long traj = 0, index = 0, t = 0;
    double u = 0, v = 0;
    char tail = 0;
    EVTRAJ_CHECK(
        std::sscanf(row.c_str(), "%lld,%lld,%lld,%lf,%lf%c", &traj, &index, &t, &u, &v, &tail) == 5,
        source, ":", line, ": expected trajectory,sample,t_us,u_px,v_px, got '", row, "'");
    std::vector<Sample>& s = out[static_cast<int32_t>(traj)];
    EVTRAJ_CHECK(index == static_cast<long long>(s.size()), source, ":", line, ": sample ", index,
                 " of trajectory ", traj, ", expected ", s.size());
    s.push_back({t, u, v});
  }
  return out;
}

// The predictor's reply: {"prediction": null} or {"prediction": [[x, y, toa_ms] x w_out]}.
bool ParseReply(const std::string& line, int w_out, double* out, const std::string& what) {
  json r;
  try {
    r = json::parse(line);
  } catch (const json::exception&) {
    Fail("online replay: reply to ", what, " is not a JSON line: '", line.substr(0, 200), "'");
  }
  EVTRAJ_CHECK(r.is_object() && r.contains("prediction"), "online replay: reply to ", what,
               ": expected an object with \"prediction\", got '", line.substr(0, 200), "'");
  const json& p = r["prediction"];
  if (p.is_null()) return false;
  EVTRAJ_CHECK(p.is_array() && p.size() == static_cast<size_t>(w_out), "online replay: reply to ",
               what, ": \"prediction\" must be null or ", w_out,
               " points [x_px, y_px, toa_ms], got ",
               p.is_array() ? std::to_string(p.size()) + " points" : p.type_name());
  for (int k = 0; k < w_out; ++k) {
    const json& q = p[static_cast<size_t>(k)];
    EVTRAJ_CHECK(q.is_array() && q.size() == 3, "online replay: reply to ", what, ": point ", k + 1,
                 " is not [x_px, y_px, toa_ms]");
    for (int c = 0; c < 3; ++c) {
      EVTRAJ_CHECK(q[static_cast<size_t>(c)].is_number(), "online replay: reply to ", what,
                   ": point ", k + 1, " holds a non-number");
      out[3 * k + c] = q[static_cast<size_t>(c)].get<double>();
      EVTRAJ_CHECK(std::isfinite(out[3 * k + c]), "online replay: reply to ", what, ": point ",
                   k + 1, " is not finite");
    }
  }
  return true;
}

}  // namespace

json ScoreOnline(const fs::path& dir, const std::string& set_name, const std::string& name,
                 const OnlineOptions& options) {
  EVTRAJ_CHECK(!options.command.empty(), "online replay: no predictor command");
  EVTRAJ_CHECK(options.timeout_s > 0, "online replay: timeout ", options.timeout_s,
               " s, expected > 0");
  const json dataset = ReadDatasetJson(dir);
  const json& entry = SetEntry(dataset, set_name, dir);
  EVTRAJ_CHECK(entry.contains("samples_file"), dir.string(), ": set '", set_name,
               "' has no samples to replay (the evaluation sets have: test, recorded)");
  const ExportedSet set = LoadExportedSet(dir, set_name);
  const WindowSet& w = set.windows;
  const std::string samples_file = entry["samples_file"].get<std::string>();
  const auto samples =
      ParseSamples(ReadExportFile(dir, dataset, samples_file), (dir / samples_file).string());

  // window of (trajectory, sample index), the index as exported: consecutive windows of a
  // trajectory end at consecutive samples, except across a tracking loss (no window spans one)
  std::map<std::pair<int32_t, int64_t>, size_t> window_at;
  for (size_t i = 0; i < w.size(); ++i) {
    const int64_t sample = set.sample_index[i];
    const auto it = samples.find(w.trajectory[i]);
    EVTRAJ_CHECK(it != samples.end() && sample >= w.w_in &&
                     sample < static_cast<int64_t>(it->second.size()) &&
                     it->second[static_cast<size_t>(sample)].t_us == w.t_now_us[i],
                 dir.string(), ": window id ", set.ids[i], " does not end at sample ", sample,
                 " of trajectory ", w.trajectory[i], " in ", samples_file);
    window_at[{w.trajectory[i], sample}] = i;
  }

  const size_t per = static_cast<size_t>(w.w_out) * 3;
  std::vector<double> predictions(w.size() * per, NAN);
  std::vector<double> latency_us;
  int64_t total = 0;
  for (const auto& [id, s] : samples) total += static_cast<int64_t>(s.size());
  Progress progress("online replay", total, "queries", options.quiet);

  const IgnoreSigpipe ignore_sigpipe;
  Child child(options.command);
  const json hello = {{"type", "hello"},     {"w_in", w.w_in},  {"w_out", w.w_out},
                      {"units", "px,px,ms"}, {"set", set_name}, {"trajectories", samples.size()}};
  child.WriteLine(hello.dump(), "the hello line");
  child.ReadLine(options.timeout_s, "the hello line");
  std::vector<double> reply(per);
  for (const auto& [trajectory, s] : samples) {
    for (size_t i = 0; i < s.size(); ++i) {
      const json q = {{"type", "sample"}, {"trajectory", trajectory}, {"first", i == 0},
                      {"sample", i},      {"t_us", s[i].t_us},        {"x_px", s[i].u_px},
                      {"y_px", s[i].v_px}};
      const std::string what =
          "sample " + std::to_string(i) + " of trajectory " + std::to_string(trajectory);
      const auto start = std::chrono::steady_clock::now();
      child.WriteLine(q.dump(), what);
      const std::string line = child.ReadLine(options.timeout_s, what);
      latency_us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count());
      const auto it = window_at.find({trajectory, static_cast<int64_t>(i)});
      if (it == window_at.end()) continue;
      EVTRAJ_CHECK(ParseReply(line, w.w_out, reply.data(), what),
                   "online replay: no prediction for ", what, " (window id ", set.ids[it->second],
                   "), although ", w.w_in + 1, " samples (w_in + 1) have arrived");
      std::copy(reply.begin(), reply.end(),
                predictions.begin() + static_cast<int64_t>(it->second * per));
    }
    progress.Advance(static_cast<int64_t>(s.size()));
  }
  progress.Finish();
  child.Finish(options.timeout_s);

  json score = ScoreJson(ScoringConfig(dataset), w, predictions);
  json out = ScoreAgainstReferences(dir, dataset, set_name, name, std::move(score));
  std::vector<double> sorted = latency_us;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0;
  for (double v : sorted) sum += v;
  out["mode"] = "online";
  out["queries"] = sorted.size();
  out["latency_us"] = {{"count", sorted.size()},
                       {"mean", sorted.empty() ? 0 : sum / static_cast<double>(sorted.size())},
                       {"median", sorted.empty() ? 0 : QuantileSorted(sorted, 0.5)},
                       {"p90", sorted.empty() ? 0 : QuantileSorted(sorted, 0.9)},
                       {"p99", sorted.empty() ? 0 : QuantileSorted(sorted, 0.99)},
                       {"max", sorted.empty() ? 0 : sorted.back()},
                       {"includes", "the pipe round trip and JSON encoding, both ways"}};
  return out;
}

}  // namespace evtraj::study
