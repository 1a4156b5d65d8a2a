/// @file test_atomic_file.cpp  Tests of io/atomic_file.h: whole or absent, on success, failure, destruction and signals.
#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace voxnoise::io;

namespace {

struct Dir {
    fs::path path;
    Dir()
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        path = fs::temp_directory_path() / ("vn_atomic_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~Dir()
    {
        std::error_code ec;
        fs::permissions(path, fs::perms::owner_all, ec);
        fs::remove_all(path, ec);
    }
    std::string operator/(const std::string& n) const { return (path / n).string(); }
    /// Every name in the folder.
    std::vector<std::string> names() const
    {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(path)) out.push_back(e.path().filename().string());
        return out;
    }
};

std::string slurp(const std::string& f)
{
    std::ifstream s(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
}

/// Runs @a body in a child process and returns its wait status.
template <class F>
int inChild(F body)
{
    const pid_t pid = ::fork();
    if (pid == 0) {
        body();
        ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
}

}  // namespace

TEST(AtomicFile, CommitWritesTheWholeFileAndLeavesNoTemporary)
{
    Dir d;
    {
        AtomicFile f(d / "a.txt");
        EXPECT_TRUE(fs::exists(f.tempPath()));
        EXPECT_FALSE(fs::exists(d / "a.txt"));  // nothing at the target before commit
        f.write("hello ");
        f.write(std::string(100000, 'x'));
        EXPECT_EQ(f.size(), 100006u);
        f.commit();
    }
    EXPECT_EQ(slurp(d / "a.txt"), "hello " + std::string(100000, 'x'));
    EXPECT_EQ(d.names(), std::vector<std::string>{"a.txt"});
}

// A scratch file's bytes appended (in the middle of staged writes, direct or not, and after a
// prepend): the file holds every byte in order, and the scratch file leaves no name in the folder.
TEST(AtomicFile, AppendedScratchFilesLandInOrderAndLeaveNothing)
{
    Dir d;
    for (const bool direct : {false, true}) {
        SCOPED_TRACE(direct);
        std::string part(3 << 20, 'a'), want;
        for (size_t i = 0; i < part.size(); ++i) part[i] = char('a' + i % 23);
        {
            ScratchFile one(d / "a.bin"), two(d / "a.bin");
            one.write(part.data(), part.size());
            two.write("second", 6);
            EXPECT_EQ(one.size(), part.size());
            AtomicFile f(d / "a.bin");
            const bool prepends = f.enablePrepend();
            if (direct) f.preferDirectWrites();
            f.write(std::string(5 << 20, 'x'));
            if (prepends) f.prepend(std::string(4096, 'h').data(), 4096);
            f.append(one);
            f.write("-");
            f.append(two);
            EXPECT_EQ(f.size(), (prepends ? 4096u : 0u) + (5u << 20) + part.size() + 7u);
            f.commit();
            want = (prepends ? std::string(4096, 'h') : std::string()) + std::string(5 << 20, 'x') + part + "-second";
        }
        EXPECT_TRUE(slurp(d / "a.bin") == want) << "the content differs";
        EXPECT_EQ(d.names(), std::vector<std::string>{"a.bin"});
    }
    EXPECT_THROW(ScratchFile(d / "missing/a.bin"), IoError);
}

TEST(AtomicFile, ReplacesAnOldFileOnlyAtCommit)
{
    Dir d;
    writeFileAtomically(d / "a.txt", "old");
    {
        AtomicFile f(d / "a.txt");
        f.write("new content");
        EXPECT_EQ(slurp(d / "a.txt"), "old");
        f.commit();
    }
    EXPECT_EQ(slurp(d / "a.txt"), "new content");
}

TEST(AtomicFile, DestructionWithoutCommitRemovesTheTemporaryAndKeepsTheOldFile)
{
    Dir d;
    writeFileAtomically(d / "a.txt", "old");
    {
        AtomicFile f(d / "a.txt");
        f.write("half of it");
    }
    EXPECT_EQ(slurp(d / "a.txt"), "old");
    EXPECT_EQ(d.names(), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, AnEmptyFileIsRefusedUnlessAllowed)
{
    Dir d;
    {
        AtomicFile f(d / "empty");
        EXPECT_THROW(f.commit(), IoError);
    }
    EXPECT_TRUE(d.names().empty());
    AtomicFile g(d / "empty");
    g.commit(/*allowEmpty=*/true);
    EXPECT_TRUE(fs::exists(d / "empty"));
    EXPECT_EQ(fs::file_size(d / "empty"), 0u);
}

TEST(AtomicFile, KeepExtensionEndsTheTemporaryInTheTargetsExtension)
{
    Dir d;
    AtomicFile f(d / "map.exr", /*keepExtension=*/true);
    EXPECT_EQ(fs::path(f.tempPath()).extension(), ".exr");
    EXPECT_EQ(fs::path(f.tempPath()).parent_path(), d.path);
    std::ofstream(f.tempPath(), std::ios::binary) << "bytes a library wrote by name";
    f.commit();
    EXPECT_EQ(slurp(d / "map.exr"), "bytes a library wrote by name");
    EXPECT_EQ(d.names(), std::vector<std::string>{"map.exr"});
}

TEST(AtomicFile, AMissingFolderNamesTheFileAndTheCause)
{
    Dir d;
    try {
        AtomicFile f(d / "no/such/folder/a.txt");
        FAIL() << "no exception";
    } catch (const IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("a.txt"), std::string::npos) << m;
        EXPECT_NE(m.find("No such file or directory (the folder does not exist"), std::string::npos) << m;
    }
    EXPECT_THROW(AtomicFile(d.path.string()), InputError);  // a folder is not a file name
    EXPECT_THROW(AtomicFile(""), InputError);
}

/// Bytes that differ at every offset (so a block written twice or out of place shows).
std::string patterned(size_t n)
{
    std::string s(n, '\0');
    uint32_t x = 12345;
    for (size_t i = 0; i < n; ++i) {
        x = x * 1664525u + 1013904223u;
        s[i] = char(x >> 24);
    }
    return s;
}

/// In a child: RLIMIT_FSIZE @a limit, SIGXFSZ ignored, so write(2) fails with EFBIG after a short
/// write; @a bytes written (@a direct: with preferDirectWrites).  The child's exit: 0 when the
/// error names the file and the cause, 10 when nothing failed, 11 when the message lacks either.
int writePastTheSizeLimit(const std::string& target, rlim_t limit, const std::string& bytes, bool direct)
{
    return inChild([&] {
        struct rlimit rl = {limit, limit};
        ::setrlimit(RLIMIT_FSIZE, &rl);
        std::signal(SIGXFSZ, SIG_IGN);
        try {
            AtomicFile f(target);
            if (direct) f.preferDirectWrites();
            f.write(bytes);
            f.commit();
            ::_exit(10);
        } catch (const IoError& e) {
            const std::string m = e.what();
            ::_exit(m.find("big.bin") != std::string::npos && m.find("File too large (the file size limit") != std::string::npos ? 0 : 11);
        }
    });
}

TEST(AtomicFile, TheFileSizeLimitFailsTheWriteWithEfbigAndLeavesNothing)
{
    Dir d;
    const int status = writePastTheSizeLimit(d / "big.bin", 4096, std::string(100000, 'x'), false);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "10: the write did not fail; 11: the message lacks the file or the cause";
    EXPECT_TRUE(d.names().empty());
}

TEST(AtomicFile, DirectWritesGiveTheSameFileInPiecesOfAnySize)
{
    // Two whole 4 MiB blocks and a tail, in pieces that cross the block edges unaligned; also a
    // file shorter than one block (all tail) and an empty one.  Where the file system refuses
    // O_DIRECT, preferDirectWrites is false and the same bytes must come out.
    Dir d;
    for (const size_t total : {size_t(2 * (4u << 20) + 123457), size_t(5000), size_t(0)}) {
        const std::string want = patterned(total);
        const std::string target = d / ("f" + std::to_string(total));
        {
            AtomicFile f(target);
            const bool direct = f.preferDirectWrites();
            std::cout << "  " << total << " bytes, direct writes: " << (direct ? "yes" : "no (not on this file system)") << "\n";
            EXPECT_FALSE(f.preferDirectWrites() != direct);  // a second call changes nothing
            EXPECT_TRUE(f.gathers());                          // staged, direct or not
            size_t at = 0, piece = 1;
            while (at < total) {
                const size_t k = std::min(piece, total - at);
                f.write(want.data() + at, k);
                at += k;
                piece = piece * 3 + 7;  // 1, 10, 37, ... up to MiBs
            }
            EXPECT_EQ(f.size(), total);
            f.commit(/*allowEmpty=*/true);
        }
        EXPECT_EQ(fs::file_size(target), total);
        EXPECT_TRUE(slurp(target) == want) << total << " bytes: the content differs";
    }
    auto names = d.names();
    EXPECT_EQ(names.size(), 3u);  // no temporary left
}

TEST(AtomicFile, DirectWritesAfterTheFirstWriteAreRefused)
{
    Dir d;
    AtomicFile f(d / "a.bin");
    f.write("x");
    EXPECT_FALSE(f.preferDirectWrites());
    EXPECT_FALSE(f.gathers());
    f.write("y");
    f.commit();
    EXPECT_EQ(slurp(d / "a.bin"), "xy");
}

TEST(AtomicFile, TheFileSizeLimitFailsADirectWriteWithEfbigAndLeavesNothing)
{
    Dir d;
    // With direct writes: the limit (64 KiB) falls inside the first 4 MiB block.
    const int status = writePastTheSizeLimit(d / "big.bin", 65536, patterned(9u << 20), true);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "10: the write did not fail; 11: the message lacks the file or the cause";
    EXPECT_TRUE(d.names().empty());
}

TEST(AtomicFile, PrependPutsWholeBlocksBeforeTheWrittenBytes)
{
    // A streamed .vdb: the body first (direct writes, pieces of any size), the head at the end.
    // Where the file system inserts blocks (ext4, XFS) the file is head + body; elsewhere
    // (tmpfs) enablePrepend is false and prepend refuses.
    // A head of 3 blocks, and one of over two 4 MiB stages.
    Dir d;
    for (const size_t body : {size_t(2 * (4u << 20) + 777), size_t(3000), size_t(0)})
    for (const size_t blocks : {size_t(3), size_t(2 * 1024 + 3)}) {
        const std::string head = patterned(blocks * AtomicFile::kPrependBlock + 7).substr(7), rest = patterned(body + 1).substr(1);
        const std::string target = d / ("p" + std::to_string(body) + "_" + std::to_string(blocks));
        {
            AtomicFile f(target);
            const bool can = f.enablePrepend();
            std::cout << "  " << body << " bytes: prepend " << (can ? "yes" : "no (not on this file system)") << "\n";
            if (!can) {
                EXPECT_THROW(f.prepend(head.data(), head.size()), std::logic_error);
                continue;
            }
            f.preferDirectWrites();
            for (size_t at = 0, piece = 5; at < body; piece = piece * 5 + 3) {
                const size_t k = std::min(piece, body - at);
                f.write(rest.data() + at, k);
                at += k;
            }
            EXPECT_THROW(f.prepend(head.data(), 100), std::logic_error);  // not whole blocks
            f.prepend(head.data(), head.size());
            EXPECT_EQ(f.size(), head.size() + body);
            f.commit();
        }
        EXPECT_TRUE(slurp(target) == head + rest) << body << " bytes, head of " << blocks << " blocks: the content differs";
    }
    for (const std::string& n : d.names()) EXPECT_EQ(n.find(".tmp-"), std::string::npos) << n;
    // tmpfs has no FALLOC_FL_INSERT_RANGE: the probe says no and leaves the file empty.
    if (fs::is_directory("/dev/shm")) {
        const std::string shm = "/dev/shm/vn_prepend_" + std::to_string(::getpid()) + ".bin";
        {
            AtomicFile f(shm);
            EXPECT_FALSE(f.enablePrepend());
            f.write("abc");
            f.commit();
        }
        EXPECT_EQ(slurp(shm), "abc");
        fs::remove(shm);
    }
}

TEST(AtomicFile, TheFileSizeLimitFailsAPrependWithEfbigAndLeavesNothing)
{
    // The body fits under the limit, body + head does not: the prepend fails as a write would.
    Dir d;
    const std::string body = patterned(50000), head = patterned(4 * AtomicFile::kPrependBlock);
    const int status = inChild([&] {
        struct rlimit rl = {65536, 65536};
        ::setrlimit(RLIMIT_FSIZE, &rl);
        std::signal(SIGXFSZ, SIG_IGN);
        try {
            AtomicFile f(d / "big.bin");
            if (!f.enablePrepend()) ::_exit(12);
            f.write(body);
            f.prepend(head.data(), head.size());
            f.commit();
            ::_exit(10);
        } catch (const IoError& e) {
            const std::string m = e.what();
            ::_exit(m.find("big.bin") != std::string::npos && m.find("File too large (the file size limit") != std::string::npos ? 0 : 11);
        }
    });
    ASSERT_TRUE(WIFEXITED(status));
    if (WEXITSTATUS(status) == 12) {
        std::cout << "  no prepend on this file system: the limit is a write's, checked elsewhere\n";
    } else {
        EXPECT_EQ(WEXITSTATUS(status), 0) << "10: the prepend did not fail; 11: the message lacks the file or the cause";
    }
    EXPECT_TRUE(d.names().empty());
}

TEST(AtomicFile, SigtermDuringAWriteRemovesTheTemporary)
{
    Dir d;
    const std::string target = d / "frame.vdb";
    const int status = inChild([&] {
        installInterruptCleanup();
        AtomicFile f(target);
        f.write(std::string(50000, 'x'));
        ::raise(SIGTERM);  // the handler removes the temporary and exits 128 + 15
        ::_exit(3);
    });
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
    EXPECT_TRUE(d.names().empty());
}

TEST(AtomicFile, TheFirstAtomicFileInstallsTheSignalCleanupButKeepsAnIgnoredSignalIgnored)
{
    // In a fresh process (this executable, this test only): earlier tests here installed the
    // handlers already.  VN_FRESH_TARGET tells the fresh process that it is the child.
    if (const char* target = std::getenv("VN_FRESH_TARGET")) {
        std::signal(SIGHUP, SIG_IGN);  // as nohup leaves it
        AtomicFile f(target);
        f.write("x");
        ::raise(SIGHUP);  // still ignored: the run goes on
        ::raise(SIGINT);  // the cleanup handler the AtomicFile installed: removes the temporary, exits 130
        ::_exit(3);
    }
    Dir d;
    const std::string target = d / "x";
    const int status = inChild([&] {
        ::setenv("VN_FRESH_TARGET", target.c_str(), 1);
        ::execl("/proc/self/exe", "test_atomic_file",
                "--gtest_filter=AtomicFile.TheFirstAtomicFileInstallsTheSignalCleanupButKeepsAnIgnoredSignalIgnored",
                static_cast<char*>(nullptr));
        ::_exit(4);
    });
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + SIGINT) << "3: SIGINT had no handler; 4: exec failed; 129: SIGHUP was taken over";
    EXPECT_TRUE(d.names().empty());
}

TEST(AtomicFile, RemoveStaleTemporariesRemovesOnlyThatFilesLeftovers)
{
    Dir d;
    std::ofstream(d / ".a.vdb.tmp-12345") << "x";
    std::ofstream(d / ".a.vdb.tmp-999.vdb") << "x";
    std::ofstream(d / ".b.vdb.tmp-12345") << "x";
    std::ofstream(d / "a.vdb") << "x";
    EXPECT_EQ(removeStaleTemporaries(d / "a.vdb"), 2);
    auto names = d.names();
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{".b.vdb.tmp-12345", "a.vdb"}));
}

TEST(AtomicFile, ErrnoTextExplainsTheCausesUsersMeet)
{
    EXPECT_NE(errnoText(EFBIG).find("ulimit -f"), std::string::npos);
    EXPECT_NE(errnoText(ENOSPC).find("disk is full"), std::string::npos);
    EXPECT_NE(errnoText(EACCES).find("permission"), std::string::npos);
    EXPECT_EQ(fileMessage("f.txt", "cannot write", EROFS).rfind("'f.txt': cannot write: ", 0), 0u);
}
