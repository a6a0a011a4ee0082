// bench_scaling: the whole carve (prepare + carve + outputs) over a ladder of cell counts, at 1
// and at 2 threads, one table row per size (like the paper's table 1). Plain main(), not a
// Google Benchmark: one run at 1M cells takes minutes.
//
//   bench_scaling [MODEL] [--quick] [--cells 5000,16000,...] [--repeat K] [--threads 1,2]
//                 [--csv FILE] [--json FILE]
//
// MODEL defaults to vdb_samples/tower.obj. For each target cell count a --cell value (mm) is
// computed from one calibration prepare (cells scale as cell^-3), so the real counts are close
// to, not equal to, the targets; the table gives the real count and the --cell value, so any
// row can be reproduced with `sfcarve carve MODEL --cell C --threads T`.
//
// Every run (size x threads x repeat) is a fork()ed child: its peak resident memory (VmHWM of
// the child, /proc/self/status) is that run's own, and TBB/Ceres start fresh. The child sets
// tbb::global_control and CarveOptions::num_threads, runs prepare(), carve() and
// writeCarveOutputs() into a fresh directory under /dev/shm (memory-backed; removed afterwards),
// and sends its timings back through a pipe. Repeats are paired: for each repeat, every thread
// count runs once in turn. Reported figures are medians over the repeats; speedup = median at
// the first thread count / median at the last.
//
// Stages (seconds, wall): read (read mesh + moments), shell (level set + erosion), lattice
// (cell classification), integrals (carve time outside the timed stages: contact region,
// closed-form moments of every candidate structure, small-void snapping), solve (Ceres, all
// iterations), dither, refine, voids (void SDF fill + meshing + mesh moments), outputs (JSON
// report + .stl/.vdb/.json written), total (the child's wall time from before prepare to after
// the outputs).
//
// The minimum wall: `sfcarve carve` refuses a --tmin thicker than half a cell, and the default
// (0.25 mm) is thicker than that below about 0.6 mm cells. Each run uses
// t_min = min(0.25 mm, --tmin-per-cell x cell) (default 0.3233, which gives the default 0.25 mm
// at the 40k-cell rung of the tower), so the thinnest wall is the same fraction of a cell on
// every rung and the carve chooses the same number of void samples per cell; the table and the
// CSV give the t_min of each row (`sfcarve carve MODEL --cell C --tmin T --threads N`).
#include <tbb/global_control.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "sfcarve/carve/carve.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/huge_pages.h"
#include "sfcarve/lattice/lattice.h"
#include "sfcarve/model/prepare.h"
#include "sfcarve/carve/report.h"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The stage columns, in table order.
constexpr const char* kStages[] = {"read",   "shell",  "lattice", "integrals", "solve", "dither",
                                   "refine", "voids",  "outputs", "total"};
constexpr int kNumStages = sizeof(kStages) / sizeof(kStages[0]);

// What a child sends back (plain bytes through a pipe).
struct RunRecord {
  int ok = 0;
  long long cells = 0;
  int iterations = 0;
  int samples_per_cell = 0;
  double stage[kNumStages] = {};
  double peak_mb = 0.0;  // VmHWM of the child
  char error[200] = {};
};

double vmHwmMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;  // kB
  return 0.0;
}

// One run inside the child.
RunRecord runOnce(const std::string& model_path, double cell_mm, double tmin_mm, int threads,
                  const std::string& dir) {
  RunRecord rec;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const auto t0 = Clock::now();
  sfcarve::PrepareOptions po;
  po.lattice.cell_mm = cell_mm;
  po.shell.keep_surface = false;  // as `sfcarve carve` without a print model
  sfcarve::PrepareResult model = sfcarve::prepare(model_path, po);
  rec.stage[0] = model.read_seconds;
  rec.stage[1] = model.shell.seconds;
  rec.stage[2] = model.lattice.seconds;
  rec.cells = static_cast<long long>(model.lattice.grid->size());
  sfcarve::CarveOptions co;
  co.num_threads = threads;
  co.t_min_mm = tmin_mm;
  sfcarve::CarveResult r = sfcarve::carve(model, co);
  rec.stage[4] = r.solve_seconds;
  rec.stage[5] = r.dither_seconds;
  rec.stage[6] = r.refine_seconds;
  rec.stage[7] = r.mesh_seconds;
  rec.stage[3] = std::max(0.0, r.total_seconds - r.solve_seconds - r.dither_seconds -
                                   r.refine_seconds - r.mesh_seconds);
  rec.iterations = int(r.iterations.size());
  rec.samples_per_cell = r.samples_per_cell;
  const auto t_out = Clock::now();
  const std::string report = sfcarve::carveReportJson(model, co, r, model_path);
  sfcarve::writeCarveOutputs(dir, model.name, model, r, "stl", report);
  rec.stage[8] = since(t_out);
  rec.stage[9] = since(t0);
  rec.peak_mb = vmHwmMb();
  rec.ok = 1;
  return rec;
}

