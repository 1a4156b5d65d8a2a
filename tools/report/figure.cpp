/// @file figure.cpp  The comparison figure (figure.h): slices of four noises, their statistics, the gradients on a lattice plane, direct against factored.
#include "report/figure.h"

#include "report/label.h"
#include "report/report_io.h"

#include <voxnoise/io/image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace voxnoise::report {

namespace {

struct Subject {
    const char* label;
    noise::Variant variant;
    noise::Hash hash;
};

/// The seed's four: Perlin's 1985 gradients, his 2002 edge-centre gradients, Olano's corner
/// gradients with Perlin's permutation, and corner gradients with the BBS hash (the seed's pick).
const Subject kSubjects[] = {
    {"perlin1985", noise::Variant::Perlin1985, noise::Hash::Perm289},
    {"improved", noise::Variant::Improved, noise::Hash::Perm289},
    {"modified perm289", noise::Variant::Modified, noise::Hash::Perm289},
    {"modified bbs61", noise::Variant::Modified, noise::Hash::Bbs61},
};

noise::Noise makeNoise(const Subject& s, noise::Mode mode, int dims)
{
    noise::NoiseSpec spec;
    spec.variant = s.variant;
    spec.hash = s.hash;
    spec.mode = mode;
    spec.precision = noise::Precision::Double;
    return noise::Noise(spec, dims);
}

/// The 2D gradient of the slice at its lattice points: the corner's gradient projected onto the
/// plane (the fade has zero slope at 0, so only the corner's own term has a slope there);
/// central differences of step 1e-5, whose error (h^2 times the third derivative) is far below 1%.
void latticeGradients(const noise::Noise& n, const FigureOptions& o, SliceStats& st)
{
    constexpr double h = 1e-5;
    std::vector<double> len;
    size_t axis = 0;
    const int cells = int(o.extent);
    for (int i = 1; i < cells; ++i)
        for (int j = 1; j < cells; ++j) {
            const double x = i, y = j, z = st.z;
            const double px[3] = {x + h, y, z}, mx[3] = {x - h, y, z}, py[3] = {x, y + h, z}, my[3] = {x, y - h, z};
            const double gx = (n.eval(px) - n.eval(mx)) / (2 * h), gy = (n.eval(py) - n.eval(my)) / (2 * h);
            const double l = std::hypot(gx, gy);
            len.push_back(l);
            if (std::min(std::fabs(gx), std::fabs(gy)) < 0.01 * std::max(std::fabs(gx), std::fabs(gy))) ++axis;
        }
    std::sort(len.begin(), len.end());
    st.latticePoints = len.size();
    st.gradMin = len.front();
    st.gradMax = len.back();
    st.gradLengths = 1;
    for (size_t k = 1; k < len.size(); ++k)
        if (len[k] - len[k - 1] > 0.01 * std::max(len[k], 1e-12)) ++st.gradLengths;
    st.axisAligned = double(axis) / double(len.size());
}

SliceStats slice(const Subject& s, const FigureOptions& o, double z)
{
    const noise::Noise n = makeNoise(s, noise::Mode::Direct, 3);
    SliceStats st;
    st.noise = s.label;
    st.z = z;
    const int px = o.pixels;
    st.values.resize(size_t(px) * size_t(px));
    st.histogram.assign(size_t(o.bins), 0);
    double sum = 0, sum2 = 0;
    st.minValue = HUGE_VAL;
    st.maxValue = -HUGE_VAL;
    for (int y = 0; y < px; ++y)
        for (int x = 0; x < px; ++x) {
            // Pixel centres, so that no sample sits on a lattice line by construction.
            const double p[3] = {(x + 0.5) * o.extent / px, (y + 0.5) * o.extent / px, z};
            const double v = n.eval(p);
            st.values[size_t(y) * size_t(px) + size_t(x)] = float(v);
            sum += v;
            sum2 += v * v;
            st.minValue = std::min(st.minValue, v);
            st.maxValue = std::max(st.maxValue, v);
            const int b = std::clamp(int((v + 1.0) * 0.5 * o.bins), 0, o.bins - 1);
            ++st.histogram[size_t(b)];
        }
    st.samples = st.values.size();
    st.mean = sum / double(st.samples);
    st.variance = sum2 / double(st.samples) - st.mean * st.mean;
    if (z == std::floor(z)) latticeGradients(n, o, st);
    return st;
}

ModeDiff modeDiff(int dims, const FigureOptions& o)
{
    const Subject& s = kSubjects[3];
    const noise::Noise direct = makeNoise(s, noise::Mode::Direct, dims), factored = makeNoise(s, noise::Mode::Factored, dims);
    ModeDiff d;
    d.dims = dims;
    double sum2 = 0;
    const int px = o.pixels;
    for (int y = 0; y < px; ++y)
        for (int x = 0; x < px; ++x) {
            const double p[4] = {(x + 0.5) * o.extent / px, (y + 0.5) * o.extent / px, o.genericZ, 0.61};
            const double e = std::fabs(direct.eval(p) - factored.eval(p));
            d.maxAbs = std::max(d.maxAbs, e);
            sum2 += e * e;
            ++d.points;
        }
    d.rms = std::sqrt(sum2 / double(d.points));
    return d;
}

const SliceStats& find(const FigureReport& r, const std::string& noise, bool integer)
{
    for (const SliceStats& s : r.slices)
        if (s.noise == noise && (s.z == std::floor(s.z)) == integer) return s;
    return r.slices.front();
}

std::string verdict(const FigureReport& r)
{
    std::ostringstream v;
    const SliceStats &mp = find(r, "modified perm289", true), &mb = find(r, "modified bbs61", true),
                     &im = find(r, "improved", true), &p85 = find(r, "perlin1985", true);
    const bool cornerOne = mp.gradLengths == 1 && mb.gradLengths == 1 && mp.axisAligned == 0 && mb.axisAligned == 0;
    const bool improvedTwo = im.gradLengths >= 2 && im.axisAligned > 0;
    v << (cornerOne && improvedTwo ? "Borne out" : "Not borne out") << ". On the plane z = " << num(r.options.integerZ)
      << ", the corner-gradient noises have " << mp.gradLengths << " and " << mb.gradLengths
      << " gradient length(s) at their " << mp.latticePoints << " lattice points (" << num(mp.gradMin, 4) << ".."
      << num(mp.gradMax, 4) << "), " << num(100 * mp.axisAligned) << "% and " << num(100 * mb.axisAligned)
      << "% axis-aligned: 2D corner gradients of one length, so the slice is a 2D noise of the same kind; improved noise has "
      << im.gradLengths << " lengths (" << num(im.gradMin, 4) << ".." << num(im.gradMax, 4) << ", ratio "
      << num(im.gradMax / im.gradMin, 4) << "), " << num(100 * im.axisAligned)
      << "% of them along an axis; Perlin 1985's random gradients project to " << p85.gradLengths << " lengths ("
      << num(p85.gradMin, 3) << ".." << num(p85.gradMax, 3) << "). Variance on the plane against between planes: ";
    bool first = true;
    for (const Subject& s : kSubjects) {
        const SliceStats &a = find(r, s.label, true), &b = find(r, s.label, false);
        v << (first ? "" : ", ") << s.label << " " << num(a.variance / b.variance, 3);
        first = false;
    }
    v << ".";
    return v.str();
}

void fillRect(io::Image& img, int x0, int y0, int w, int h, uint8_t r, uint8_t g, uint8_t b)
{
    for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
        for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) {
            uint8_t* p = &img.rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4];
            p[0] = r;
            p[1] = g;
            p[2] = b;
            p[3] = 255;
        }
}

}  // namespace

