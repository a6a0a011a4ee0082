// The CLI end to end: bad inputs give a one-line error, a non-zero exit code and no output;
// voxelize writes a .vdb that OpenVDB's own vdb_print lists with grids `shell` and `cells`.
// And its error boundary (cli_run.h) directly: every exception maps to its exit code, every
// option field a library message names has a flag; the signal watchdog (cli_signals.h).
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <sys/wait.h>

#include <array>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <new>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli_run.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/mesh.h"
#include "cli_signals.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/run_context.h"
#include "test_cli.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;


fs::path work() {
  // One directory per test: ctest runs the tests of this file in parallel processes.
  const fs::path d = fs::temp_directory_path() / "sfcarve_cli_work" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

using testing::CliRun;
CliRun run(const std::string& args) { return testing::runSfcarve(args, work()); }


void writeObj(const fs::path& p, const TriMesh& m) {
  std::ofstream f(p);
  for (const auto& v : m.vertices) f << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// Expect: exit code 2, exactly one line on stderr starting "sfcarve: error:" and containing
// `needle`, and no output file.
void expectBadInput(const std::string& args, const fs::path& out, const std::string& needle) {
  fs::remove(out);
  const CliRun r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("sfcarve: error:", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "error should name '" << needle << "': " << r.err;
  EXPECT_FALSE(fs::exists(out)) << "output written despite the error";
}

// Runs `body` through the CLI's error boundary; returns the exit code, *message the reported
// line ("" when nothing was reported).
int guarded(const std::function<int()>& body, std::string* message,
            const RunContext* run = nullptr) {
  message->clear();
  int calls = 0;
  const int code = cli::runGuarded(body, [&](const std::string& m) {
    *message = m;
    ++calls;
  }, run);
  EXPECT_LE(calls, 1) << "one error line at most";
  return code;
}

TEST(CliRun, EveryErrorCodeMapsToItsExitCode) {
  const std::pair<ErrorCode, int> cases[] = {
      {ErrorCode::kBadInput, 2}, {ErrorCode::kBadOptions, 2},     {ErrorCode::kIo, 2},
      {ErrorCode::kInternal, 4}, {ErrorCode::kNothingToCarve, 2}, {ErrorCode::kCancelled, 130}};
  std::string m;
  for (const auto& [code, exit] : cases) {
    EXPECT_EQ(exitCode(code), exit);
    EXPECT_EQ(guarded([code = code]() -> int { throw Error(code, "boom"); }, &m), exit);
    EXPECT_EQ(m, "boom");
  }
  EXPECT_EQ(exitCode(static_cast<ErrorCode>(99)), 4) << "outside the enum: internal";
  // A cancel names its signal: 128 + it.
  EXPECT_EQ(guarded([]() -> int { throw CancelledError(SIGTERM, "interrupted"); }, &m), 143);
  EXPECT_EQ(guarded([]() -> int { throw CancelledError(SIGINT, "interrupted"); }, &m), 130);
}

// Once the run is cancelled it ends 128 + the signal, whatever the body did after that.
TEST(CliRun, ACancelledRunEndsWithTheSignalsCode) {
  RunContext run;
  std::string m;
  EXPECT_EQ(guarded([] { return 0; }, &m, &run), 0);
  run.requestCancel(SIGTERM);
  // The signal came after the last poll: the body finished, the code says it was interrupted.
  EXPECT_EQ(guarded([] { return 0; }, &m, &run), 143);
  EXPECT_EQ(m, "");
  EXPECT_EQ(guarded([&] {
              run.throwIfCancelled();
              return 0;
            }, &m, &run), 143);
  EXPECT_NE(m.find("interrupted by SIGTERM"), std::string::npos) << m;
  // An error the interruption caused (a reader's child process ended by the terminal's ^C):
  // reported as the interruption.
  EXPECT_EQ(guarded([]() -> int { throw Error(ErrorCode::kBadInput, "corrupt"); }, &m, &run), 143);
  EXPECT_NE(m.find("interrupted"), std::string::npos) << m;
  EXPECT_EQ(guarded([]() -> int { throw std::runtime_error("worker gone"); }, &m, &run), 143);
  EXPECT_NE(m.find("interrupted"), std::string::npos) << m;
}

TEST(CliRun, NonSfcarveExceptionsAreInternalErrors) {
  std::string m;
  EXPECT_EQ(guarded([]() -> int { throw std::runtime_error("plain"); }, &m), 4);
  EXPECT_EQ(m, "internal error: plain");
  EXPECT_EQ(guarded([]() -> int { throw std::invalid_argument("stoi"); }, &m), 4);
  EXPECT_EQ(guarded([]() -> int { throw std::bad_alloc(); }, &m), 4);
  EXPECT_EQ(m, "out of memory");
  EXPECT_EQ(guarded([]() -> int { throw 42; }, &m), 4);
  EXPECT_EQ(m, "internal error: unknown exception");
}

TEST(CliRun, ReturnValuesPassThrough) {
  std::string m;
  for (int code : {0, 1, 3}) {
    EXPECT_EQ(guarded([code] { return code; }, &m), code);
    EXPECT_EQ(m, "");
  }
}

TEST(CliRun, LibraryOptionNamesBecomeFlags) {
  const Error thick(ErrorCode::kBadOptions,
                    "CarveOptions::t_min_mm is thicker than half a cell: use a larger LatticeOptions::cell_mm",
                    "CarveOptions::t_min_mm");
  EXPECT_EQ(cli::cliMessage(thick), "--tmin is thicker than half a cell: use a larger --cell");
  // The option named only in option(): the flag is prefixed.
  const Error shell(ErrorCode::kBadOptions, "the shell is thicker than the model", "ShellOptions::shell_mm");
  EXPECT_EQ(cli::cliMessage(shell), "--shell: the shell is thicker than the model");
  // No flag for the option: the message as it is.
  const Error other(ErrorCode::kBadOptions, "SolveOptions::max_rounds must be >= 1", "SolveOptions::max_rounds");
  EXPECT_EQ(cli::cliMessage(other), "SolveOptions::max_rounds must be >= 1");
  EXPECT_EQ(cli::flagForOption("LatticeOptions::alpha_deg"), "--alpha");
  EXPECT_EQ(cli::flagForOption("alpha_deg"), "");
}

// The string literals of a C++ source (comments skipped; raw strings included).
std::vector<std::string> stringLiterals(const std::string& s) {
  std::vector<std::string> out;
  auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (size_t i = 0; i < s.size();) {
    if (s.compare(i, 2, "//") == 0) {
      i = s.find('\n', i);
      if (i == std::string::npos) break;
    } else if (s.compare(i, 2, "/*") == 0) {
      i = s.find("*/", i + 2);
      if (i == std::string::npos) break;
      i += 2;
    } else if (s[i] == 'R' && i + 1 < s.size() && s[i + 1] == '"' && (i == 0 || !ident(s[i - 1]))) {
      const size_t open = s.find('(', i + 2);
      if (open == std::string::npos) break;
      const std::string end = ")" + s.substr(i + 2, open - i - 2) + "\"";
      const size_t close = s.find(end, open + 1);
      if (close == std::string::npos) break;
      out.push_back(s.substr(open + 1, close - open - 1));
      i = close + end.size();
    } else if (s[i] == '"' || s[i] == '\'') {
      const char q = s[i];
      std::string lit;
      size_t j = i + 1;
      for (; j < s.size() && s[j] != q; ++j) {
        if (s[j] == '\\' && j + 1 < s.size()) ++j;
        lit += s[j];
      }
      if (q == '"') out.push_back(lit);
      i = j + 1;
    } else {
      ++i;
    }
  }
  return out;
}

// Every "Type::field" in `text` whose Type is an option struct (`types`, or a name ending in
// "Options").
std::vector<std::string> optionFieldsIn(const std::string& text,
                                        const std::set<std::string>& types) {
  std::vector<std::string> out;
  auto up = [](char c) { return c >= 'A' && c <= 'Z'; };
  auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (size_t at = text.find("::"); at != std::string::npos; at = text.find("::", at + 2)) {
    size_t b = at;
    while (b > 0 && word(text[b - 1])) --b;
    size_t e = at + 2;
    while (e < text.size() && word(text[e])) ++e;
    if (b == at || e == at + 2 || !up(text[b]) || up(text[at + 2])) continue;
    const std::string type = text.substr(b, at - b);
    const bool options = type.size() > 7 && type.compare(type.size() - 7, 7, "Options") == 0;
    if (options || types.count(type)) out.push_back(text.substr(b, e - b));
  }
  return out;
}

// Library messages name option fields ("CarveOptions::min_margin_mm must be >= 0 mm") and the
// CLI shows its flag instead (cliMessage). So every option field named in a string of the
// library's sources (option structs: the types with an IsValid, and every *Options) must have a
// flag in the table, and every flag of the table must be one the CLI declares.
TEST(CliRun, EveryOptionFieldInALibraryMessageHasAFlag) {
  const fs::path root(SFCARVE_SOURCE_DIR);
  std::vector<std::pair<std::string, std::string>> sources;  // (path, text)
  for (const auto& e : fs::recursive_directory_iterator(root / "src" / "sfcarve")) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".cc" || ext == ".h"))
      sources.emplace_back(e.path().string(), testing::slurpFile(e.path()));
  }
  ASSERT_GT(sources.size(), 50u) << "the library's sources were not found under " << root;
  std::set<std::string> types;
  for (const auto& [path, text] : sources)
    for (size_t at = text.find("::IsValid("); at != std::string::npos;
         at = text.find("::IsValid(", at + 1)) {
      size_t b = at;
      while (b > 0 && (std::isalnum(static_cast<unsigned char>(text[b - 1])) || text[b - 1] == '_'))
        --b;
      if (b < at) types.insert(text.substr(b, at - b));
    }
  EXPECT_TRUE(types.count("WorkLimits") && types.count("SpinTolerance") &&
              types.count("CarveOptions"))
      << "option structs not found";
  std::set<std::string> named;
  for (const auto& [path, text] : sources)
    for (const std::string& lit : stringLiterals(text))
      for (const std::string& field : optionFieldsIn(lit, types)) {
        named.insert(field);
        EXPECT_NE(cli::flagForOption(field), "")
            << field << " is named in a message of " << path << " but has no flag in cli_run.cc";
      }
  // The scan finds what it must: fields named in messages today.
  for (const char* f : {"StandGoal::min_margin_mm", "BaseCutSearchOptions::max_cut_mm",
                        "VerifyOptions::min_margin_mm", "LatticeOptions::cell_mm",
                        "WorkLimits::max_cells"})
    EXPECT_TRUE(named.count(f)) << f << " not found in a library message";
  // Every flag of the table is declared by a subcommand ("name" or "name,x" in add_options).
  std::string cli_sources;
  for (const auto& e : fs::directory_iterator(root / "tools" / "sfcarve"))
    cli_sources += testing::slurpFile(e.path());
  for (const auto& [option, flag] : cli::optionFlags()) {
    const std::string name = flag.substr(2);
    EXPECT_TRUE(cli_sources.find("(\"" + name + "\"") != std::string::npos ||
                cli_sources.find("(\"" + name + ",") != std::string::npos)
        << option << " maps to " << flag << ", which no subcommand declares";
  }
}

