// The stages chained through stdin/stdout with '-', as users run them in shell
// pipelines: the same results as file by file, only data on stdout, and the
// documented behaviour when a stage fails or a terminal is in the way.

#include <fcntl.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string Tool(const std::string& name) { return test::ToolPath(name); }

class PipelineTest : public ::testing::Test {
 protected:
  // One short trial of the default studio: frames, the rig and the subject.
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const test::CommandResult r = test::RunCommand(
        Tool("mc-synth") + " -q --duration-s 0.5 --seed 5 --frames-out " + File("t.frames.h5"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string File(const std::string& name) { return dir_->File(name); }

  // Runs `script` with bash -o pipefail in the trial's directory.
  static test::CommandResult Bash(const std::string& script) {
    const std::string path = File("script.sh");
    test::WriteTextFile(path, "set -o pipefail\ncd " + dir_->path().string() + "\n" + script);
    return test::RunCommand("bash " + path);
  }

  static inline test::TempDir* dir_ = nullptr;
};

std::string Stages() {
  const std::string bin = std::filesystem::path(Tool("mc-synth")).parent_path().string() + "/";
  const std::string models = (test::SourceDir() / "models").string();
  // The rig and subject the trial was made with, as a user would give them.
  return "b=" + bin + "\nln -sf " + models + "/studio10.yaml studio.yaml\nln -sf " + models +
         "/human41.yaml subject.yaml\n";
}

bool SameData(const std::string& a, const std::string& b, std::string* report) {
  const test::CommandResult r =
      test::RunCommand(std::string("/usr/bin/python3 ") + MC_SAME_DATA_SCRIPT + " " + a + " " + b);
  *report = r.out + r.err;
  return r.exit_code == 0;
}

TEST_F(PipelineTest, GivesTheSameBvhAsFileByFile) {
  const test::CommandResult files =
      Bash(Stages() +
           "$b/mc-centroid -q t.frames.h5 -o f.c2d.h5\n"
           "$b/mc-triangulate -q --calibration studio.yaml f.c2d.h5 -o f.points.h5\n"
           "$b/mc-label -q --model subject.yaml f.points.h5 -o f.labels.h5\n"
           "$b/mc-solve -q f.labels.h5 -o f.pose.h5\n"
           "$b/mc-export -q --to bvh f.pose.h5 -o f.bvh\n");
  ASSERT_EQ(files.exit_code, 0) << files.err;
  const test::CommandResult piped =
      Bash(Stages() +
           "$b/mc-centroid -q t.frames.h5 -o - | $b/mc-triangulate -q --calibration studio.yaml - "
           "-o - \\\n"
           "  | $b/mc-label -q --model subject.yaml - -o - | $b/mc-solve -q - -o - \\\n"
           "  | $b/mc-export -q --to bvh - -o p.bvh\n");
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  const std::string bvh = ReadBytes(File("f.bvh"));
  ASSERT_GT(bvh.size(), 1000u);
  EXPECT_EQ(bvh, ReadBytes(File("p.bvh")));
}

TEST_F(PipelineTest, StageFileThroughStdoutHoldsTheSameDataAsAFile) {
  const test::CommandResult r =
      Bash(Stages() +
           "$b/mc-centroid -q t.frames.h5 -o c.c2d.h5\n"
           "$b/mc-triangulate -q --calibration studio.yaml c.c2d.h5 -o c.points.h5\n"
           "$b/mc-triangulate -q --calibration studio.yaml - -o - "
           "< c.c2d.h5 > p.points.h5\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string report;
  EXPECT_TRUE(SameData(File("c.points.h5"), File("p.points.h5"), &report)) << report;
}

TEST_F(PipelineTest, VerboseLogsStayOnStderr) {
  const test::CommandResult r = Bash(Stages() +
                                     "$b/mc-centroid -q t.frames.h5 -o v.c2d.h5\n"
                                     "$b/mc-triangulate -v --calibration studio.yaml v.c2d.h5 -o - "
                                     "> v.points.h5 2> v.log\n"
                                     "$b/mc-triangulate -q --calibration studio.yaml v.c2d.h5 "
                                     "-o w.points.h5\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(ReadBytes(File("v.log")).empty()) << "-v printed nothing on stderr";
  std::string report;
  EXPECT_TRUE(SameData(File("w.points.h5"), File("v.points.h5"), &report))
      << "stdout with -v is not just the data: " << report;
  // Text exports too: nothing but the BVH on stdout.
  const test::CommandResult bvh = Bash(Stages() +
                                       "$b/mc-synth -q --duration-s 0.2 --pose-out s.pose.h5\n"
                                       "$b/mc-export -v --to bvh s.pose.h5 -o - > s1.bvh\n"
                                       "$b/mc-export -q s.pose.h5 -o s2.bvh\n");
  ASSERT_EQ(bvh.exit_code, 0) << bvh.err;
  EXPECT_EQ(ReadBytes(File("s1.bvh")), ReadBytes(File("s2.bvh")));
}

TEST_F(PipelineTest, AFailingStageStopsThePipelineWithClearMessages) {
  const test::CommandResult r =
      Bash(Stages() +
           "$b/mc-centroid -q missing.frames.h5 -o - "
           "| $b/mc-triangulate -q --calibration studio.yaml - -o out.points.h5\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "missing.frames.h5");   // the first stage's own message
  EXPECT_CONTAINS(r.err, "stdin: empty input");  // then the next stage's
  EXPECT_FALSE(std::filesystem::exists(File("out.points.h5")));

  const test::CommandResult cut =
      Bash(Stages() +
           "$b/mc-centroid -q t.frames.h5 -o cut.c2d.h5\n"
           "head -c 3000 cut.c2d.h5 | $b/mc-triangulate -q --calibration "
           "studio.yaml - -o cut.points.h5\n");
  EXPECT_EQ(cut.exit_code, 1);
  EXPECT_CONTAINS(cut.err, "stdin: empty or truncated input");
  EXPECT_FALSE(std::filesystem::exists(File("cut.points.h5")));
}

TEST_F(PipelineTest, FramesThroughStdinOverTheLimitNamesTheLimit) {
  const test::CommandResult r =
      Bash(Stages() + "MC_STDIN_LIMIT_MB=1 $b/mc-centroid -q - -o x.c2d.h5 < t.frames.h5\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "more than 1 MiB");
  EXPECT_CONTAINS(r.err, "give the file's path instead of '-'");
  EXPECT_FALSE(std::filesystem::exists(File("x.c2d.h5")));
}

// Runs `argv` with stdin or stdout on a pseudo-terminal; returns the exit code
// and what the tool printed on stderr.
test::CommandResult RunOnTerminal(const std::vector<std::string>& argv, bool terminal_stdout) {
  int master = -1, slave = -1;
  EXPECT_EQ(openpty(&master, &slave, nullptr, nullptr, nullptr), 0);
  int err_pipe[2];
  EXPECT_EQ(pipe(err_pipe), 0);
  pid_t pid = fork();
  if (pid == 0) {
    dup2(slave, terminal_stdout ? STDOUT_FILENO : STDIN_FILENO);
    if (!terminal_stdout) {
      int null = open("/dev/null", O_WRONLY);
      dup2(null, STDOUT_FILENO);
    }
    dup2(err_pipe[1], STDERR_FILENO);
    close(master);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(slave);
  close(err_pipe[1]);
  test::CommandResult result;
  char buffer[4096];
  ssize_t n;
  while ((n = read(err_pipe[0], buffer, sizeof buffer)) > 0) result.err.append(buffer, n);
  close(err_pipe[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  close(master);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

TEST_F(PipelineTest, RefusesATerminalForBinaryData) {
  const test::CommandResult make = Bash(Stages() + "$b/mc-centroid -q t.frames.h5 -o tty.c2d.h5\n");
  ASSERT_EQ(make.exit_code, 0) << make.err;
  const test::CommandResult out = RunOnTerminal(
      {Tool("mc-triangulate"), "--calibration", File("studio.yaml"), File("tty.c2d.h5"), "-o", "-"},
      true);
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_CONTAINS(out.err, "stdout, which is a terminal");
  const test::CommandResult in =
      RunOnTerminal({Tool("mc-triangulate"), "--calibration", File("studio.yaml"), "-", "-o",
                     File("tty.points.h5")},
                    false);
  EXPECT_EQ(in.exit_code, 2);
  EXPECT_CONTAINS(in.err, "stdin, which is a terminal");
  EXPECT_FALSE(std::filesystem::exists(File("tty.points.h5")));
}

}  // namespace
}  // namespace mc
