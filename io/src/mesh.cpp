/// @file mesh.cpp  readMesh / writeMesh through Assimp, with the checks Assimp does not make.
#include <voxnoise/io/mesh.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include <assimp/Exporter.hpp>
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <sstream>
#include <unordered_map>

namespace voxnoise::io {

namespace {

std::string lowerExtension(const std::string& path)
{
    const size_t dot = path.rfind('.'), slash = path.rfind('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string e = path.substr(dot);
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

[[noreturn]] void bad(const std::string& path, const std::string& what) { throw InputError(fileMessage(path, what)); }

// ---- STL: Assimp reads any bytes that are not ASCII as a binary STL, and random bytes whose
// ---- triangle count happens to fit then become "triangles" with coordinates like 1e37.

bool startsWithSolid(const std::string& b)
{
    size_t i = 0;
    while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
    return b.compare(i, 5, "solid") == 0;
}

/// A decimal number as text ("-1.5e3"): what both Assimp's number parser and strtod read the
/// same way (no "nan", "inf" or hex floats, which Assimp's parser stops at).
bool isDecimal(const std::string& t)
{
    if (t.empty() || t.size() > 64) return false;
    bool digit = false;
    for (char c : t) {
        if (std::isdigit(static_cast<unsigned char>(c))) digit = true;
        else if (c != '.' && c != '-' && c != '+' && c != 'e' && c != 'E') return false;
    }
    char* end = nullptr;
    std::strtod(t.c_str(), &end);
    return digit && end == t.c_str() + t.size();
}

/// The grammar of an ASCII STL, checked before Assimp reads it: its reader leaks the mesh it was
/// building when it stops at a damaged facet (found by tests/fuzz/fuzz_mesh.cpp), and it takes
/// a file cut short for a complete one.
void checkAsciiStl(const std::string& b, const std::string& path)
{
    size_t at = 0, facets = 0;
    std::string tok;
    auto next = [&]() -> const std::string& {
        while (at < b.size() && std::isspace(static_cast<unsigned char>(b[at]))) ++at;
        const size_t start = at;
        while (at < b.size() && !std::isspace(static_cast<unsigned char>(b[at]))) ++at;
        tok.assign(b, start, at - start);
        return tok;
    };
    auto fail = [&](const std::string& want) {
        bad(path, "is a damaged ASCII STL: " + (tok.empty() ? std::string("the file ends") : "'" + tok.substr(0, 40) + "'") +
                      " where " + want + " belongs (facet " + std::to_string(facets) + ", byte " + std::to_string(at) + ")");
    };
    auto expect = [&](const char* word) {
        if (next() != word) fail(std::string("'") + word + "'");
    };
    auto number = [&]() {
        if (!isDecimal(next())) fail("a number");
    };
    auto skipLine = [&]() {
        while (at < b.size() && b[at] != '\n') ++at;
    };
    expect("solid");
    skipLine();  // the solid's name
    for (;;) {
        next();
        if (tok == "endsolid") {
            skipLine();
            const size_t save = at;
            if (next() == "solid") {  // several solids in one file
                skipLine();
                continue;
            }
            if (!tok.empty()) at = save;
            break;
        }
        if (tok != "facet") fail("'facet' or 'endsolid'");
        expect("normal");
        for (int k = 0; k < 3; ++k) number();
        expect("outer");
        expect("loop");
        for (int v = 0; v < 3; ++v) {
            expect("vertex");
            for (int k = 0; k < 3; ++k) number();
        }
        expect("endloop");
        expect("endfacet");
        ++facets;
    }
    if (facets == 0) bad(path, "is an ASCII STL with no facets");
}

void checkStl(const std::string& b, const std::string& path)
{
    // Binary: an 80-byte header, a uint32 triangle count N, then N records of 50 bytes.  Exactly
    // 84 + 50 N bytes: the rule Assimp itself uses to tell a binary file whose header says "solid".
    if (b.size() >= 84) {
        uint32_t n = 0;
        std::memcpy(&n, b.data() + 80, 4);  // little endian, as the format is (x86, ARM)
        if (84 + 50 * uint64_t(n) == b.size()) {
            if (n == 0) bad(path, "is a binary STL with no triangles");
            return;
        }
        if (!startsWithSolid(b))
            bad(path, "is not an STL file: as binary STL its header says " + std::to_string(n) + " triangles, which is " +
                          std::to_string(84 + 50 * uint64_t(n)) + " bytes, but the file has " + std::to_string(b.size()) +
                          " (damaged or truncated?), and it does not start with 'solid' as an ASCII STL does");
    } else if (!startsWithSolid(b)) {
        bad(path, "is not an STL file: " + std::to_string(b.size()) +
                      " bytes is shorter than a binary STL header (84 bytes) and it does not start with 'solid'");
    }
    for (size_t i = 0; i < b.size(); ++i) {
        const auto c = static_cast<unsigned char>(b[i]);
        if (!(c >= 0x20 && c < 0x7f) && !std::isspace(c))
            bad(path, "is not an ASCII STL: byte " + std::to_string(i) + " (0x" +
                          std::string(1, "0123456789abcdef"[c >> 4]) + std::string(1, "0123456789abcdef"[c & 15]) +
                          ") is not text");
    }
    checkAsciiStl(b, path);
}

// ---- PLY: the header declares every element's count; a file cut short, or a count far larger
// ---- than the file, must be refused before Assimp allocates or reads past what is there.

struct PlyProperty {
    bool list = false;
    int countBytes = 0;  ///< size of a list's count
    int itemBytes = 0;   ///< size of a scalar, or of a list's item
};
struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> props;
};

int plyTypeBytes(const std::string& t)
{
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
}

uint64_t readUnsigned(const unsigned char* p, int bytes, bool bigEndian)
{
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= uint64_t(p[bigEndian ? bytes - 1 - i : i]) << (8 * i);
    return v;
}

/// Walks the PLY body as its header describes it: every element instance must be in the file.
/// The header is read line by line as PLY defines it, and as Assimp's reader takes it: it ends at
/// the first line that is `end_header`, and every line before it is one of the header's keywords
/// (found by tests/fuzz/fuzz_mesh.cpp: a comment holding "end_header" passed a substring search
/// while Assimp read on past it, into binary bytes, and crashed).
void checkPly(const std::string& b, const std::string& path)
{
    if (b.compare(0, 3, "ply") != 0) bad(path, "is not a PLY file (it does not start with 'ply')");
    std::string format;
    std::vector<PlyElement> elements;
    size_t body = std::string::npos;
    for (size_t pos = 0, lineNo = 1; pos < b.size(); ++lineNo) {
        const size_t nl = b.find('\n', pos);
        if (nl == std::string::npos) break;
        for (size_t i = pos; i < nl; ++i) {
            const auto c = static_cast<unsigned char>(b[i]);
            if (!(c >= 0x20 && c < 0x7f) && c != '\r' && c != '\t')
                bad(path, "PLY header: byte " + std::to_string(i) + " (line " + std::to_string(lineNo) + ") is not text (damaged header)");
        }
        const std::string line = b.substr(pos, nl - pos);
        pos = nl + 1;
        std::istringstream ls(line);
        std::string word;
        ls >> word;
        size_t words = 0;  // of the line: a declaration has exactly its own (Assimp reads others otherwise)
        {
            std::istringstream count(line);
            for (std::string w; count >> w;) ++words;
        }
        auto needWords = [&](size_t n, const char* form) {
            if (words != n)
                bad(path, "PLY header: line " + std::to_string(lineNo) + " ('" + line.substr(0, 40) + "') is not '" + form +
                              "' (damaged header)");
        };
        if (lineNo == 1) {
            if (word != "ply") bad(path, "is not a PLY file (its first line is not 'ply')");
            continue;
        }
        if (word == "end_header") {
            body = pos;
            break;
        }
        if (word == "format") {
            needWords(3, "format TYPE 1.0");
            std::string version;
            ls >> format >> version;
            if (version != "1.0") bad(path, "PLY header: format version '" + version.substr(0, 20) + "', not 1.0");
        } else if (word == "element") {
            needWords(3, "element NAME COUNT");
            PlyElement e;
            std::string count;
            ls >> e.name >> count;
            if (count.empty() || count.size() > 19 || !std::all_of(count.begin(), count.end(), ::isdigit))
                bad(path, "PLY header: element '" + e.name + "' has no valid count ('" + count + "')");
            e.count = std::stoull(count);
            elements.push_back(e);
        } else if (word == "property") {
            if (elements.empty()) bad(path, "PLY header: a property before any element");
            std::string type;
            ls >> type;
            PlyProperty p;
            needWords(type == "list" ? 5 : 3, type == "list" ? "property list COUNTTYPE ITEMTYPE NAME" : "property TYPE NAME");
            if (type == "list") {
                std::string countType, itemType;
                ls >> countType >> itemType;
                p.list = true;
                p.countBytes = plyTypeBytes(countType);
                p.itemBytes = plyTypeBytes(itemType);
                if (!p.countBytes || !p.itemBytes || p.countBytes == 8)
                    bad(path, "PLY header: unknown list types '" + countType + " " + itemType + "'");
            } else {
                p.itemBytes = plyTypeBytes(type);
                if (!p.itemBytes) bad(path, "PLY header: unknown property type '" + type + "'");
            }
            elements.back().props.push_back(p);
        } else if (word != "comment" && word != "obj_info" && !word.empty()) {
            bad(path, "PLY header: line " + std::to_string(lineNo) + " ('" + line.substr(0, 40) +
                          "') is none of format, element, property, comment, obj_info, end_header (damaged header)");
        }
    }
    if (body == std::string::npos) bad(path, "is a PLY file without an 'end_header' line (truncated or damaged header)");
    if (body >= b.size()) bad(path, "is a PLY file that ends at its header (no vertices or faces)");
    const bool ascii = format == "ascii";
    const bool big = format == "binary_big_endian";
    if (!ascii && !big && format != "binary_little_endian") bad(path, "PLY header: unknown format '" + format + "'");
    const auto* data = reinterpret_cast<const unsigned char*>(b.data());
    size_t at = body;
    // ASCII: one whitespace-separated number per scalar and per list count and item.
    auto nextToken = [&](uint64_t& value, bool wantCount) {
        while (at < b.size() && std::isspace(data[at])) ++at;
        if (at >= b.size()) return false;
        const size_t start = at;
        while (at < b.size() && !std::isspace(data[at])) ++at;
        const std::string tok = b.substr(start, at - start);
        if (wantCount) {
            if (tok.size() > 9 || !std::all_of(tok.begin(), tok.end(), ::isdigit))
                bad(path, "PLY: list count '" + tok.substr(0, 40) + "' at byte " + std::to_string(start) + " is not a count");
            value = std::stoull(tok);
        } else {
            // Assimp's reader stops at a token that is no number, leaking what it had built (found
            // by tests/fuzz/fuzz_mesh.cpp): refused here first.
            if (!isDecimal(tok))
                bad(path, "PLY: '" + tok.substr(0, 40) + "' at byte " + std::to_string(start) + " is not a number");
        }
        return true;
    };
    for (const PlyElement& e : elements) {
        // A count larger than the bytes left can hold (at least one byte per property) is damage,
        // refused before walking or allocating.
        if (e.count > (b.size() - std::min(b.size(), at)) / std::max<size_t>(1, e.props.size()))
            bad(path, "PLY: element '" + e.name + "' declares " + std::to_string(e.count) + " entries, more than the " +
                          std::to_string(b.size() - at) + " bytes after its header can hold (damaged or truncated)");
        for (uint64_t i = 0; i < e.count; ++i)
            for (const PlyProperty& p : e.props) {
                uint64_t n = 1;
                bool ok = true;
                if (ascii) {
                    uint64_t dummy = 0;
                    if (p.list) {
                        ok = nextToken(n, true);
                        for (uint64_t k = 0; ok && k < n; ++k) ok = nextToken(dummy, false);
                    } else {
                        ok = nextToken(dummy, false);
                    }
                } else if (p.list) {
                    ok = at + size_t(p.countBytes) <= b.size();
                    if (ok) {
                        n = readUnsigned(data + at, p.countBytes, big);
                        at += size_t(p.countBytes);
                        ok = n <= (b.size() - at) / size_t(p.itemBytes);
                        if (ok) at += size_t(n) * size_t(p.itemBytes);
                    }
                } else {
                    ok = at + size_t(p.itemBytes) <= b.size();
                    at += size_t(p.itemBytes);
                }
                if (!ok)
                    bad(path, "PLY: the file ends inside element '" + e.name + "' " + std::to_string(i) + " of " +
                                  std::to_string(e.count) + " (truncated)");
            }
    }
    // ASCII: nothing but white space after the last element (Assimp reads on into what follows and
    // leaks what it built at the first token that is no number: tests/fuzz/fuzz_mesh.cpp).
    if (ascii) {
        while (at < b.size() && std::isspace(data[at])) ++at;
        if (at < b.size())
            bad(path, "PLY: bytes after the last element, from byte " + std::to_string(at) + " (damaged, or the header's counts are wrong)");
    }
}

// ---- OBJ: every index of a face, line or point names a position, texture coordinate or normal
// ---- the file has.  Assimp's reader throws "OBJ: vertex index out of range" (and its twins for
// ---- UVs and normals) only once it has built the meshes, and leaks them then (found by
// ---- tests/fuzz/fuzz_mesh.cpp): such files are refused here first.

void checkObj(const std::string& raw, const std::string& path)
{
    // Assimp joins a line ending in a backslash with the next (copied only where there is one).
    std::string joined;
    const bool continued = raw.find("\\\n") != std::string::npos || raw.find("\\\r\n") != std::string::npos;
    if (continued) joined.reserve(raw.size());
    for (size_t i = 0; continued && i < raw.size(); ++i) {
        if (raw[i] == '\\' && i + 1 < raw.size() && (raw[i + 1] == '\n' || (raw[i + 1] == '\r' && i + 2 < raw.size() && raw[i + 2] == '\n'))) {
            joined += ' ';
            i += raw[i + 1] == '\r' ? 2 : 1;
            continue;
        }
        joined += raw[i];
    }
    const std::string& b = continued ? joined : raw;
    // Two passes: positive indices may name what comes later in the file (Assimp checks them at
    // the end), negative ones count back from where they stand.  Scanned in place, no copies (a
    // 1M-vertex file has millions of lines).
    const char* const data = b.data();
    const size_t n = b.size();
    auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
    uint64_t total[3] = {0, 0, 0};
    for (int pass = 0; pass < 2; ++pass) {
        uint64_t seen[3] = {0, 0, 0};
        size_t lineNo = 0;
        for (size_t pos = 0; pos < n;) {
            size_t end = pos;
            while (end < n && data[end] != '\n' && data[end] != '#') ++end;
            size_t next = end;
            while (next < n && data[next] != '\n') ++next;  // a comment runs to the line's end
            ++lineNo;
            size_t at = pos;
            pos = next + 1;
            auto token = [&](size_t& from, size_t& to) {
                while (at < end && blank(data[at])) ++at;
                from = at;
                while (at < end && !blank(data[at])) ++at;
                to = at;
                return to > from;
            };
            size_t w0 = 0, w1 = 0;
            if (!token(w0, w1)) continue;
            const size_t wl = w1 - w0;
            const char w = data[w0];
            const int k = (w == 'v' && wl == 1) ? 0 : (w == 'v' && wl == 2 && data[w0 + 1] == 't') ? 1 : (w == 'v' && wl == 2 && data[w0 + 1] == 'n') ? 2 : -1;
            if (k >= 0) {
                ++seen[k];
                continue;
            }
            if (pass == 0 || wl != 1 || (w != 'f' && w != 'l' && w != 'p')) continue;
            for (size_t t0 = 0, t1 = 0; token(t0, t1);) {
                auto tokText = [&] { return std::string(data + t0, std::min<size_t>(t1 - t0, 40)); };
                auto notIndex = [&] {
                    bad(path, "OBJ line " + std::to_string(lineNo) + ": '" + tokText() + "' is not an index (v, v/vt, v/vt/vn or v//vn)");
                };
                int c = 0;
                for (size_t from = t0; from <= t1; ++c) {
                    size_t slash = from;
                    while (slash < t1 && data[slash] != '/') ++slash;
                    const size_t len = slash - from;
                    const size_t partAt = from;
                    from = slash + 1;
                    if (c > 2) notIndex();
                    if (len == 0 && c > 0) continue;  // v//vn, or no vt
                    // A signed decimal, not 0, of at most 12 digits.
                    const bool neg = len > 0 && data[partAt] == '-';
                    const size_t digits = len - (neg ? 1 : 0);
                    if (digits == 0 || digits > 12) notIndex();
                    uint64_t want = 0;
                    for (size_t q = partAt + (neg ? 1 : 0); q < partAt + len; ++q) {
                        if (data[q] < '0' || data[q] > '9') notIndex();
                        want = want * 10 + uint64_t(data[q] - '0');
                    }
                    if (want == 0) notIndex();
                    const uint64_t have = neg ? seen[c] : total[c];
                    if (want > have) {
                        static const char* names[3] = {"vertex", "texture coordinate", "normal"};
                        bad(path, "OBJ line " + std::to_string(lineNo) + ": " + names[c] + " index " + (neg ? "-" : "") +
                                      std::to_string(want) + " in '" + tokText() + "', but " + (neg ? "there are only " : "the file has ") +
                                      std::to_string(have) + (neg ? " before it" : "") + " (damaged file)");
                    }
                }
            }
        }
        if (pass == 0) std::copy(seen, seen + 3, total);
    }
}

// ---- Assimp reads the checked bytes from memory; anything else a file names (an OBJ's mtllib)
// ---- is refused, so that a damaged file cannot make it open other files or devices.
class NoFilesIOSystem : public Assimp::IOSystem {
public:
    bool Exists(const char*) const override { return false; }
    char getOsSeparator() const override { return '/'; }
    Assimp::IOStream* Open(const char*, const char*) override { return nullptr; }
    void Close(Assimp::IOStream* s) override { delete s; }
};

/// The faces of one aiMesh as the file gave them (before Triangulate): sizes and corners.
struct Faces {
    std::vector<uint32_t> sizes, corners;
};

/// What collect() gathers besides the mesh: which attributes every part had, and the polygons.
struct Gather {
    bool haveNormals = true, haveUvs = true, haveColors = true;
    const std::vector<Faces>* polygons = nullptr;  ///< per aiMesh; null when the file had only triangles
};

/// Appends mesh @a m (index @a mi) of the scene, its positions moved by @a xf (the node's world transform).
void appendMesh(const aiMesh& m, unsigned mi, const aiMatrix4x4& xf, bool identity, Mesh& out, Gather& g)
{
    const uint64_t base = out.points.size();
    if (base + m.mNumVertices > uint64_t(UINT32_MAX)) throw std::length_error("more than 2^32 - 1 vertices");
    aiMatrix3x3 nxf(xf);
    nxf.Inverse().Transpose();
    for (unsigned i = 0; i < m.mNumVertices; ++i) {
        const aiVector3D p = identity ? m.mVertices[i] : xf * m.mVertices[i];
        out.points.push_back({double(p.x), double(p.y), double(p.z)});
        if (m.mNormals) {
            aiVector3D n = identity ? m.mNormals[i] : nxf * m.mNormals[i];
            out.normals.push_back({double(n.x), double(n.y), double(n.z)});
        }
        if (m.mTextureCoords[0]) out.uvs.push_back({double(m.mTextureCoords[0][i].x), double(m.mTextureCoords[0][i].y)});
        if (m.mColors[0]) {
            const aiColor4D c = m.mColors[0][i];
            out.colors.push_back({float(c.r), float(c.g), float(c.b), float(c.a)});
        }
    }
    g.haveNormals = g.haveNormals && m.mNormals;
    g.haveUvs = g.haveUvs && m.mTextureCoords[0];
    g.haveColors = g.haveColors && m.mColors[0];
    if (g.polygons && mi < g.polygons->size()) {
        const Faces& f = (*g.polygons)[mi];
        size_t at = 0;
        for (uint32_t n : f.sizes) {
            for (uint32_t c = 0; c < n; ++c) {
                const uint32_t idx = f.corners[at + c];
                if (idx >= m.mNumVertices)
                    throw InputError("a face uses vertex " + std::to_string(idx) + " of " + std::to_string(m.mNumVertices));
                out.faceCorners.push_back(uint32_t(base + idx));
            }
            out.faceSizes.push_back(n);
            at += n;
        }
    }
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
        const aiFace& face = m.mFaces[f];
        if (face.mNumIndices != 3) {
            ++out.skippedPrimitives;  // points and lines; Triangulate split every polygon
            continue;
        }
        Mesh::Triangle t{};
        for (int c = 0; c < 3; ++c) {
            const unsigned idx = face.mIndices[c];
            if (idx >= m.mNumVertices)
                throw InputError("face " + std::to_string(f) + " uses vertex " + std::to_string(idx) + " of " +
                                 std::to_string(m.mNumVertices));
            t[size_t(c)] = uint32_t(base + idx);
        }
        out.triangles.push_back(t);
    }
}

/// Merges vertices whose position, normal and UV are bit-identical.  Assimp's OBJ and STL readers
/// (and FBX's) give every face corner a vertex of its own; this gives back the file's vertices:
/// a position with two UVs (a seam) or two normals (a hard edge) stays two vertices.  Order: the
/// order in which the faces first use them.  Exact comparison, unlike aiProcess_JoinIdenticalVertices,
/// which merges within an epsilon of the bounding box and only inside one aiMesh.
void weld(Mesh& m)
{
    struct Key {
        double v[11];
        bool operator==(const Key& o) const { return std::memcmp(v, o.v, sizeof v) == 0; }
    };
    struct Hash {
        size_t operator()(const Key& k) const
        {
            uint64_t h = 0x9e3779b97f4a7c15ull;
            for (double x : k.v) {
                uint64_t w = 0;
                std::memcpy(&w, &x, 8);
                h = (h ^ w) * 0xff51afd7ed558ccdull;
                h ^= h >> 32;
            }
            return size_t(h);
        }
    };
    std::unordered_map<Key, uint32_t, Hash> index;
    index.reserve(m.points.size());
    Mesh out;
    out.skippedPrimitives = m.skippedPrimitives;
    std::vector<uint32_t> remap(m.points.size(), UINT32_MAX);
    for (auto& t : m.triangles)
        for (uint32_t& c : t) {
            if (remap[c] == UINT32_MAX) {
                Key k{};
                std::copy(m.points[c].begin(), m.points[c].end(), k.v);
                if (!m.normals.empty()) std::copy(m.normals[c].begin(), m.normals[c].end(), k.v + 3);
                if (!m.uvs.empty()) std::copy(m.uvs[c].begin(), m.uvs[c].end(), k.v + 5);
                if (!m.colors.empty()) std::copy(m.colors[c].begin(), m.colors[c].end(), k.v + 7);
                for (double& x : k.v) x = x == 0 ? 0.0 : x;  // -0 and +0 are the same vertex
                auto [it, fresh] = index.emplace(k, uint32_t(out.points.size()));
                if (fresh) {
                    out.points.push_back(m.points[c]);
                    if (!m.normals.empty()) out.normals.push_back(m.normals[c]);
                    if (!m.uvs.empty()) out.uvs.push_back(m.uvs[c]);
                    if (!m.colors.empty()) out.colors.push_back(m.colors[c]);
                }
                remap[c] = it->second;
            }
            c = remap[c];
        }
    out.triangles = std::move(m.triangles);
    // The polygons' corners are the triangles' corners (Triangulate adds no vertex); a corner that
    // no triangle uses (a degenerate polygon Triangulate dropped) leaves the faces out: the file
    // is then written as its triangles.
    out.faceSizes = std::move(m.faceSizes);
    out.faceCorners = std::move(m.faceCorners);
    for (uint32_t& c : out.faceCorners) {
        if (c >= remap.size() || remap[c] == UINT32_MAX) {
            out.faceSizes.clear();
            out.faceCorners.clear();
            break;
        }
        c = remap[c];
    }
    m = std::move(out);
}

/// True when no vertex is used by two triangle corners: a vertex per corner, as Assimp's OBJ, STL
/// and FBX readers give a file, as opposed to the shared vertices of PLY or glTF.
bool noVertexShared(const Mesh& m)
{
    std::vector<char> used(m.points.size(), 0);
    for (const auto& t : m.triangles)
        for (uint32_t c : t) {
            if (used[c]) return false;
            used[c] = 1;
        }
    return true;
}

void collect(const aiScene& s, const aiNode& node, const aiMatrix4x4& parent, Mesh& out, Gather& g, int depth)
{
    if (depth > 256) throw InputError("the node tree is more than 256 levels deep");
    const aiMatrix4x4 xf = parent * node.mTransformation;
    const bool identity = xf.IsIdentity();
    for (unsigned i = 0; i < node.mNumMeshes; ++i) {
        const unsigned mi = node.mMeshes[i];
        if (mi >= s.mNumMeshes || !s.mMeshes[mi]) throw InputError("a node names mesh " + std::to_string(mi) + " of " + std::to_string(s.mNumMeshes));
        appendMesh(*s.mMeshes[mi], mi, xf, identity, out, g);
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c)
        if (node.mChildren[c]) collect(s, *node.mChildren[c], xf, out, g, depth + 1);
}

// The formats read from the checked bytes in memory; the others (glTF with external buffers,
// FBX, ...) by name, so that the files they reference are found next to them.
bool readFromMemory(const std::string& ext) { return ext == ".obj" || ext == ".ply" || ext == ".stl"; }

}  // namespace

void validateMesh(const Mesh& m, const std::string& what)
{
    constexpr double kMaxCoordinate = 1e15;
    auto fail = [&](const std::string& why) { throw InputError(fileMessage(what, why)); };
    if (m.triangles.empty())
        fail(m.skippedPrimitives ? "has no triangles (only " + std::to_string(m.skippedPrimitives) + " points or lines)"
                                 : "has no triangles");
    if (m.points.size() > size_t(UINT32_MAX)) fail("has more than 2^32 - 1 vertices");
    if (!m.normals.empty() && m.normals.size() != m.points.size())
        fail(std::to_string(m.normals.size()) + " normals for " + std::to_string(m.points.size()) + " vertices");
    if (!m.uvs.empty() && m.uvs.size() != m.points.size())
        fail(std::to_string(m.uvs.size()) + " UVs for " + std::to_string(m.points.size()) + " vertices");
    if (!m.colors.empty() && m.colors.size() != m.points.size())
        fail(std::to_string(m.colors.size()) + " colours for " + std::to_string(m.points.size()) + " vertices");
    if (!m.faceSizes.empty() || !m.faceCorners.empty()) {
        uint64_t total = 0;
        for (size_t f = 0; f < m.faceSizes.size(); ++f) {
            if (m.faceSizes[f] < 3) fail("face " + std::to_string(f) + " has " + std::to_string(m.faceSizes[f]) + " corners");
            total += m.faceSizes[f];
        }
        if (total != m.faceCorners.size())
            fail("the faces have " + std::to_string(total) + " corners in all but " + std::to_string(m.faceCorners.size()) + " are given");
        for (size_t c = 0; c < m.faceCorners.size(); ++c)
            if (m.faceCorners[c] >= m.points.size())
                fail("a face uses vertex " + std::to_string(m.faceCorners[c]) + ", but there are only " + std::to_string(m.points.size()));
    }
    for (size_t i = 0; i < m.points.size(); ++i) {
        for (double x : m.points[i]) {
            if (!std::isfinite(x)) fail("vertex " + std::to_string(i) + " has a non-finite coordinate (" + std::to_string(x) + ")");
            // Beyond 1e15 a float's spacing is 1e8 units: no mesh in any unit needs it, while bytes
            // that are no mesh, read as floats, mostly land there.
            if (std::fabs(x) > kMaxCoordinate) {
                char v[32];
                std::snprintf(v, sizeof v, "%.3g", x);
                fail("vertex " + std::to_string(i) + " has coordinate " + v + ", beyond +-1e15 (damaged, or not a mesh?)");
            }
        }
        if (!m.normals.empty())
            for (double x : m.normals[i])
                if (!std::isfinite(x)) fail("the normal of vertex " + std::to_string(i) + " is not finite");
        if (!m.uvs.empty())
            for (double x : m.uvs[i])
                if (!std::isfinite(x)) fail("the UV of vertex " + std::to_string(i) + " is not finite");
        if (!m.colors.empty())
            for (float x : m.colors[i])
                if (!std::isfinite(x)) fail("the colour of vertex " + std::to_string(i) + " is not finite");
    }
    for (size_t t = 0; t < m.triangles.size(); ++t)
        for (uint32_t c : m.triangles[t])
            if (c >= m.points.size())
                fail("triangle " + std::to_string(t) + " uses vertex " + std::to_string(c) + ", but there are only " +
                     std::to_string(m.points.size()));
}

Mesh readMesh(const std::string& path)
{
    const std::string ext = lowerExtension(path);
    const std::string bytes = readFile(path);  // missing, a folder, unreadable: InputError naming it
    if (bytes.empty()) bad(path, "is empty (0 bytes)");
    if (ext == ".stl") checkStl(bytes, path);
    if (ext == ".obj") checkObj(bytes, path);
    // By content too: Assimp picks its PLY reader by the magic whatever the name.
    if (ext == ".ply" || bytes.compare(0, 4, "ply\n") == 0 || bytes.compare(0, 5, "ply\r\n") == 0) checkPly(bytes, path);
    Assimp::Importer importer;
    // Post-processing: ValidateDataStructure (indices in range, counts consistent), then
    // Triangulate (polygons as triangles) only.  Left out on purpose, because each changes the
    // vertices that the file gives and displacement needs UV seams kept: JoinIdenticalVertices (merges
    // within an epsilon, per aiMesh; weld() below merges exactly, across the file), GenNormals /
    // GenSmoothNormals (invent normals), PreTransformVertices / OptimizeMeshes (merge and reorder
    // meshes; collect() applies the node transforms itself), FindDegenerates (turns triangles into
    // lines), ImproveCacheLocality (reorders vertices), SortByPType (points and lines are skipped
    // below).
    const aiScene* scene = nullptr;
    std::vector<Faces> filePolygons;
    auto why = [&] {
        std::string w = importer.GetErrorString();
        if (w.size() > 300) w = w.substr(0, 300) + "...";
        for (char& c : w)
            if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
        return "cannot be read as a mesh (.obj, .ply, .stl, .gltf, .glb, .fbx, ...): " + w;
    };
    try {
        if (readFromMemory(ext)) {
            importer.SetIOHandler(new NoFilesIOSystem);  // the importer owns and deletes it
            scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), aiProcess_ValidateDataStructure, ext.c_str() + 1);
        } else {
            scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
        }
        if (!scene) bad(path, why());
        // Triangulate trusts each mesh's primitive types and aborts the process (an ai_assert,
        // on in Debian's build) when they claim polygons that are not there: a damaged PLY did
        // that (tests/fuzz/fuzz_mesh.cpp: faces of 0 corners typed as polygons).  The types are set
        // from the faces first.
        bool polygons = false;
        for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
            aiMesh* mesh = scene->mMeshes[i];
            if (!mesh) continue;
            unsigned types = 0;
            for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
                const unsigned n = mesh->mFaces[f].mNumIndices;
                if (n == 0 || !mesh->mFaces[f].mIndices)
                    bad(path, "face " + std::to_string(f) + " of mesh " + std::to_string(i) + " has no corners (damaged)");
                types |= n == 1 ? aiPrimitiveType_POINT : n == 2 ? aiPrimitiveType_LINE : n == 3 ? aiPrimitiveType_TRIANGLE
                                                                                                  : aiPrimitiveType_POLYGON;
            }
            mesh->mPrimitiveTypes = types;
            polygons = polygons || (types & aiPrimitiveType_POLYGON);
        }
        if (polygons) {
            // The faces as the file gave them, kept so that writeMesh can give quads back as quads.
            filePolygons.resize(scene->mNumMeshes);
            for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
                const aiMesh* mesh = scene->mMeshes[i];
                if (!mesh) continue;
                for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
                    const aiFace& face = mesh->mFaces[f];
                    if (face.mNumIndices < 3) continue;  // points and lines: skipped below as well
                    filePolygons[i].sizes.push_back(face.mNumIndices);
                    filePolygons[i].corners.insert(filePolygons[i].corners.end(), face.mIndices, face.mIndices + face.mNumIndices);
                }
            }
            scene = importer.ApplyPostProcessing(aiProcess_Triangulate);
        }
    } catch (const std::bad_alloc&) {
        bad(path, "declares more data than fits in memory (damaged?)");
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        bad(path, std::string("cannot be read as a mesh: ") + e.what());
    }
    if (!scene) bad(path, why());
    if (!scene->mRootNode || scene->mNumMeshes == 0) bad(path, "has no meshes");
    Mesh m;
    Gather g;
    if (!filePolygons.empty()) g.polygons = &filePolygons;
    try {
        collect(*scene, *scene->mRootNode, aiMatrix4x4(), m, g, 0);
    } catch (const InputError& e) {
        bad(path, e.what());
    } catch (const std::length_error& e) {
        bad(path, e.what());
    } catch (const std::bad_alloc&) {
        bad(path, "declares more data than fits in memory (damaged?)");
    }
    // A vertex attribute that only some of the file's meshes have is not kept (none is invented).
    if (!g.haveNormals || m.normals.size() != m.points.size()) m.normals.clear();
    if (!g.haveUvs || m.uvs.size() != m.points.size()) m.uvs.clear();
    if (!g.haveColors || m.colors.size() != m.points.size()) m.colors.clear();
    // STL's normals belong to facets, not vertices: computeNormals makes vertex normals instead.
    if (ext == ".stl") m.normals.clear();
    importer.FreeScene();
    validateMesh(m, path);
    // OBJ and STL always come as a vertex per corner (Triangulate then shares a polygon's corners
    // between its triangles); other formats when no triangle shares a vertex.  Also drops the
    // vertices of the skipped points and lines.
    if (ext == ".obj" || ext == ".stl" || noVertexShared(m)) weld(m);
    return m;
}