// A stage that does not poll: 0.7 s after SIGTERM the watchdog removes the temporaries
// registered in the CLI's run context and ends the process with 143.
TEST(CliSignals, WatchdogRemovesTheTemporariesAndExitsWithTheSignalsCode) {
  const fs::path d = work();
  const std::string partial = (d / "out.stl.partial").string(), other = (d / "keep.txt").string();
  std::ofstream(partial) << "half a mesh";
  std::ofstream(other) << "not ours";
  EXPECT_EXIT(
      {
        auto* run = new RunContext();  // the CLI's: never destroyed
        cli::installSignalHandlers(run);
        const TemporaryFileGuard guard(*run, {partial});
        std::raise(SIGTERM);
        std::this_thread::sleep_for(std::chrono::seconds(10));  // never polls
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(143), "interrupted; no partial output was kept");
  EXPECT_FALSE(fs::exists(partial)) << "the watchdog left the temporary";
  EXPECT_TRUE(fs::exists(other));
}

TEST(Cli, HelpAndUsage) {
  const CliRun h = run("--help");
  EXPECT_EQ(h.code, 0);
  // Every exit code is listed, in the top-level usage and in each command's help.
  for (const std::string& text : {h.out, run("carve --help").out, run("verify --help").out,
                                  run("voxelize --help").out})
    for (const char* code : {"0 ok", "1 a check failed", "2 bad input", "3 goal not reachable",
                             "4 internal error"})
      EXPECT_NE(text.find(code), std::string::npos) << code << " missing in:\n" << text;
  // Defaults read as typed: "0.1", not Boost's 17 digits of the double ("0.10000000000000001").
  // (A hand scan: std::regex trips GCC 12's -Wmaybe-uninitialized in the sanitizer build.)
  const auto hasLongNumber = [](const std::string& t) {  // a digit, '.', then 7 or more digits
    for (size_t i = 0; i + 1 < t.size(); ++i) {
      if (t[i + 1] != '.' || !std::isdigit(static_cast<unsigned char>(t[i]))) continue;
      size_t k = i + 2;
      while (k < t.size() && std::isdigit(static_cast<unsigned char>(t[k]))) ++k;
      if (k - (i + 2) >= 7) return true;
    }
    return false;
  };
  EXPECT_TRUE(hasLongNumber("(=0.10000000000000001)"));
  EXPECT_FALSE(hasLongNumber("(=0.1) (=0.45) 1.125"));
  for (const char* cmd : {"carve --help", "verify --help", "voxelize --help", "section --help"}) {
    const CliRun c = run(cmd);
    EXPECT_EQ(c.code, 0) << cmd;
    EXPECT_FALSE(hasLongNumber(c.out)) << cmd << ":\n" << c.out;
  }
  EXPECT_NE(run("carve --help").out.find("--first-layer-height arg (=0.35)"), std::string::npos);
  EXPECT_NE(run("carve --help").out.find("--contact-eps arg"), std::string::npos);
  const CliRun v = run("voxelize --help");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("--cell"), std::string::npos);
  EXPECT_NE(v.out.find("--alpha"), std::string::npos);
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("voxelize --no-such-flag x.obj -o y.vdb").code, 2);
}