// Forks, runs runOnce in the child, returns its record.
RunRecord runInChild(const std::string& model_path, double cell_mm, double tmin_mm,
                     int threads) {
  int fds[2];
  if (pipe(fds) != 0) {
    std::perror("pipe");
    std::exit(1);
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(1);
  }
  if (pid == 0) {
    close(fds[0]);
    RunRecord rec;
    const std::string dir = "/dev/shm/bench_scaling." + std::to_string(getpid());
    try {
      std::filesystem::create_directories(dir);
      rec = runOnce(model_path, cell_mm, tmin_mm, threads, dir);
    } catch (const std::exception& e) {
      rec.ok = 0;
      std::snprintf(rec.error, sizeof rec.error, "%s", e.what());
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    const char* p = reinterpret_cast<const char*>(&rec);
    size_t left = sizeof rec;
    while (left > 0) {
      const ssize_t w = write(fds[1], p, left);
      if (w <= 0) break;
      p += w;
      left -= size_t(w);
    }
    close(fds[1]);
    _exit(rec.ok ? 0 : 1);
  }
  close(fds[1]);
  RunRecord rec;
  char* p = reinterpret_cast<char*>(&rec);
  size_t got = 0;
  while (got < sizeof rec) {
    const ssize_t n = read(fds[0], p + got, sizeof rec - got);
    if (n <= 0) break;
    got += size_t(n);
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof rec) {
    rec = RunRecord();
    std::snprintf(rec.error, sizeof rec.error, "child died (status %d)", status);
  }
  return rec;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream in(s);
  std::string tok;
  while (std::getline(in, tok, ','))
    if (!tok.empty()) out.push_back(std::atof(tok.c_str()));
  return out;
}

// Row of medians for one size and thread count.
struct Row {
  double target = 0.0, cell_mm = 0.0, tmin_mm = 0.0;
  long long cells = 0;
  int threads = 0, repeats = 0, iterations = 0, samples_per_cell = 0;
  double stage[kNumStages] = {};
  double peak_mb = 0.0;
  std::vector<RunRecord> runs;
};

void usage() {
  std::fprintf(stderr,
               "usage: bench_scaling [MODEL] [--quick] [--cells N1,N2,...] [--repeat K]\n"
               "                     [--threads 1,2] [--tmin-per-cell F] [--csv FILE]\n"
               "                     [--json FILE]\n"
               "  MODEL     default vdb_samples/tower.obj\n"
               "  --tmin-per-cell  t_min = min(0.25 mm, F x cell) (default 0.3233)\n"
               "  --quick   cells 5000,16000,40000 (default ladder: 5k,16k,40k,200k,1M)\n"
               "  --repeat  paired runs per size; figures are medians (default 1)\n");
}

}  // namespace