namespace {

/// Fills one aiMesh under a fresh scene's root from @a mesh (the writer's and the probe's scene).
void fillScene(aiScene& scene, const Mesh& mesh, const std::string& ext);

/// Binary little-endian PLY written here: x y z, [nx ny nz], [s t], red green blue alpha (uchar),
/// faces as `list uchar int` (or `list uint int` past 255 corners).  Used only for meshes with
/// vertex colours and only while Assimp's own binary PLY exporter writes them wrong, which
/// assimpPlyColoursWork() finds out at run time.
std::string plyBytes(const Mesh& m)
{
    const bool normals = !m.normals.empty(), uvs = !m.uvs.empty(), colors = !m.colors.empty();
    const bool polygons = !m.faceSizes.empty();
    const size_t faces = polygons ? m.faceSizes.size() : m.triangles.size();
    uint32_t maxCorners = 3;
    for (uint32_t n : m.faceSizes) maxCorners = std::max(maxCorners, n);
    std::string h = "ply\nformat binary_little_endian 1.0\ncomment written by VoxNoise\nelement vertex " +
                    std::to_string(m.points.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
    if (normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
    if (uvs) h += "property float s\nproperty float t\n";
    if (colors) h += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
    h += "element face " + std::to_string(faces) + "\nproperty list " + (maxCorners > 255 ? "uint" : "uchar") +
         " int vertex_indices\nend_header\n";
    std::string out = h;
    out.reserve(h.size() + m.points.size() * 36 + faces * 13);
    auto put = [&out](const auto v) {  // little-endian, whatever the host
        using T = decltype(v);
        uint32_t w = 0;
        if constexpr (sizeof(T) == 4) std::memcpy(&w, &v, 4);
        for (size_t b = 0; b < sizeof(T); ++b) out.push_back(char((sizeof(T) == 4 ? w : uint32_t(v)) >> (8 * b) & 0xff));
    };
    auto byte = [](float x) { return uint8_t(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f)); };
    for (size_t i = 0; i < m.points.size(); ++i) {
        for (double x : m.points[i]) put(float(x));
        if (normals)
            for (double x : m.normals[i]) put(float(x));
        if (uvs)
            for (double x : m.uvs[i]) put(float(x));
        if (colors)
            for (float x : m.colors[i]) put(byte(x));
    }
    auto count = [&](uint32_t n) {
        if (maxCorners > 255) put(n);
        else put(uint8_t(n));
    };
    if (polygons) {
        size_t at = 0;
        for (uint32_t n : m.faceSizes) {
            count(n);
            for (uint32_t c = 0; c < n; ++c) put(int32_t(m.faceCorners[at + c]));
            at += n;
        }
    } else {
        for (const auto& t : m.triangles) {
            count(3);
            for (uint32_t c : t) put(int32_t(c));
        }
    }
    return out;
}

/// Assimp 5.2's binary PLY exporter declares colours `uchar` in the header and then writes four
/// floats per vertex (seen here: Debian 12's libassimp5 5.2.5), which no reader (Assimp's own
/// included) reads back.  A one-vertex probe tells whether this Assimp is that one: its file must
/// be exactly as long as a uchar colour makes it.  When a fixed Assimp is installed, the library
/// writes coloured PLY again.
bool assimpPlyColoursWork()
{
    static const bool works = [] {
        Mesh probe;
        probe.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
        probe.triangles = {{0, 1, 2}};
        probe.colors = {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}};
        aiScene scene;
        fillScene(scene, probe, ".ply");
        Assimp::Exporter exporter;
        const aiExportDataBlob* blob = exporter.ExportToBlob(&scene, "plyb", 0);
        if (!blob || !blob->data) return false;
        const std::string bytes(static_cast<const char*>(blob->data), blob->size);
        const size_t body = bytes.find("end_header\n");
        // 3 vertices of 3 floats + 4 uchar, one face of a uchar count and 3 ints.
        return body != std::string::npos && bytes.size() - (body + 11) == 3 * (12 + 4) + 1 + 12;
    }();
    return works;
}

}  // namespace