TEST(Cli, VoxelizeBadInputs) {
  const fs::path d = work();
  const fs::path out = d / "out.vdb";
  expectBadInput("voxelize " + (d / "missing.obj").string() + " -o " + out.string(), out, "missing.obj");

  std::ofstream((d / "empty.obj").string()).close();
  expectBadInput("voxelize " + (d / "empty.obj").string() + " -o " + out.string(), out, "empty");

  std::ofstream((d / "bad.obj").string()) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n";
  expectBadInput("voxelize " + (d / "bad.obj").string() + " -o " + out.string(), out, "bad.obj");

  std::ofstream((d / "nan.obj").string()) << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  expectBadInput("voxelize " + (d / "nan.obj").string() + " -o " + out.string(), out, "nan.obj");

  std::ofstream((d / "flat.obj").string()) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\nf 1 3 2\nf 1 4 3\n";
  expectBadInput("voxelize " + (d / "flat.obj").string() + " -o " + out.string(), out, "flat.obj");

  // A 3 mm cube cannot hold one 3 mm cell inside a 0.5 mm shell.
  writeObj(d / "tiny.obj", testing::makeBox({0, 0, 0}, {3, 3, 3}));
  expectBadInput("voxelize " + (d / "tiny.obj").string() + " --cell 3 -o " + out.string(), out, "cell");

  // A .vdb without a level set.
  openvdb::initialize();
  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setName("density");
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->tree().setValue(openvdb::Coord(0), 1.0f);
  {
    openvdb::io::File f((d / "fog.vdb").string());
    f.write({fog});
  }
  expectBadInput("voxelize " + (d / "fog.vdb").string() + " -o " + out.string(), out, "level");

  // Unwritable output path.
  writeObj(d / "ball.obj", testing::makeIcosphere(10, 2));
  expectBadInput("voxelize " + (d / "ball.obj").string() + " -o /nonexistent-dir/out.vdb",
                 "/nonexistent-dir/out.vdb", "/nonexistent-dir/out.vdb");
  // Bad option values are refused before any work.
  expectBadInput("voxelize " + (d / "ball.obj").string() + " --cell -2 -o " + out.string(), out, "--cell");
  expectBadInput("voxelize " + (d / "ball.obj").string() + " --alpha 75 -o " + out.string(), out, "--alpha");
  expectBadInput("voxelize " + (d / "ball.obj").string() + " --shell 30 -o " + out.string(), out, "shell");
}