int main(int argc, char** argv) {
  sfcarve::reexecWithHugePages(argv);  // as the CLI does (huge_pages.h)
  std::string model = "vdb_samples/tower.obj", csv, json;
  std::vector<double> targets = {5000, 16000, 40000, 200000, 1000000};
  std::vector<double> thread_list = {1, 2};
  int repeat = 1;
  double tmin_per_cell = 0.3233;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") targets = {5000, 16000, 40000};
    else if (a == "--cells") targets = parseList(next());
    else if (a == "--threads") thread_list = parseList(next());
    else if (a == "--tmin-per-cell") tmin_per_cell = std::atof(next().c_str());
    else if (a == "--repeat") repeat = std::max(1, std::atoi(next().c_str()));
    else if (a == "--csv") csv = next();
    else if (a == "--json") json = next();
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      usage();
      return 2;
    } else {
      model = a;
    }
  }
  if (targets.empty() || thread_list.empty() || !(tmin_per_cell > 0)) {
    usage();
    return 2;
  }
  FLAGS_minloglevel = google::GLOG_FATAL;  // Ceres' glog lines are not part of the table

  // Calibration: one prepare at the auto cell size for 16k cells, in a child (keeps the parent
  // free of TBB threads and of the memory of the calibration).
  double c0 = 0.0;
  long long n0 = 0;
  {
    int fds[2];
    if (pipe(fds) != 0) return 1;
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      double out[2] = {0.0, 0.0};
      try {
        sfcarve::PrepareOptions po;
        po.target_cells = 16000;
        const sfcarve::PrepareResult m = sfcarve::prepare(model, po);
        out[0] = m.cell_mm;
        out[1] = double(m.lattice.grid->size());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_scaling: %s\n", e.what());
      }
      if (write(fds[1], out, sizeof out) != ssize_t(sizeof out)) _exit(1);
      _exit(0);
    }
    close(fds[1]);
    double in[2] = {0.0, 0.0};
    const ssize_t got = read(fds[0], in, sizeof in);
    close(fds[0]);
    waitpid(pid, nullptr, 0);
    if (got != ssize_t(sizeof in) || !(in[0] > 0) || !(in[1] > 0)) {
      std::fprintf(stderr, "bench_scaling: calibration prepare of '%s' failed\n", model.c_str());
      return 1;
    }
    c0 = in[0];
    n0 = static_cast<long long>(in[1]);
  }
  std::printf("model %s: calibration --cell %.4g mm -> %lld cells; %zu size(s) x %zu thread "
              "count(s) x %d repeat(s), each run a fork()ed child; malloc huge pages %s\n",
              model.c_str(), c0, n0, targets.size(), thread_list.size(), repeat,
              sfcarve::mallocHugePages() ? "on" : "off (SFCARVE_HUGE_PAGES=0 or not available)");

  std::vector<Row> rows;
  for (double target : targets) {
    // cells ~ cell^-3; round to 4 significant digits so the --cell value is printable.
    double c = c0 * std::cbrt(double(n0) / target);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", c);
    c = std::atof(buf);
    std::snprintf(buf, sizeof buf, "%.4g",
                  std::min(sfcarve::CarveOptions().t_min_mm, tmin_per_cell * c));
    const double tmin = std::atof(buf);
    std::vector<Row> size_rows(thread_list.size());
    for (int k = 0; k < repeat; ++k) {
      for (size_t t = 0; t < thread_list.size(); ++t) {
        const int threads = int(thread_list[t]);
        const RunRecord rec = runInChild(model, c, tmin, threads);
        if (!rec.ok) {
          std::fprintf(stderr, "bench_scaling: --cell %g --tmin %g --threads %d failed: %s\n", c,
                       tmin, threads, rec.error);
          return 1;
        }
        std::fprintf(stderr,
                     "  run: --cell %g --tmin %g --threads %d: %lld cells, %.2f s, %.0f MB\n", c,
                     tmin, threads, rec.cells, rec.stage[kNumStages - 1], rec.peak_mb);
        size_rows[t].runs.push_back(rec);
      }
    }
    for (size_t t = 0; t < thread_list.size(); ++t) {
      Row& row = size_rows[t];
      row.target = target;
      row.cell_mm = c;
      row.tmin_mm = tmin;
      row.threads = int(thread_list[t]);
      row.repeats = repeat;
      row.cells = row.runs.front().cells;
      row.iterations = row.runs.front().iterations;
      row.samples_per_cell = row.runs.front().samples_per_cell;
      for (int s = 0; s < kNumStages; ++s) {
        std::vector<double> v;
        for (const auto& r : row.runs) v.push_back(r.stage[s]);
        row.stage[s] = median(v);
      }
      std::vector<double> mem;
      for (const auto& r : row.runs) mem.push_back(r.peak_mb);
      row.peak_mb = median(mem);
      rows.push_back(row);
    }
    // The table rows of this size, printed as soon as it is done.
    if (rows.size() == thread_list.size()) {
      std::printf("\n%9s %7s %7s %3s %2s %3s", "cells", "cell_mm", "tmin_mm", "thr", "N", "it");
      for (int s = 0; s < kNumStages; ++s) std::printf(" %9s", kStages[s]);
      std::printf(" %8s\n", "peak_MB");
    }
    for (size_t t = 0; t < thread_list.size(); ++t) {
      const Row& row = rows[rows.size() - thread_list.size() + t];
      std::printf("%9lld %7.4g %7.4g %3d %2d %3d", row.cells, row.cell_mm, row.tmin_mm,
                  row.threads, row.samples_per_cell, row.iterations);
      for (int s = 0; s < kNumStages; ++s) std::printf(" %9.3f", row.stage[s]);
      std::printf(" %8.0f\n", row.peak_mb);
    }
    if (thread_list.size() > 1) {
      const Row& a = rows[rows.size() - thread_list.size()];
      const Row& b = rows.back();
      std::printf("%9s %7s %7s %3s %2s %3s", "", "speedup", "", "", "", "");
      for (int s = 0; s < kNumStages; ++s)
        std::printf(" %8.2fx", b.stage[s] > 0 ? a.stage[s] / b.stage[s] : 0.0);
      std::printf("\n");
    }
    std::fflush(stdout);
  }

  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "target_cells,cells,cell_mm,tmin_mm,threads,repeats,samples_per_cell,iterations";
    for (int s = 0; s < kNumStages; ++s) out << "," << kStages[s] << "_s";
    out << ",peak_mb\n";
    char buf[64];
    for (const Row& row : rows) {
      out << (long long)row.target << "," << row.cells << "," << row.cell_mm << "," << row.tmin_mm
          << "," << row.threads
          << "," << row.repeats << "," << row.samples_per_cell << "," << row.iterations;
      for (int s = 0; s < kNumStages; ++s) {
        std::snprintf(buf, sizeof buf, ",%.4f", row.stage[s]);
        out << buf;
      }
      std::snprintf(buf, sizeof buf, ",%.1f\n", row.peak_mb);
      out << buf;
    }
    if (!out) std::fprintf(stderr, "bench_scaling: cannot write %s\n", csv.c_str());
  }
  if (!json.empty()) {
    std::ofstream out(json);
    char buf[64];
    out << "{\n  \"model\": \"" << model << "\",\n  \"repeats\": " << repeat
        << ",\n  \"statistic\": \"median\",\n  \"rows\": [\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& row = rows[i];
      out << "    {\"target_cells\": " << (long long)row.target << ", \"cells\": " << row.cells
          << ", \"cell_mm\": " << row.cell_mm << ", \"tmin_mm\": " << row.tmin_mm
          << ", \"threads\": " << row.threads
          << ", \"samples_per_cell\": " << row.samples_per_cell
          << ", \"iterations\": " << row.iterations << ",\n     \"median_s\": {";
      for (int s = 0; s < kNumStages; ++s) {
        std::snprintf(buf, sizeof buf, "%s\"%s\": %.4f", s ? ", " : "", kStages[s], row.stage[s]);
        out << buf;
      }
      std::snprintf(buf, sizeof buf, "}, \"peak_mb\": %.1f,\n     \"runs_total_s\": [",
                    row.peak_mb);
      out << buf;
      for (size_t k = 0; k < row.runs.size(); ++k) {
        std::snprintf(buf, sizeof buf, "%s%.4f", k ? ", " : "", row.runs[k].stage[kNumStages - 1]);
        out << buf;
      }
      out << "]}" << (i + 1 < rows.size() ? "," : "") << "\n";
    }
    out << "  ]\n}\n";
    if (!out) std::fprintf(stderr, "bench_scaling: cannot write %s\n", json.c_str());
  }
  return 0;
}