bool isWritableMeshPath(const std::string& path)
{
    const std::string e = lowerExtension(path);
    return e == ".obj" || e == ".ply" || e == ".stl";
}

namespace {

void fillScene(aiScene& scene, const Mesh& mesh, const std::string& ext)
{
    // One aiMesh under the root node, one default material (every exporter needs one).  The scene
    // is not marked AI_SCENE_FLAGS_NON_VERBOSE_FORMAT: marked, the exporter splits the shared
    // vertices and joins them again with an epsilon, which reorders and may merge them.
    scene.mRootNode = new aiNode();
    scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
    scene.mNumMaterials = 1;
    auto* m = new aiMesh();
    scene.mMeshes = new aiMesh*[1]{m};
    scene.mNumMeshes = 1;
    scene.mRootNode->mMeshes = new unsigned[1]{0};
    scene.mRootNode->mNumMeshes = 1;
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mMaterialIndex = 0;
    m->mNumVertices = unsigned(mesh.points.size());
    m->mVertices = new aiVector3D[mesh.points.size()];
    for (size_t i = 0; i < mesh.points.size(); ++i)
        m->mVertices[i] = aiVector3D(ai_real(mesh.points[i][0]), ai_real(mesh.points[i][1]), ai_real(mesh.points[i][2]));
    if (!mesh.normals.empty() && ext != ".stl") {
        m->mNormals = new aiVector3D[mesh.normals.size()];
        for (size_t i = 0; i < mesh.normals.size(); ++i)
            m->mNormals[i] = aiVector3D(ai_real(mesh.normals[i][0]), ai_real(mesh.normals[i][1]), ai_real(mesh.normals[i][2]));
    }
    if (!mesh.uvs.empty() && ext != ".stl") {
        m->mTextureCoords[0] = new aiVector3D[mesh.uvs.size()];
        m->mNumUVComponents[0] = 2;
        for (size_t i = 0; i < mesh.uvs.size(); ++i)
            m->mTextureCoords[0][i] = aiVector3D(ai_real(mesh.uvs[i][0]), ai_real(mesh.uvs[i][1]), 0);
    }
    if (!mesh.colors.empty() && ext == ".ply") {
        m->mColors[0] = new aiColor4D[mesh.colors.size()];
        for (size_t i = 0; i < mesh.colors.size(); ++i)
            m->mColors[0][i] = aiColor4D(mesh.colors[i][0], mesh.colors[i][1], mesh.colors[i][2], mesh.colors[i][3]);
    }
    if (!mesh.faceSizes.empty() && ext != ".stl") {
        // The file's own faces (quads stay quads); STL holds triangles only.
        m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON;
        m->mNumFaces = unsigned(mesh.faceSizes.size());
        m->mFaces = new aiFace[mesh.faceSizes.size()];
        size_t at = 0;
        for (size_t f = 0; f < mesh.faceSizes.size(); ++f) {
            const uint32_t n = mesh.faceSizes[f];
            m->mFaces[f].mNumIndices = n;
            m->mFaces[f].mIndices = new unsigned[n];
            for (uint32_t c = 0; c < n; ++c) m->mFaces[f].mIndices[c] = mesh.faceCorners[at + c];
            at += n;
        }
    } else {
        m->mNumFaces = unsigned(mesh.triangles.size());
        m->mFaces = new aiFace[mesh.triangles.size()];
        for (size_t f = 0; f < mesh.triangles.size(); ++f) {
            m->mFaces[f].mNumIndices = 3;
            m->mFaces[f].mIndices = new unsigned[3]{mesh.triangles[f][0], mesh.triangles[f][1], mesh.triangles[f][2]};
        }
    }
}

}  // namespace

