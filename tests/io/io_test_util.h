/// @file io_test_util.h  Meshes, folders and bytes for the io tests.
#pragma once

#include <voxnoise/io/mesh.h>

#include <gtest/gtest.h>

#include "cli_test_util.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace iotest {

using vtest::slurp;

/// A new empty folder under GoogleTest's temporary folder whose name starts with @a name (mkdtemp:
/// a folder of that name that another user's run left there is never in the way), removed at exit.
inline std::string testDir(const std::string& name)
{
    std::string d = ::testing::TempDir() + "/" + name + "_XXXXXX";
    if (!::mkdtemp(d.data())) throw std::runtime_error("mkdtemp " + d + ": " + std::strerror(errno));
    static std::vector<std::string> made;
    static const bool cleanup = (std::atexit([] {
                                     std::error_code ec;
                                     for (const std::string& m : made) std::filesystem::remove_all(m, ec);
                                 }),
                                 true);
    (void)cleanup;
    made.push_back(d);
    return d;
}

/// A UV sphere of radius 1: @a rings bands of latitude, @a segments of longitude, with its seam
/// (u = 0 and u = 1) and poles as separate vertices that share positions, UVs and unit normals.
inline voxnoise::io::Mesh uvSphere(int rings, int segments)
{
    voxnoise::io::Mesh m;
    const double pi = 3.14159265358979323846;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= segments; ++i) {
            const double theta = pi * j / rings, phi = 2 * pi * i / segments;
            const voxnoise::io::Mesh::Vec3 n{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            m.points.push_back(n);
            m.normals.push_back(n);
            m.uvs.push_back({double(i) / segments, 1.0 - double(j) / rings});
        }
    const uint32_t row = uint32_t(segments + 1);
    for (uint32_t j = 0; j < uint32_t(rings); ++j)
        for (uint32_t i = 0; i < uint32_t(segments); ++i) {
            const uint32_t a = j * row + i, b = a + 1, c = a + row, d = c + 1;
            if (j != 0) m.triangles.push_back({a, c, b});
            if (j + 1 != uint32_t(rings)) m.triangles.push_back({b, c, d});
        }
    return m;
}

/// @a n pseudo-random bytes (seed @a seed).
inline std::string garbage(size_t n, unsigned seed)
{
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (char& c : s) c = char(rng() & 0xff);
    return s;
}

}  // namespace iotest
