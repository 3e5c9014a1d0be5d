// RunDot: Graphviz's dot as a bounded child process. A real dot draws; a missing, failing, slow
// or runaway one gives its error kind quickly, and no child is left behind.
#include "framegraph/server/graphviz.h"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace framegraph::server {
namespace {

using Clock = std::chrono::steady_clock;

bool HaveDot() { return std::system("command -v dot >/dev/null 2>&1") == 0; }

/// A fresh directory for fake dot programs.
std::string TempDir() {
  std::string pattern = ::testing::TempDir() + "framegraph-graphviz-XXXXXX";
  const char* dir = ::mkdtemp(pattern.data());
  return dir != nullptr ? dir : "";
}

/// Writes an executable shell script and returns its path.
std::string Script(const std::string& dir, const std::string& name, const std::string& body) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  ::chmod(path.c_str(), 0755);
  return path;
}

/// Running (not gone, not a zombie waiting for whoever reaps orphans here).
bool ProcessExists(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const std::size_t close = line.rfind(')');  // "pid (comm) S ...": comm may hold spaces
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z' && line[close + 2] != 'X';
}

pid_t ReadPid(const std::string& path) {
  std::ifstream in(path);
  pid_t pid = 0;
  in >> pid;
  return pid;
}

TEST(GraphvizTest, DotQuoteEscapesQuotesAndBackslashes) {
  EXPECT_EQ(DotQuote("base_link"), "\"base_link\"");
  EXPECT_EQ(DotQuote(R"(a"b\c)"), R"("a\"b\\c")");
}

TEST(GraphvizTest, RealDotDrawsSvg) {
  if (!HaveDot()) GTEST_SKIP() << "Graphviz's dot is not installed (scripts/setup.sh installs graphviz)";
  const SvgOrError r = RunDot("digraph { map -> odom; odom -> base_link; }", DotOptions{});
  ASSERT_TRUE(std::holds_alternative<std::string>(r)) << std::get<RenderError>(r).message;
  const std::string& svg = std::get<std::string>(r);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u) << "the XML prolog is stripped";
  EXPECT_NE(svg.find("<title>base_link</title>"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

TEST(GraphvizTest, BadInputIsAFailureWithDotsMessage) {
  if (!HaveDot()) GTEST_SKIP() << "Graphviz's dot is not installed";
  const SvgOrError r = RunDot("digraph { a -> ", DotOptions{});
  ASSERT_TRUE(std::holds_alternative<RenderError>(r));
  EXPECT_EQ(std::get<RenderError>(r).kind, RenderError::Kind::kFailed);
  EXPECT_NE(std::get<RenderError>(r).message.find("syntax error"), std::string::npos) << std::get<RenderError>(r).message;
}

TEST(GraphvizTest, MissingDotIsUnavailable) {
  DotOptions o;
  o.command = "/nonexistent/dot";
  const SvgOrError r = RunDot("digraph {}", o);
  ASSERT_TRUE(std::holds_alternative<RenderError>(r));
  EXPECT_EQ(std::get<RenderError>(r).kind, RenderError::Kind::kUnavailable);
  EXPECT_NE(std::get<RenderError>(r).message.find("/nonexistent/dot"), std::string::npos);
}

TEST(GraphvizTest, SlowDotIsKilledAtTheTimeoutWithItsChildren) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  // The script's own pid and a grandchild's: both must be gone once RunDot returns.
  DotOptions o;
  o.command = Script(dir, "slow-dot", "echo $$ > " + dir + "/pid\nsleep 30 &\necho $! > " + dir +
                                          "/child\nwait");
  o.timeout = std::chrono::milliseconds(300);
  const auto t0 = Clock::now();
  const SvgOrError r = RunDot("digraph {}", o);
  const auto took = Clock::now() - t0;
  ASSERT_TRUE(std::holds_alternative<RenderError>(r));
  EXPECT_EQ(std::get<RenderError>(r).kind, RenderError::Kind::kTimeout) << std::get<RenderError>(r).message;
  EXPECT_LT(took, std::chrono::seconds(3));
  const pid_t pid = ReadPid(dir + "/pid");
  const pid_t child = ReadPid(dir + "/child");
  ASSERT_GT(pid, 0);
  ASSERT_GT(child, 0);
  EXPECT_FALSE(ProcessExists(pid)) << "dot was not reaped";
  // The grandchild is killed with the group (the signal may take a moment to land).
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (ProcessExists(child) && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(ProcessExists(child)) << "dot's own child survived";
}

TEST(GraphvizTest, RunawayOutputIsCut) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  DotOptions o;
  o.command = Script(dir, "chatty-dot", "exec yes '<svg>'");
  o.max_output_bytes = 64 * 1024;
  const SvgOrError r = RunDot("digraph {}", o);
  ASSERT_TRUE(std::holds_alternative<RenderError>(r));
  EXPECT_EQ(std::get<RenderError>(r).kind, RenderError::Kind::kTooLarge);
}

TEST(GraphvizTest, ANonZeroExitIsAFailure) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  DotOptions o;
  o.command = Script(dir, "sad-dot", "cat >/dev/null; echo 'no fonts today' >&2; exit 3");
  const SvgOrError r = RunDot("digraph {}", o);
  ASSERT_TRUE(std::holds_alternative<RenderError>(r));
  EXPECT_EQ(std::get<RenderError>(r).kind, RenderError::Kind::kFailed);
  EXPECT_NE(std::get<RenderError>(r).message.find("exited 3: no fonts today"), std::string::npos)
      << std::get<RenderError>(r).message;
}

TEST(GraphvizTest, TheChildReadsItsInputAndSeesNoBlockedSignals) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  // A fake dot that echoes its input inside an <svg> and reports its blocked-signal mask.
  DotOptions o;
  o.command = Script(dir, "echo-dot", "printf '<svg>'; cat; grep SigBlk /proc/self/status; printf '</svg>'");
  sigset_t block;
  sigemptyset(&block);
  sigaddset(&block, SIGTERM);
  sigset_t before;
  pthread_sigmask(SIG_BLOCK, &block, &before);  // as framegraphd's threads have it
  const SvgOrError r = RunDot("digraph { x; }", o);
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  ASSERT_TRUE(std::holds_alternative<std::string>(r)) << std::get<RenderError>(r).message;
  const std::string& out = std::get<std::string>(r);
  EXPECT_NE(out.find("digraph { x; }"), std::string::npos);
  EXPECT_NE(out.find("SigBlk:\t0000000000000000"), std::string::npos) << out;
}

