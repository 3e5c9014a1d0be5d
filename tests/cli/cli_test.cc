// CLI-level tests: run the built `framegraph` binary as a user would and check its output and exit
// codes. The batch scenario's expected replies (tests/data/batch/*.expected.jsonl) were written by
// hand from tf2's behaviour (docs/tf2_semantics.md), not captured from the program.
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace framegraph::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using Json = nlohmann::ordered_json;

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Runs `framegraph ARGS` through /bin/sh, optionally with stdin from a file.
RunResult RunCli(const std::string& args, const std::string& stdin_path = "/dev/null") {
  // ctest runs tests in parallel processes: name the capture files by process and call.
  static int calls = 0;
  const std::string base = ::testing::TempDir() + "/framegraph_cli_test." + std::to_string(getpid()) + "." +
                           std::to_string(++calls);
  const std::string out = base + ".out";
  const std::string err = base + ".err";
  const std::string command = std::string("'") + FRAMEGRAPH_CLI + "' " + args + " <'" + stdin_path + "' >'" + out +
                              "' 2>'" + err + "'";
  const int status = std::system(command.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

std::string DataPath(const std::string& name) { return std::string(FRAMEGRAPH_TEST_DATA_DIR) + "/" + name; }

// Compares a reply with its expected form: same keys in the same order, same strings and
// booleans, numbers within 1e-9 (relative above 1). An expected string ending in '*' matches any
// string with that prefix (used for texts the rotation and graph libraries own).
void ExpectMatches(const Json& got, const Json& want, const std::string& where) {
  if (want.is_number()) {
    ASSERT_TRUE(got.is_number()) << where << ": expected a number, got " << got.dump();
    const double g = got.get<double>();
    const double w = want.get<double>();
    EXPECT_LE(std::abs(g - w), 1e-9 * std::max(1.0, std::abs(w))) << where << ": " << g << " vs " << w;
    return;
  }
  if (want.is_string()) {
    ASSERT_TRUE(got.is_string()) << where << ": expected a string, got " << got.dump();
    const std::string w = want.get<std::string>();
    const std::string g = got.get<std::string>();
    if (!w.empty() && w.back() == '*') {
      EXPECT_THAT(g, StartsWith(w.substr(0, w.size() - 1))) << where;
    } else {
      EXPECT_EQ(g, w) << where;
    }
    return;
  }
  if (want.is_object()) {
    ASSERT_TRUE(got.is_object()) << where << ": expected an object, got " << got.dump();
    std::vector<std::string> got_keys;
    std::vector<std::string> want_keys;
    for (const auto& [k, v] : got.items()) got_keys.push_back(k);
    for (const auto& [k, v] : want.items()) want_keys.push_back(k);
    ASSERT_EQ(got_keys, want_keys) << where << ": " << got.dump();
    for (const auto& [k, v] : want.items()) ExpectMatches(got.at(k), v, where + "." + k);
    return;
  }
  if (want.is_array()) {
    ASSERT_TRUE(got.is_array()) << where << ": expected an array, got " << got.dump();
    ASSERT_EQ(got.size(), want.size()) << where << ": " << got.dump();
    for (std::size_t i = 0; i < want.size(); ++i) ExpectMatches(got[i], want[i], where + "[" + std::to_string(i) + "]");
    return;
  }
  EXPECT_EQ(got, want) << where;
}

TEST(CliBatchTest, Tf2ScenarioReplyForReply) {
  const RunResult r = RunCli("batch --local", DataPath("batch/tf2_semantics.in.jsonl"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::vector<std::string> in = Lines(ReadFile(DataPath("batch/tf2_semantics.in.jsonl")));
  const std::vector<std::string> want = Lines(ReadFile(DataPath("batch/tf2_semantics.expected.jsonl")));
  const std::vector<std::string> got = Lines(r.out);
  ASSERT_EQ(in.size(), want.size());
  // Exactly one reply per request line, blank and malformed lines included.
  ASSERT_EQ(got.size(), want.size()) << r.out;
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE("line " + std::to_string(i + 1) + ": " + in[i]);
    const Json g = Json::parse(got[i], nullptr, /*allow_exceptions=*/false);
    ASSERT_FALSE(g.is_discarded()) << "not JSON: " << got[i];
    ExpectMatches(g, Json::parse(want[i]), "reply");
  }
}

TEST(CliBatchTest, RepliesAreCompactSingleLines) {
  const RunResult r = RunCli("batch --local", DataPath("batch/tf2_semantics.in.jsonl"));
  // An id is echoed as the request spelled it (docs/batch.md), not re-serialised: it is compared
  // as text, and the rest of the line as JSON.
  const std::regex id_member(R"re(^\{"ok":(true|false),"id":("([^"\\]|\\.)*"|[-+0-9.eE]+))re");
  for (const std::string& line : Lines(r.out)) {
    EXPECT_THAT(line, StartsWith("{\"ok\":"));
    Json reply = Json::parse(line);
    std::string rest = line;
    if (reply.contains("id")) {
      std::smatch m;
      ASSERT_TRUE(std::regex_search(line, m, id_member)) << line;
      rest = "{\"ok\":" + m[1].str() + line.substr(static_cast<std::size_t>(m.length(0)));
      reply.erase("id");
    }
    // Compact: the line is exactly its own compact re-serialisation (no spaces, shortest doubles).
    EXPECT_EQ(reply.dump(), rest);
  }
}

// Reads one line from `fd`, waiting at most `timeout_ms` for each chunk. "" on timeout or EOF.
std::string ReadLineWithin(int fd, int timeout_ms) {
  std::string line;
  char c = 0;
  while (true) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return "";
    if (read(fd, &c, 1) != 1) return "";
    if (c == '\n') return line;
    line.push_back(c);
  }
}

TEST(CliBatchTest, EachReplyIsFlushedBeforeTheNextRequestArrives) {
  // Drive batch through pipes like an interactive client: send one request, and expect its reply
  // while stdin is still open.
  int to_child[2];
  int from_child[2];
  ASSERT_EQ(pipe(to_child), 0);
  ASSERT_EQ(pipe(from_child), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dup2(to_child[0], 0);
    dup2(from_child[1], 1);
    close(to_child[1]);
    close(from_child[0]);
    execl(FRAMEGRAPH_CLI, FRAMEGRAPH_CLI, "batch", "--local", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(to_child[0]);
  close(from_child[1]);
  const auto send = [&](const std::string& line) {
    const std::string data = line + "\n";
    return write(to_child[1], data.data(), data.size()) == static_cast<ssize_t>(data.size());
  };
  ASSERT_TRUE(send(R"({"op":"set","parent":"a","child":"b","stamp":1,"id":1})"));
  EXPECT_EQ(ReadLineWithin(from_child[0], 5000), R"({"ok":true,"id":1})");
  ASSERT_TRUE(send("not json"));
  EXPECT_THAT(ReadLineWithin(from_child[0], 5000), StartsWith(R"({"ok":false,"error":{"code":"PARSE")"));
  ASSERT_TRUE(send(R"({"op":"can_transform","target":"a","source":"b","time":1,"id":3})"));
  EXPECT_EQ(ReadLineWithin(from_child[0], 5000), R"({"ok":true,"id":3,"possible":true})");
  close(to_child[1]);
  EXPECT_EQ(ReadLineWithin(from_child[0], 5000), "");  // EOF: nothing more
  close(from_child[0]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(CliBatchTest, EmptyInputGivesNoOutput) {
  const RunResult r = RunCli("batch --local");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "");
}

// batch without --local talks to framegraphd: tests/integration/cli/batch_test.sh covers it
// (no service: exit 1; with one: the same replies as --local).

TEST(CliBatchTest, CacheTimeMustBePositive) {
  EXPECT_EQ(RunCli("batch --local --cache-time 0").exit_code, 2);
  EXPECT_EQ(RunCli("batch --local --cache-time abc").exit_code, 2);
  EXPECT_EQ(RunCli("batch --local --cache-time 2.5").exit_code, 0);
}

TEST(CliBatchTest, CacheTimeIsHonoured) {
  // With 1 s of history, a stamp 2 s older than the newest is TF_OLD_DATA.
  const std::string path = ::testing::TempDir() + "/framegraph_cache_time." + std::to_string(getpid()) + ".jsonl";
  std::ofstream(path) << R"({"op":"set","parent":"a","child":"b","stamp":10})" "\n"
                      << R"({"op":"set","parent":"a","child":"b","stamp":8})" "\n";
  const std::vector<std::string> short_cache = Lines(RunCli("batch --local --cache-time 1", path).out);
  ASSERT_EQ(short_cache.size(), 2u);
  EXPECT_EQ(short_cache[0], R"({"ok":true})");
  EXPECT_THAT(short_cache[1], HasSubstr(R"("code":"INVALID_ARGUMENT")"));
  const std::vector<std::string> default_cache = Lines(RunCli("batch --local", path).out);
  ASSERT_EQ(default_cache.size(), 2u);
  EXPECT_EQ(default_cache[1], R"({"ok":true})");
}

// ------------------------------------------------------------------------------- convert

// The numbers in a line of text, in order.
std::vector<double> Numbers(const std::string& text) {
  static const std::regex kNumber(R"([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)");
  std::vector<double> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kNumber); it != std::sregex_iterator(); ++it) {
    out.push_back(std::stod(it->str()));
  }
  return out;
}

void ExpectNumbers(const std::string& text, const std::vector<double>& want, double tol = 1e-11) {
  const std::vector<double> got = Numbers(text);
  ASSERT_EQ(got.size(), want.size()) << text;
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], tol) << text;
}

TEST(CliConvertTest, RpyToQuaternion) {
  const RunResult r = RunCli("convert --from rpy 0.1 0.2 0.3 --to quaternion");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], StartsWith("quaternion (w, x, y, z): ["));
  ExpectNumbers(lines[0].substr(lines[0].find(':')),
                {0.9833474432563558, 0.034270798550482096, 0.10602051106179562, 0.1435721750273919});
}

