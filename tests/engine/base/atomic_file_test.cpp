// AtomicFile: the target appears only complete; an abandoned or failed write leaves neither a
// partial target nor a temporary behind, and an existing target survives untouched.

#include "engine/base/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

#include "engine/base/errors.h"
#include "support/io_test_support.h"

namespace countershade::testing {
namespace {

using Entries = std::vector<std::string>;

TEST(AtomicFile, CommitMakesTheCompleteFileAndNothingElse) {
  ScratchDir dir;
  {
    AtomicFile file(dir / "out.wrl");
    EXPECT_EQ(file.temporary().parent_path(), dir.path());
    EXPECT_TRUE(file.temporary().filename().string().starts_with(".out.wrl.tmp-"));
    EXPECT_EQ(file.temporary().filename().string().size(), std::string(".out.wrl.tmp-").size() + 6);
    file.write("hello ");
    file.write(std::as_bytes(std::span("world", 5)));
    EXPECT_FALSE(std::filesystem::exists(dir / "out.wrl"));
    file.commit();
  }
  EXPECT_EQ(read_bytes(dir / "out.wrl"), "hello world");
  EXPECT_EQ(dir.entries(), Entries{"out.wrl"});
}

TEST(AtomicFile, AbandonedWriteLeavesNothingAndKeepsTheOldFile) {
  ScratchDir dir;
  {
    AtomicFile file(dir / "new.ply");
    file.write(std::string(3 << 20, 'x'));  // more than the buffer: some of it is on disk
    EXPECT_TRUE(std::filesystem::exists(file.temporary()));
  }
  EXPECT_TRUE(dir.entries().empty());

  write_file_atomically(dir / "kept.json", "old");
  {
    AtomicFile file(dir / "kept.json");
    file.write("new but unfinished");
  }
  EXPECT_EQ(read_bytes(dir / "kept.json"), "old");
  EXPECT_EQ(dir.entries(), Entries{"kept.json"});
}

TEST(AtomicFile, ReplacesAnExistingFileWhole) {
  ScratchDir dir;
  write_file_atomically(dir / "report.json", std::string(10000, 'a'));
  write_file_atomically(dir / "report.json", "{}");
  EXPECT_EQ(read_bytes(dir / "report.json"), "{}");
  EXPECT_EQ(dir.entries(), Entries{"report.json"});
}

TEST(AtomicFile, LargeWritesArriveInOrder) {
  ScratchDir dir;
  std::string expected;
  {
    AtomicFile file(dir / "big.bin");
    for (int i = 0; i < 300; ++i) {
      const std::string piece(static_cast<std::size_t>(i) * 97 + 1,
                              static_cast<char>('a' + i % 26));
      file.write(piece);
      expected += piece;
    }
    file.write(std::string(5 << 20, 'z'));
    expected += std::string(5 << 20, 'z');
    file.commit();
  }
  EXPECT_EQ(read_bytes(dir / "big.bin"), expected);
}

TEST(AtomicFile, MissingDirectoryIsAnIoErrorWithReasonAndPath) {
  ScratchDir dir;
  try {
    AtomicFile file(dir / "no" / "such" / "dir" / "out.wrl");
    FAIL();
  } catch (const IoError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
    EXPECT_NE(message.find("out.wrl"), std::string::npos) << message;
  }
  EXPECT_TRUE(dir.entries().empty());
}

/// Makes writes beyond `bytes` fail with EFBIG for the lifetime of the object.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = ::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit limited = old_;
    limited.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &limited);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    ::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  sighandler_t old_handler_;
};

TEST(AtomicFile, FailedWriteIsReportedAndLeavesNoHalfFile) {
  ScratchDir dir;
  write_file_atomically(dir / "scan.wrl", "previous result");
  {
    const FileSizeLimit limit(64 << 10);
    try {
      AtomicFile file(dir / "scan.wrl");
      for (int i = 0; i < 64; ++i) file.write(std::string(64 << 10, 'v'));
      file.commit();
      FAIL() << "the size limit did not bite";
    } catch (const IoError& error) {
      EXPECT_NE(std::string(error.what()).find("File too large"), std::string::npos)
          << error.what();
      EXPECT_NE(std::string(error.what()).find(".scan.wrl.tmp-"), std::string::npos)
          << error.what();
    }
  }
  EXPECT_EQ(read_bytes(dir / "scan.wrl"), "previous result");
  EXPECT_EQ(dir.entries(), Entries{"scan.wrl"});
}

TEST(AtomicFile, ConcurrentWritersOfOneTargetNeverMix) {
  ScratchDir dir;
  std::vector<std::thread> writers;
  for (char c : {'a', 'b', 'c', 'd'}) {
    writers.emplace_back([&dir, c] {
      for (int i = 0; i < 20; ++i)
        write_file_atomically(dir / "shared.txt", std::string(100000, c));
    });
  }
  for (auto& t : writers) t.join();
  const std::string final_contents = read_bytes(dir / "shared.txt");
  ASSERT_EQ(final_contents.size(), 100000u);
  EXPECT_EQ(final_contents, std::string(100000, final_contents[0]));
  EXPECT_EQ(dir.entries(), Entries{"shared.txt"});
}

// A process killed mid-write leaves its temporary (no destructor runs); a restart sweeps those
// and nothing else: not targets, not other hidden files, not look-alikes.
TEST(AtomicFile, StaleTemporariesOfAKilledWriterAreRemovedAndNothingElse) {
  ScratchDir dir;
  write_file_atomically(dir / "result.ply", "complete");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    AtomicFile file(dir / "result.wrl");
    file.write(std::string(3 << 20, 'w'));
    ::_exit(0);  // as a kill -9 would: no destructor, no cleanup
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_EQ(dir.entries().size(), 2u) << "the killed writer left its temporary";
  for (const char* name : {".hidden", "x.tmp-abcdef", ".y.tmp-abc", ".tmp-abcdef"}) {
    write_file_atomically(dir / name, "keep");
  }
  EXPECT_EQ(remove_stale_temporaries(dir.path()), 1u);
  auto left = dir.entries();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (Entries{".hidden", ".tmp-abcdef", ".y.tmp-abc", "result.ply", "x.tmp-abcdef"}));
  EXPECT_EQ(read_bytes(dir / "result.ply"), "complete");
  EXPECT_EQ(remove_stale_temporaries(dir / "missing"), 0u);
}

TEST(AtomicFile, UseAfterCommitIsAProgrammingError) {
  ScratchDir dir;
  AtomicFile file(dir / "x");
  file.commit();
  EXPECT_THROW(file.write("late"), std::logic_error);
  EXPECT_THROW(file.commit(), std::logic_error);
  EXPECT_EQ(read_bytes(dir / "x"), "");
}

}  // namespace
}  // namespace countershade::testing