TEST(Cli, OpenOrFlippedMeshIsRepairedWithAWarning) {
  const fs::path d = work();
  TriMesh holed = testing::makeIcosphere(10, 3);
  holed.triangles.pop_back();  // a hole
  writeObj(d / "holed.obj", holed);
  TriMesh flipped = testing::makeIcosphere(10, 3);
  for (size_t t = 0; t < flipped.triangles.size(); t += 7) std::swap(flipped.triangles[t][1], flipped.triangles[t][2]);
  writeObj(d / "flipped.obj", flipped);
  for (const char* name : {"holed", "flipped"}) {
    const fs::path out = d / (std::string(name) + ".vdb");
    const CliRun r = run("voxelize " + (d / (std::string(name) + ".obj")).string() + " --cell 1.5 -o " + out.string());
    EXPECT_EQ(r.code, 0) << name << ": " << r.err;
    EXPECT_NE(r.err.find("warning"), std::string::npos) << name << ": " << r.err;
    // Repaired as a mesh (repair.h): the hole closed, the orientation made consistent; the
    // outer surface is not rebuilt from the level set.
    EXPECT_NE(r.err.find("repair:"), std::string::npos) << name << ": " << r.err;
    EXPECT_EQ(r.err.find("rebuilt from the level set"), std::string::npos) << name << ": " << r.err;
    EXPECT_TRUE(fs::exists(out)) << name;
  }
}