TEST(CliConvertTest, ExactPrintsRoundTripDigits) {
  const RunResult r = RunCli("convert --from rotation_vector 0 0 0.1 --to rotation_vector --exact");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, StartsWith("rotation_vector (rad): [0, 0, 0.1"));
}

TEST(CliConvertTest, AllPrintsTheMatrixAndEveryRepresentation) {
  const RunResult r = RunCli("convert --from rpy 0.1 0.2 0.3 --to all");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 9u) << r.out;  // matrix label + 3 rows + 5 one-line representations
  EXPECT_EQ(lines[0], "matrix (rows):");
  // R = Rz(0.3)·Ry(0.2)·Rx(0.1), first row: (cy·cp, cy·sp·sr − sy·cr, cy·sp·cr + sy·sr).
  const double cr = std::cos(0.1), sr = std::sin(0.1), cp = std::cos(0.2), sp = std::sin(0.2), cy = std::cos(0.3),
               sy = std::sin(0.3);
  ExpectNumbers(lines[1], {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr});
  ExpectNumbers(lines[3], {-sp, cp * sr, cp * cr});
  EXPECT_THAT(lines[4], StartsWith("quaternion (w, x, y, z): "));
  EXPECT_THAT(lines[5], StartsWith("euler ZYX (rad): "));
  ExpectNumbers(lines[5].substr(lines[5].find(':')), {0.3, 0.2, 0.1});
  EXPECT_THAT(lines[6], StartsWith("rpy (rad): roll "));
  ExpectNumbers(lines[6], {0.1, 0.2, 0.3});
  EXPECT_THAT(lines[7], StartsWith("axis_angle: axis ["));
  EXPECT_THAT(lines[8], StartsWith("rotation_vector (rad): "));
}