FigureReport runFigure(const FigureOptions& options)
{
    FigureReport r;
    r.options = options;
    for (const Subject& s : kSubjects) {
        r.slices.push_back(slice(s, options, options.genericZ));
        r.slices.push_back(slice(s, options, options.integerZ));
    }
    r.modes = {modeDiff(3, options), modeDiff(4, options)};
    r.verdict = verdict(r);
    return r;
}

void writeFigureFiles(const FigureReport& r, const std::string& dir, const std::string& header)
{
    // Columns: the four noises; rows: the generic slice, then the integer slice; each slice over
    // its histogram (bars scaled to the largest bin of all slices).
    // Above them a title and the noises' names, left of them which z each row is.
    const FigureOptions& o = r.options;
    const int px = o.pixels, gap = 8, histH = px / 4, cellH = px + 4 + histH;
    const int cap = std::max(8, px / 20), head = 4 * cap + 2 * gap, left = 9 * cap;
    io::Image img;
    img.width = left + 4 * px + 5 * gap;
    img.height = head + 2 * cellH + 3 * gap;
    img.rgba.assign(size_t(img.width) * size_t(img.height) * 4, 255);
    const uint8_t ink[3] = {20, 20, 20}, grey[3] = {90, 90, 90};
    drawLabel(img, gap, gap, "Slices of four gradient noises: value -1 black to 1 white, each over its histogram of [-1, 1]", cap,
              ink);
    const std::string rowName[2][2] = {{"z = " + num(o.genericZ), "between planes"}, {"z = " + num(o.integerZ), "lattice plane"}};
    for (int row = 0; row < 2; ++row) {
        const int y = head + gap + row * (cellH + gap) + px / 2 - cap;
        drawLabel(img, gap, y, rowName[row][0], cap, ink);
        drawLabel(img, gap, y + 2 * cap, rowName[row][1], cap * 3 / 4, grey);
    }
    size_t top = 1;
    for (const SliceStats& s : r.slices) top = std::max(top, *std::max_element(s.histogram.begin(), s.histogram.end()));
    for (size_t k = 0; k < r.slices.size(); ++k) {
        const SliceStats& s = r.slices[k];
        const int col = int(k / 2), row = int(k % 2);
        const int x0 = left + gap + col * (px + gap), y0 = head + gap + row * (cellH + gap);
        if (row == 0) drawLabel(img, x0, head - cap - gap / 2, s.noise, cap, ink);
        for (int y = 0; y < px; ++y)
            for (int x = 0; x < px; ++x) {
                // y up: the slice's row y = 0 at the bottom.
                const float v = s.values[size_t(px - 1 - y) * size_t(px) + size_t(x)];
                const auto g = uint8_t(std::clamp(std::lround((double(v) + 1.0) * 127.5), 0L, 255L));
                fillRect(img, x0 + x, y0 + y, 1, 1, g, g, g);
            }
        const int hy = y0 + px + 4, bw = px / o.bins;
        fillRect(img, x0, hy, px, histH, 236, 236, 236);
        for (int b = 0; b < o.bins; ++b) {
            const int h = int(std::lround(double(histH) * double(s.histogram[size_t(b)]) / double(top)));
            fillRect(img, x0 + b * bw, hy + histH - h, bw - 1, h, 60, 90, 160);
        }
        fillRect(img, x0 + px / 2, hy, 1, histH, 200, 60, 60);  // value 0
    }
    io::writePng(dir + "/figure.png", img);

    std::ostringstream md;
    md << header << "\n![slices](figure.png)\n\n"
       << "Columns, left to right: " ;
    for (size_t k = 0; k < r.slices.size(); k += 2) md << (k ? ", " : "") << r.slices[k].noise;
    md << ". Top row z = " << num(o.genericZ) << " (between lattice planes), bottom row z = " << num(o.integerZ)
       << " (a lattice plane); x, y in [0, " << num(o.extent) << "] lattice units, " << o.pixels << " x " << o.pixels
       << " samples at pixel centres, grey from -1 (black) to 1 (white), double precision, direct evaluation. Under each slice its "
       << o.bins << "-bin histogram over [-1, 1] (red line: 0).\n\n"
       << "| noise | z | min | max | mean | variance | histogram, 8 bins over [-1, 1] (% of samples) | lattice-point gradients: lengths | length range | axis-aligned |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const SliceStats& s : r.slices) {
        std::string hist;
        const size_t per = s.histogram.size() / 8;
        for (size_t b = 0; b < 8; ++b) {
            size_t c = 0;
            for (size_t i = 0; i < per; ++i) c += s.histogram[b * per + i];
            char buf[16];
            std::snprintf(buf, sizeof buf, "%s%.1f", b ? " " : "", 100.0 * double(c) / double(s.samples));
            hist += buf;
        }
        md << "| " << s.noise << " | " << num(s.z) << " | " << num(s.minValue, 4) << " | " << num(s.maxValue, 4) << " | "
           << num(s.mean, 3) << " | " << num(s.variance, 4) << " | " << hist << " | ";
        if (s.latticePoints > 0)
            md << s.gradLengths << " at " << s.latticePoints << " points | " << num(s.gradMin, 4) << ".." << num(s.gradMax, 4) << " | "
               << num(100 * s.axisAligned) << "% |\n";
        else
            md << "(not on a lattice plane) | | |\n";
    }
    md << "\n**The seed's claim** (\"with corner gradients, zconst = noise\"): " << r.verdict << "\n\n"
       << "**Direct against factored** (modified bbs61, double, the same " << r.modes[0].points << " points; 4D at w = 0.61):\n\n"
       << "| dims | max abs difference | rms |\n|---|---|---|\n";
    for (const ModeDiff& d : r.modes) md << "| " << d.dims << "D | " << num(d.maxAbs) << " | " << num(d.rms) << " |\n";
    writeText(dir + "/figure.md", md.str());
}

}  // namespace voxnoise::report