// The carve's summary has one line that says how to print the result, following what was
// carved: a solid-model carve (print at 100 % infill, or the 3MF that carries it), a carve for
// sparse infill (the settings it was carved for), a missed goal (do not print).
TEST(Cli, CarveSummarySaysHowToPrintTheResult) {
  const fs::path d = work();
  testing::writeLeaningBlockObj(d / "lean.obj", 22, 50);
  testing::writeLeaningBlockObj(d / "toofar.obj", 90, 40);
  const auto printLine = [](const CliRun& r) {
    const std::string key = "\nprint          ";
    const size_t at = r.out.find(key);
    if (at == std::string::npos) return std::string();
    return r.out.substr(at + 1, r.out.find('\n', at + 1) - at - 1);
  };
  const std::string lean = "carve " + (d / "lean.obj").string() + " --cell 2";
  const CliRun solid = run(lean + " --min-margin 0.25 -o " + (d / "solid").string());
  ASSERT_EQ(solid.code, 0) << solid.err;
  const std::string s = printLine(solid);
  EXPECT_NE(s.find("solid (100 % infill), or carve with --format 3mf"), std::string::npos)
      << solid.out;
  EXPECT_NE(s.find("--infill F"), std::string::npos) << s;

  const CliRun tmf = run(lean + " --min-margin 0.25 --format 3mf -o " + (d / "tmf").string());
  ASSERT_EQ(tmf.code, 0) << tmf.err;
  const std::string t = printLine(tmf);
  EXPECT_NE(t.find("lean.3mf as it is (it carries 100 % infill)"), std::string::npos) << tmf.out;

  // 2.5 mm cells and one iteration: the print line is what is checked, and the print model's
  // refinement of 2 mm cells over five iterations costs 23 s here (4 min sanitized).
  const CliRun sparse = run("carve " + (d / "lean.obj").string() +
                            " --cell 2.5 --infill 0.2 --min-margin 0 --max-iter 1 -o " +
                            (d / "sparse").string());
  ASSERT_EQ(sparse.code, 0) << sparse.err;
  const std::string p = printLine(sparse);
  EXPECT_NE(p.find("20% infill, 3 perimeters"), std::string::npos) << sparse.out;
  EXPECT_EQ(p.find("100 % infill"), std::string::npos) << p;

  const CliRun missed =
      run("carve " + (d / "toofar.obj").string() + " --cell 3 -o " + (d / "missed").string());
  ASSERT_EQ(missed.code, 3) << missed.err;
  EXPECT_EQ(printLine(missed).rfind("print          goal missed: do not print", 0), 0u)
      << missed.out;
}

