// bench_scaling: the whole carve (prepare + carve + outputs) over a ladder of cell counts, at 1
// and at 2 threads, one table row per size (like the paper's table 1). Plain main(), not a
// Google Benchmark: one run at 1M cells takes minutes.
//
//   bench_scaling [MODEL | --model tower,scan] [--quick] [--cells 5000,16000,...] [--repeat K]
//                 [--threads 1,2] [--tmin-per-cell F] [--csv FILE] [--json FILE]
//
// The shapes: by default both shipped ones, in turn: `tower` (vdb_samples/tower.obj, a smooth
// capsule; t_min per cell 0.3233, no base cut) and `scan` (vdb_samples/scan.obj, the open,
// bumpy, leaning scan-like capsule; t_min per cell 0.18, which is the ratio of the default
// 0.25 mm wall to a 1.39 mm cell, so the wall rule asks for 8 void samples per cell edge; base
// cut 1.2 mm, so it stands). `--model` takes a list of those names; a MODEL path is run alone
// with --tmin-per-cell (default 0.3233) and no base cut. For each shape and target cell count a
// --cell value (mm) is computed from one calibration prepare of that shape (cells scale as
// cell^-3), so the real counts are close to, not equal to, the targets; the table gives the
// real count and the --cell value, so any row can be reproduced with
// `sfcarve carve MODEL [--base-cut D] --cell C --tmin T --threads N`.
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
// t_min = min(0.25 mm, F x cell) (F: the shape's t_min per cell; the tower's 0.3233 gives the
// default 0.25 mm at its 40k-cell rung), so the thinnest wall is the same fraction of a cell on
// every rung and the wall rule asks for the same number of void samples per cell; the table
// and the CSV give the t_min of each row.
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
  double distance_mm = 0.0;  // table 2, dithered (the result)
  double margin_mm = 0.0;    // measured on the mesh
  double max_dev = 0.0;      // largest void vertex deviation, samples
  char error[200] = {};
};

// A shape of the ladder: the model file, its t_min per cell and its base cut.
struct Shape {
  std::string name, path;
  double tmin_per_cell = 0.3233;
  double base_cut_mm = 0.0;
};

double vmHwmMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;  // kB
  return 0.0;
}

// One run inside the child.
RunRecord runOnce(const Shape& shape, double cell_mm, double tmin_mm, int threads,
                  const std::string& dir) {
  const std::string& model_path = shape.path;
  RunRecord rec;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const auto t0 = Clock::now();
  sfcarve::PrepareOptions po;
  po.lattice.cell_mm = cell_mm;
  po.base_cut.depth_mm = shape.base_cut_mm;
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
  rec.distance_mm = r.dithered.distance_mm;
  rec.margin_mm = r.measured_margin_mm;
  rec.max_dev = r.voids.max_deviation_samples;
  rec.ok = 1;
  return rec;
}

// Forks, runs runOnce in the child, returns its record.
RunRecord runInChild(const Shape& shape, double cell_mm, double tmin_mm, int threads) {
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
      rec = runOnce(shape, cell_mm, tmin_mm, threads, dir);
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
  std::string model;
  double base_cut_mm = 0.0;
  double target = 0.0, cell_mm = 0.0, tmin_mm = 0.0;
  long long cells = 0;
  int threads = 0, repeats = 0, iterations = 0, samples_per_cell = 0;
  double stage[kNumStages] = {};
  double peak_mb = 0.0;
  double distance_mm = 0.0, margin_mm = 0.0, max_dev = 0.0;  // of the first run
  std::vector<RunRecord> runs;
};

void usage() {
  std::fprintf(stderr,
               "usage: bench_scaling [MODEL | --model tower,scan] [--quick] [--cells N1,N2,...]\n"
               "                     [--repeat K] [--threads 1,2] [--tmin-per-cell F]\n"
               "                     [--csv FILE] [--json FILE]\n"
               "  --model   shipped shapes, in turn (default tower,scan): tower = tower.obj,\n"
               "            t_min per cell 0.3233; scan = scan.obj, 0.18, base cut 1.2 mm\n"
               "  MODEL     one model file instead, no base cut\n"
               "  --tmin-per-cell  with MODEL: t_min = min(0.25 mm, F x cell) (default 0.3233)\n"
               "  --quick   cells 5000,16000,40000 (default ladder: 5k,16k,40k,200k,1M)\n"
               "  --repeat  paired runs per size; figures are medians (default 1)\n");
}