TEST(CliConvertTest, DegreesApplyToInputAndOutput) {
  const RunResult r = RunCli("convert --from euler ZYX 90 90 0 --degrees --to euler");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "euler ZYX (deg): [90, 90, 0]   (gimbal lock: the third angle is set to 0)\n");
  const RunResult in_only = RunCli("convert --from rpy 90 0 0 --in-degrees --to axis_angle");
  ASSERT_EQ(in_only.exit_code, 0) << in_only.err;
  EXPECT_EQ(in_only.out, "axis_angle: axis [1, 0, 0], angle 1.57079632679 rad\n");
  const RunResult out_only = RunCli("convert --from rotation_vector 0 0 1.5707963267948966 --out-degrees --to rpy");
  ASSERT_EQ(out_only.exit_code, 0) << out_only.err;
  EXPECT_EQ(out_only.out, "rpy (deg): roll 0, pitch 0, yaw 90\n");
}

TEST(CliConvertTest, SequenceAndNegativeNumbers) {
  const RunResult r = RunCli("convert --from rpy -0.1 0.2 -0.3 --to euler --sequence xyz");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, StartsWith("euler xyz (rad): ["));
  ExpectNumbers(r.out.substr(r.out.find(':')), {-0.1, 0.2, -0.3});
}

TEST(CliConvertTest, EveryInputKind) {
  const std::vector<std::pair<std::string, std::vector<double>>> cases = {
      {"quaternion 0.7071067811865476 0 0 0.7071067811865476", {0, 0, 1, 90}},
      {"matrix 0 -1 0 1 0 0 0 0 1", {0, 0, 1, 90}},
      {"euler ZYX 90 0 0 --in-degrees", {0, 0, 1, 90}},
      {"rpy 0 0 1.5707963267948966", {0, 0, 1, 90}},
      {"axis_angle 0 0 5 90 --in-degrees", {0, 0, 1, 90}},
      {"rotation_vector 0 0 1.5707963267948966", {0, 0, 1, 90}},
  };
  for (const auto& [from, want] : cases) {
    const RunResult r = RunCli("convert --from " + from + " --to axis_angle --out-degrees");
    ASSERT_EQ(r.exit_code, 0) << from << ": " << r.err;
    EXPECT_THAT(r.out, StartsWith("axis_angle: axis ")) << from;
    ExpectNumbers(r.out, want, 1e-9);
  }
}