TEST(GraphvizTest, RendererRunsDotOncePerText) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  DotOptions o;
  o.command = Script(dir, "count-dot", "echo run >> " + dir + "/runs; printf '<svg>'; cat; printf '</svg>'");
  SvgRenderer renderer(o);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(std::holds_alternative<std::string>(renderer.Render("digraph { a; }")));
  EXPECT_EQ(renderer.runs(), 1u);
  ASSERT_TRUE(std::holds_alternative<std::string>(renderer.Render("digraph { b; }")));
  EXPECT_EQ(renderer.runs(), 2u);
  EXPECT_NE(std::get<std::string>(renderer.Render("digraph { b; }")).find("digraph { b; }"), std::string::npos);
  EXPECT_EQ(renderer.runs(), 2u);
}

TEST(GraphvizTest, RendererRetriesAFailureOnlyAfterAWhile) {
  DotOptions o;
  o.command = "/nonexistent/dot";
  SvgRenderer renderer(o, std::chrono::milliseconds(200));
  EXPECT_TRUE(std::holds_alternative<RenderError>(renderer.Render("digraph {}")));
  EXPECT_TRUE(std::holds_alternative<RenderError>(renderer.Render("digraph {}")));
  EXPECT_EQ(renderer.runs(), 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  EXPECT_TRUE(std::holds_alternative<RenderError>(renderer.Render("digraph {}")));
  EXPECT_EQ(renderer.runs(), 2u);
}

}  // namespace
}  // namespace framegraph::server