void writeMesh(const Mesh& mesh, const std::string& path)
{
    const std::string ext = lowerExtension(path);
    // Binary PLY and STL: exact floats, a third of the size of text.  OBJ without its .mtl file:
    // nothing here has materials.
    const char* format = ext == ".obj" ? "objnomtl" : ext == ".ply" ? "plyb" : ext == ".stl" ? "stlb" : nullptr;
    if (!format) throw InputError(fileMessage(path, "is no mesh file name to write: give .obj, .ply or .stl"));
    try {
        validateMesh(mesh, path);
    } catch (const InputError& e) {
        throw IoError(std::string(e.what()) + "; not written");
    }
    if (ext == ".ply" && !mesh.colors.empty() && !assimpPlyColoursWork()) {
        AtomicFile out(path);
        out.write(plyBytes(mesh));
        out.commit();
        return;
    }
    aiScene scene;
    fillScene(scene, mesh, ext);
    Assimp::Exporter exporter;
    const aiExportDataBlob* blob = exporter.ExportToBlob(&scene, format, 0);
    if (!blob || !blob->data || blob->size == 0)
        throw IoError(fileMessage(path, std::string("Assimp could not write the mesh: ") + exporter.GetErrorString()));
    AtomicFile out(path);
    out.write(blob->data, blob->size);
    out.commit();
}

}  // namespace voxnoise::io
