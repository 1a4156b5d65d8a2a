/// @file test_folder.cpp  io::MadeFolders: the folders a command makes for its output, and taken back when it fails.
#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;
using voxnoise::io::IoError;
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

}  // namespace