// One calibration prepare of `shape` at the auto cell size for 16k cells, in a child (keeps the
// parent free of TBB threads and of the memory of the calibration). False when it failed.
bool calibrate(const Shape& shape, double* c0, long long* n0) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    double out[2] = {0.0, 0.0};
    try {
      sfcarve::PrepareOptions po;
      po.target_cells = 16000;
      po.base_cut.depth_mm = shape.base_cut_mm;
      const sfcarve::PrepareResult m = sfcarve::prepare(shape.path, po);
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
  if (got != ssize_t(sizeof in) || !(in[0] > 0) || !(in[1] > 0)) return false;
  *c0 = in[0];
  *n0 = static_cast<long long>(in[1]);
  return true;
}

void printHeader() {
  std::printf("\n%-6s %9s %7s %7s %3s %2s %3s", "model", "cells", "cell_mm", "tmin_mm", "thr", "N",
              "it");
  for (int s = 0; s < kNumStages; ++s) std::printf(" %9s", kStages[s]);
  std::printf(" %8s %8s %8s\n", "peak_MB", "dist_mm", "margin");
}

}  // namespace

int main(int argc, char** argv) {
  sfcarve::reexecWithHugePages(argv);  // as the CLI does (huge_pages.h)
  const std::vector<Shape> known = {{"tower", "vdb_samples/tower.obj", 0.3233, 0.0},
                                    {"scan", "vdb_samples/scan.obj", 0.18, 1.2}};
  std::vector<Shape> shapes = known;
  std::string model_path, csv, json;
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
    else if (a == "--model") {
      shapes.clear();
      std::stringstream in(next());
      std::string tok;
      while (std::getline(in, tok, ',')) {
        bool found = false;
        for (const Shape& k : known)
          if (k.name == tok) {
            shapes.push_back(k);
            found = true;
          }
        if (!found) {
          std::fprintf(stderr, "bench_scaling: unknown --model '%s' (tower, scan)\n", tok.c_str());
          return 2;
        }
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      usage();
      return 2;
    } else {
      model_path = a;
    }
  }
  if (!model_path.empty()) {
    std::string name = std::filesystem::path(model_path).stem().string();
    shapes = {{name, model_path, tmin_per_cell, 0.0}};
  }
  if (targets.empty() || thread_list.empty() || shapes.empty() || !(tmin_per_cell > 0)) {
    usage();
    return 2;
  }
  FLAGS_minloglevel = google::GLOG_FATAL;  // Ceres' glog lines are not part of the table

  std::vector<Row> rows;
  for (const Shape& shape : shapes) {
    double c0 = 0.0;
    long long n0 = 0;
    if (!calibrate(shape, &c0, &n0)) {
      std::fprintf(stderr, "bench_scaling: calibration prepare of '%s' failed\n",
                   shape.path.c_str());
      return 1;
    }
    std::printf("model %s (%s, base cut %g mm, t_min per cell %g): calibration --cell %.4g mm "
                "-> %lld cells; %zu size(s) x %zu thread count(s) x %d repeat(s), each run a "
                "fork()ed child; malloc huge pages %s\n",
                shape.name.c_str(), shape.path.c_str(), shape.base_cut_mm, shape.tmin_per_cell,
                c0, n0, targets.size(), thread_list.size(), repeat,
                sfcarve::mallocHugePages() ? "on" : "off (SFCARVE_HUGE_PAGES=0 or not available)");
    printHeader();
    for (double target : targets) {
      // cells ~ cell^-3; round to 4 significant digits so the --cell value is printable.
      double c = c0 * std::cbrt(double(n0) / target);
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.4g", c);
      c = std::atof(buf);
      std::snprintf(buf, sizeof buf, "%.4g",
                    std::min(sfcarve::CarveOptions().t_min_mm, shape.tmin_per_cell * c));
      const double tmin = std::atof(buf);
      std::vector<Row> size_rows(thread_list.size());
      for (int k = 0; k < repeat; ++k) {
        for (size_t t = 0; t < thread_list.size(); ++t) {
          const int threads = int(thread_list[t]);
          const RunRecord rec = runInChild(shape, c, tmin, threads);
          if (!rec.ok) {
            std::fprintf(stderr, "bench_scaling: %s --cell %g --tmin %g --threads %d failed: %s\n",
                         shape.path.c_str(), c, tmin, threads, rec.error);
            return 1;
          }
          std::fprintf(stderr,
                       "  run: %s --cell %g --tmin %g --threads %d: %lld cells, %.2f s (voids "
                       "%.2f, refine %.2f), %.0f MB\n",
                       shape.name.c_str(), c, tmin, threads, rec.cells, rec.stage[kNumStages - 1],
                       rec.stage[7], rec.stage[6], rec.peak_mb);
          size_rows[t].runs.push_back(rec);
        }
      }
      for (size_t t = 0; t < thread_list.size(); ++t) {
        Row& row = size_rows[t];
        row.model = shape.name;
        row.base_cut_mm = shape.base_cut_mm;
        row.target = target;
        row.cell_mm = c;
        row.tmin_mm = tmin;
        row.threads = int(thread_list[t]);
        row.repeats = repeat;
        const RunRecord& r0 = row.runs.front();
        row.cells = r0.cells;
        row.iterations = r0.iterations;
        row.samples_per_cell = r0.samples_per_cell;
        row.distance_mm = r0.distance_mm;
        row.margin_mm = r0.margin_mm;
        row.max_dev = r0.max_dev;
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
      for (size_t t = 0; t < thread_list.size(); ++t) {
        const Row& row = rows[rows.size() - thread_list.size() + t];
        std::printf("%-6s %9lld %7.4g %7.4g %3d %2d %3d", row.model.c_str(), row.cells,
                    row.cell_mm, row.tmin_mm, row.threads, row.samples_per_cell, row.iterations);
        for (int s = 0; s < kNumStages; ++s) std::printf(" %9.3f", row.stage[s]);
        std::printf(" %8.0f %8.4f %8.4f\n", row.peak_mb, row.distance_mm, row.margin_mm);
      }
      if (thread_list.size() > 1) {
        const Row& a = rows[rows.size() - thread_list.size()];
        const Row& b = rows.back();
        std::printf("%-6s %9s %7s %7s %3s %2s %3s", "", "", "speedup", "", "", "", "");
        for (int s = 0; s < kNumStages; ++s)
          std::printf(" %8.2fx", b.stage[s] > 0 ? a.stage[s] / b.stage[s] : 0.0);
        std::printf("\n");
      }
      std::fflush(stdout);
    }
  }

  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "model,base_cut_mm,target_cells,cells,cell_mm,tmin_mm,threads,repeats,"
           "samples_per_cell,iterations";
    for (int s = 0; s < kNumStages; ++s) out << "," << kStages[s] << "_s";
    out << ",peak_mb,distance_mm,margin_mm,max_dev_samples\n";
    char buf[96];
    for (const Row& row : rows) {
      out << row.model << "," << row.base_cut_mm << "," << (long long)row.target << ","
          << row.cells << "," << row.cell_mm << "," << row.tmin_mm << "," << row.threads << ","
          << row.repeats << "," << row.samples_per_cell << "," << row.iterations;
      for (int s = 0; s < kNumStages; ++s) {
        std::snprintf(buf, sizeof buf, ",%.4f", row.stage[s]);
        out << buf;
      }
      std::snprintf(buf, sizeof buf, ",%.1f,%.4f,%.4f,%.3f\n", row.peak_mb, row.distance_mm,
                    row.margin_mm, row.max_dev);
      out << buf;
    }
    if (!out) std::fprintf(stderr, "bench_scaling: cannot write %s\n", csv.c_str());
  }
  if (!json.empty()) {
    std::ofstream out(json);
    char buf[96];
    out << "{\n  \"repeats\": " << repeat << ",\n  \"statistic\": \"median\",\n  \"rows\": [\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& row = rows[i];
      out << "    {\"model\": \"" << row.model << "\", \"base_cut_mm\": " << row.base_cut_mm
          << ", \"target_cells\": " << (long long)row.target << ", \"cells\": " << row.cells
          << ", \"cell_mm\": " << row.cell_mm << ", \"tmin_mm\": " << row.tmin_mm
          << ", \"threads\": " << row.threads
          << ", \"samples_per_cell\": " << row.samples_per_cell
          << ", \"iterations\": " << row.iterations << ",\n     \"median_s\": {";
      for (int s = 0; s < kNumStages; ++s) {
        std::snprintf(buf, sizeof buf, "%s\"%s\": %.4f", s ? ", " : "", kStages[s], row.stage[s]);
        out << buf;
      }
      std::snprintf(buf, sizeof buf,
                    "}, \"peak_mb\": %.1f, \"distance_mm\": %.4f, \"margin_mm\": %.4f,\n"
                    "     \"runs_total_s\": [",
                    row.peak_mb, row.distance_mm, row.margin_mm);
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