TEST(Cli, VoxelizeWritesShellAndCellsThatVdbPrintLists) {
  const fs::path d = work();
  writeObj(d / "ball.obj", testing::makeIcosphere(10, 3));
  const fs::path out = d / "ball.vdb";
  fs::remove(out);
  const CliRun r = run("voxelize " + (d / "ball.obj").string() + " --cell 1.5 -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("cells"), std::string::npos);
  EXPECT_NE(r.out.find("% of the body"), std::string::npos);
  ASSERT_TRUE(fs::exists(out));
  const std::string cmd = "vdb_print -l " + out.string() + " > " + (d / "vdb_print.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "vdb_print (Debian libopenvdb-tools) failed";
  std::ifstream f((d / "vdb_print.txt").string());
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("Name: shell"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("Name: cells"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("cell_mm: 1.5"), std::string::npos) << ss.str();
  // Same input, same bytes.
  const fs::path out2 = d / "ball2.vdb";
  ASSERT_EQ(run("voxelize " + (d / "ball.obj").string() + " --cell 1.5 --threads 1 -o " + out2.string()).code, 0);
  std::ifstream a(out.string(), std::ios::binary), b(out2.string(), std::ios::binary);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_TRUE(sa.str() == sb.str()) << "1 and 2 threads gave different .vdb bytes";
}


// The goals' flags: a flag of another goal, an unknown goal, a yo-yo without its axis and a
// bad goal option are refused before any work (exit 2, nothing written), naming the flag.
TEST(Cli, GoalFlagsBelongToTheirGoal) {
  const fs::path d = work();
  const std::string tower = std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/tower.obj";
  const fs::path out = d / "goal";
  expectBadInput("carve " + tower + " --goal spin --min-margin 2 -o " + out.string(), out,
                 "--min-margin is an option of --goal stand");
  expectBadInput("carve " + tower + " --w-com 5 -o " + out.string(), out, "--goal spin");
  expectBadInput("carve " + tower + " --goal levitate -o " + out.string(), out, "--goal must be one of");
  expectBadInput("carve " + tower + " --goal yoyo -o " + out.string(), out, "--axis");
  expectBadInput("carve " + tower + " --goal spin --axis x -o " + out.string(), out, "yoyo");
  expectBadInput("carve " + tower + " --min-margin -1 -o " + out.string(), out, "--min-margin");
  expectBadInput("carve " + tower + " --goal spin --w-axis -1 -o " + out.string(), out, "--w-axis");
}

}  // namespace
}  // namespace sfcarve