TEST(CliConvertTest, InvalidValuesExitOneWithTheErrorOnStderr) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--from quaternion 0 0 0 0", "framegraph convert: "},
      {"--from rpy 1 2", "--from rpy takes 3 values (ROLL PITCH YAW), got 2"},
      {"--from rpy a 0 0", "value 1 of --from rpy must be a number, got \"a\""},
      {"--from rpy nan 0 0", "must be finite"},
      {"--from rpy 1e999 0 0", "out of range"},
      {"--from quat 1 0 0 0", "unknown representation \"quat\""},
      {"--from euler ZZZ 0 0 0", "framegraph convert: "},
      {"--from euler 0 0 0", "framegraph convert: "},
      {"--from matrix -1 0 0 0 1 0 0 0 1", "framegraph convert: "},
      {"--from axis_angle 0 0 0 1", "framegraph convert: "},
      {"--from rpy 0 0 0 --to euler --sequence XYZW", "framegraph convert: "},
  };
  for (const auto& [args, message] : cases) {
    const RunResult r = RunCli("convert " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_THAT(r.err, HasSubstr(message)) << args;
    EXPECT_EQ(r.out, "") << args;
  }
}

// Issue 11 §6: `lookup --time nan` reported "got −633437444.85 s" from the server. A time the
// DDS wire cannot carry is a usage error naming the flag, before any DDS participant exists.
TEST(CliLookupTest, TimesTheWireCannotCarryAreUsageErrorsNamingTheFlag) {
  const std::string range = " must be a finite number of seconds in [0, 2147483648) (the DDS wire carries int32 seconds), got ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--time nan", "framegraph lookup: --time" + range + "nan"},
      {"--time inf", "framegraph lookup: --time" + range + "inf"},
      {"--time 1e300", "framegraph lookup: --time" + range + "1e+300"},
      {"--time 4294967297.25", "framegraph lookup: --time" + range + "4294967297.25"},
      {"--time 2147483648", "framegraph lookup: --time" + range + "2147483648"},
      {"--source-time nan --fixed w", "framegraph lookup: --source-time" + range + "nan"},
      {"--time -1", "framegraph lookup: --time" + range + "-1"},
      {"--time -inf", "framegraph lookup: --time" + range + "-inf"},
  };
  for (const auto& [args, message] : cases) {
    // A Cyclone config that cannot be read: should the check ever let a time through, the lookup
    // fails to join any DDS domain (exit 1) instead of starting a participant on one.
    const RunResult r = RunCli("lookup a b --timeout 0.1 --cyclone-config /nonexistent/framegraph.xml " + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr(message)) << args;
    EXPECT_EQ(r.out, "") << args;
  }
}

TEST(CliConvertTest, UsageErrorsExitTwo) {
  for (const char* args : {"convert", "convert --from", "convert --from rpy 0 0 0 --to rpz", "convert --bogus",
                           "frobnicate", ""}) {
    const RunResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.err, "") << args;
    EXPECT_EQ(r.out, "") << args;
  }
}

TEST(CliHelpTest, EverySubcommandHasHelp) {
  for (const char* args : {"--help", "batch --help", "convert --help"}) {
    const RunResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_THAT(r.out, HasSubstr("Usage: framegraph")) << args;
  }
  EXPECT_THAT(RunCli("convert --help").out, HasSubstr("--degrees"));
  EXPECT_THAT(RunCli("batch --help").out, HasSubstr("--local"));
}

}  // namespace
}  // namespace framegraph::cli
