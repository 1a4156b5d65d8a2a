/// @file test_folder.cpp  io::MadeFolders (the folders a command makes, taken back when it fails) and io::FolderLock.
#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>
#include <voxnoise/io/folder_lock.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;
using voxnoise::io::IoError;
using voxnoise::io::FolderLock;
using voxnoise::io::MadeFolders;

namespace {

struct Scratch {
    fs::path dir = fs::temp_directory_path() / ("vn_folder_" + std::to_string(::getpid()));
    Scratch()
    {
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    ~Scratch() { fs::remove_all(dir); }
};

TEST(MadeFolders, MakesTheMissingFoldersAndTakesThemBackWhenNotKept)
{
    Scratch s;
    const std::string target = (s.dir / "a" / "b" / "c").string();
    {
        MadeFolders made(target);
        EXPECT_TRUE(fs::is_directory(target));
        ASSERT_EQ(made.made().size(), 3u);  // a, a/b, a/b/c; the scratch folder existed
        EXPECT_EQ(made.made().front(), (s.dir / "a").string());
    }
    EXPECT_FALSE(fs::exists(s.dir / "a")) << "a failed command left its empty folders";
    EXPECT_TRUE(fs::is_directory(s.dir)) << "a folder that existed before was removed";
}

TEST(MadeFolders, KeptFoldersStay)
{
    Scratch s;
    const std::string target = (s.dir / "x" / "y").string();
    {
        MadeFolders made(target);
        made.keep();
    }
    EXPECT_TRUE(fs::is_directory(target));
}

TEST(MadeFolders, AFolderThatHoldsAFileStaysWithItsParents)
{
    Scratch s;
    const fs::path target = s.dir / "out" / "frames";
    {
        MadeFolders made(target.string());
        std::ofstream(target / "cloud_0001.vdb") << "complete frame";
        fs::create_directories(target / "empty");
    }
    EXPECT_TRUE(fs::exists(target / "cloud_0001.vdb"));
    EXPECT_TRUE(fs::is_directory(target / "empty")) << "a folder it did not make was removed";
}

TEST(MadeFolders, AFileInTheWayIsAnIoErrorNamingItAndNothingMadeIsLeft)
{
    Scratch s;
    fs::create_directories(s.dir / "p");
    std::ofstream(s.dir / "p" / "blocker") << "x";
    // p/new1 and p/new1/new2 are made, then the path runs through the file p/blocker.
    const std::string path = (s.dir / "p" / "new1" / "new2").string() + "/../../blocker/z";
    try {
        MadeFolders made(path);
        ADD_FAILURE() << "no error for a path through a file";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("blocker"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(s.dir / "p" / "new1")) << "folders made before the failure were left";
    EXPECT_TRUE(fs::exists(s.dir / "p" / "blocker"));
}

TEST(MadeFolders, AnExistingFolderIsUsedAsItIs)
{
    Scratch s;
    MadeFolders made(s.dir.string());
    EXPECT_TRUE(made.made().empty());
}

TEST(FolderLock, OverlappingFramesOfOneSeriesClashOtherFramesAndSeriesShareTheFolder)
{
    Scratch s;
    FolderLock first(s.dir.string());
    ASSERT_TRUE(first.tryLock("cloud_####.vdb", 1, 48));
    EXPECT_EQ(first.path(), (s.dir / ".voxnoise.lock").string());
    {
        FolderLock second(s.dir.string());  // another open file description: as another process
        EXPECT_FALSE(second.tryLock("cloud_####.vdb", 48, 60)) << "frame 48 was taken twice";
        EXPECT_FALSE(second.tryLock("cloud_####.vdb", 10, 10));
        EXPECT_TRUE(second.tryLock("cloud_####.vdb", 49, 60)) << "other frames of the same files";
        EXPECT_TRUE(second.tryLock("stratus_####.vdb", 1, 48)) << "the same frames of other files";
        EXPECT_TRUE(second.tryLock("cloud_####.tile0001-of-0002.vdb", 1, 48)) << "a tile of the same frames";
        FolderLock third(s.dir.string());
        EXPECT_FALSE(third.tryLock("stratus_####.vdb", 5, 5));
    }
    FolderLock again(s.dir.string());  // the second's locks ended with it
    EXPECT_TRUE(again.tryLock("stratus_####.vdb", 1, FolderLock::kMaxNumber));
    EXPECT_FALSE(again.tryLock("cloud_####.vdb", 0, 1)) << "the first still holds frame 1";
    // The file says what it is.
    std::ifstream in(first.path());
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line.rfind("voxnoise cloud: lock of the frames", 0), 0u) << line;
}

TEST(FolderLock, RefusesNumbersOutsideItsRangeAndAFolderItCannotWrite)
{
    Scratch s;
    FolderLock lock(s.dir.string());
    EXPECT_THROW(lock.tryLock("a", -1, 3), std::invalid_argument);
    EXPECT_THROW(lock.tryLock("a", 3, 2), std::invalid_argument);
    EXPECT_THROW(lock.tryLock("a", 0, FolderLock::kMaxNumber + 1), std::invalid_argument);
    FolderLock missing((s.dir / "no_such_folder").string());
    EXPECT_THROW(missing.tryLock("a", 1, 1), IoError);
}

}  // namespace
