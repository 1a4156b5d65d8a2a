/// @file plot.cpp  `voxnoise-render plot`: accuracy.csv -> accuracy.png, a VTK chart (vtkChartXY) of max error against ns per voxel.
///
/// Both axes are logarithmic: the chart plots log10 of the values on linear axes whose ticks are
/// labelled as powers of ten (custom tick positions), so that the labels drawn next to every
/// point can be placed with the same linear mapping.  The Pareto front (rows with pareto = 1,
/// computed by voxnoise report) is drawn as a line through its points, which get a larger marker.
#include "plot.h"

#include "headless.h"
#include "scene_render.h"

#include <vtkAxis.h>
#include <vtkBrush.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContext2D.h>
#include <vtkContextItem.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxnoise::render {

namespace {

struct Point {
    std::string label;
    double ns = 0, err = 0;
    bool pareto = false, exact = false;
    double x = 0, y = 0;  // log10 positions
};

/// One CSV line into fields (double quotes around fields with commas, "" for a quote).
std::vector<std::string> splitCsv(const std::string& line)
{
    std::vector<std::string> out;
    std::string cur;
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                cur += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                cur += c;
            }
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            out.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(cur);
    return out;
}

std::vector<Point> readCsv(const std::string& file)
{
    std::ifstream f(file);
    if (!f) throw std::invalid_argument("cannot read '" + file + "'");
    std::string line;
    if (!std::getline(f, line)) throw std::invalid_argument("'" + file + "' is empty");
    const std::vector<std::string> head = splitCsv(line);
    std::map<std::string, size_t> col;
    for (size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
    for (const char* need : {"path", "max_abs", "ns_per_point", "pareto"})
        if (!col.count(need))
            throw std::invalid_argument("'" + file + "' has no column '" + need + "' (expected the accuracy.csv of voxnoise report accuracy)");
    std::vector<Point> pts;
    int lineNo = 1;
    while (std::getline(f, line)) {
        ++lineNo;
        if (line.empty()) continue;
        const std::vector<std::string> v = splitCsv(line);
        if (v.size() < head.size())
            throw std::invalid_argument(file + ":" + std::to_string(lineNo) + ": " + std::to_string(v.size()) + " fields, the header has " +
                                        std::to_string(head.size()));
        Point p;
        p.label = v[col["path"]];
        try {
            p.ns = std::stod(v[col["ns_per_point"]]);
            p.err = std::stod(v[col["max_abs"]]);
        } catch (const std::exception&) {
            throw std::invalid_argument(file + ":" + std::to_string(lineNo) + ": max_abs or ns_per_point is not a number");
        }
        p.pareto = v[col["pareto"]] == "1";
        if (!(p.ns > 0) || !std::isfinite(p.ns) || !std::isfinite(p.err) || p.err < 0)
            throw std::invalid_argument(file + ":" + std::to_string(lineNo) + ": ns_per_point must be > 0 and max_abs finite and >= 0");
        pts.push_back(p);
    }
    if (pts.empty()) throw std::invalid_argument("'" + file + "' has no rows");
    return pts;
}

/// Paints the label of every point beside it, mapping log10 data to the scene through the axes.
class PointLabels : public vtkContextItem {
public:
    static PointLabels* New();
    vtkTypeMacro(PointLabels, vtkContextItem)

    vtkAxis* xAxis = nullptr;
    vtkAxis* yAxis = nullptr;
    std::vector<Point> points;

    bool Paint(vtkContext2D* painter) override
    {
        const vtkVector2f x1 = xAxis->GetPosition1(), x2 = xAxis->GetPosition2();
        const vtkVector2f y1 = yAxis->GetPosition1(), y2 = yAxis->GetPosition2();
        const double xmin = xAxis->GetMinimum(), xmax = xAxis->GetMaximum();
        const double ymin = yAxis->GetMinimum(), ymax = yAxis->GetMaximum();
        painter->GetTextProp()->SetFontSize(13);
        painter->GetTextProp()->SetColor(0.1, 0.1, 0.1);
        painter->GetTextProp()->SetJustificationToLeft();
        painter->GetTextProp()->SetVerticalJustificationToCentered();
        // Labels that would overlap an earlier one move down (then up) in steps of one line, and
        // get a thin leader line back to their point.
        std::vector<std::array<float, 4>> placed;  // x0, x1, y0, y1
        const float lineH = 15, charW = 7.2f;
        for (const Point& p : points) {
            const float sx = float(x1.GetX() + (p.x - xmin) / (xmax - xmin) * (x2.GetX() - x1.GetX()));
            const float sy = float(y1.GetY() + (p.y - ymin) / (ymax - ymin) * (y2.GetY() - y1.GetY()));
            const std::string text = p.label + (p.exact ? " (exact)" : "");
            const float w = charW * float(text.size());
            float ty = sy;
            for (int k = 1; k < 40; ++k) {
                bool clash = false;
                for (const auto& b : placed)
                    clash = clash || (sx + 8 < b[1] && sx + 8 + w > b[0] && ty - lineH / 2 < b[3] && ty + lineH / 2 > b[2]);
                if (!clash) break;
                ty = sy + float((k % 2) ? -(k + 1) / 2 : k / 2) * lineH;
            }
            placed.push_back({sx + 8, sx + 8 + w, ty - lineH / 2, ty + lineH / 2});
            if (ty != sy) {
                painter->GetPen()->SetColor(120, 120, 120, 255);
                painter->GetPen()->SetWidth(1);
                painter->DrawLine(sx + 3, sy, sx + 8, ty);
            }
            painter->DrawString(sx + 10, ty, text);
        }
        return true;
    }
};
vtkStandardNewMacro(PointLabels);

void decadeTicks(vtkAxis* axis, double lo, double hi)
{
    vtkNew<vtkDoubleArray> pos;
    vtkNew<vtkStringArray> labels;
    for (int e = int(std::floor(lo)); e <= int(std::ceil(hi)); ++e) {
        pos->InsertNextValue(e);
        labels->InsertNextValue("1e" + std::to_string(e));
    }
    axis->SetCustomTickPositions(pos, labels);
    axis->SetBehavior(vtkAxis::FIXED);
    axis->SetRange(lo, hi);
}

int drawPlot(const std::string& csv, const std::string& png, int width, int height)
{
    std::vector<Point> pts = readCsv(csv);
    double minErr = HUGE_VAL;
    for (const Point& p : pts)
        if (p.err > 0) minErr = std::min(minErr, p.err);
    if (!std::isfinite(minErr)) minErr = 1e-7;
    // Exact rows (error 0, the reference) sit one decade below the smallest error, marked "(exact)".
    const double floorY = std::floor(std::log10(minErr)) - 1;
    double xlo = HUGE_VAL, xhi = -HUGE_VAL, ylo = HUGE_VAL, yhi = -HUGE_VAL;
    for (Point& p : pts) {
        p.exact = p.err == 0;
        p.x = std::log10(p.ns);
        p.y = p.exact ? floorY : std::log10(p.err);
        xlo = std::min(xlo, p.x);
        xhi = std::max(xhi, p.x);
        ylo = std::min(ylo, p.y);
        yhi = std::max(yhi, p.y);
    }
    // Room on the right for the labels of the slowest points.
    xlo = std::floor(xlo - 0.1);
    xhi = std::ceil(xhi + 0.6);
    ylo = std::floor(ylo - 0.3);
    yhi = std::ceil(yhi + 0.3);

    vtkNew<vtkContextView> view;
    view->GetRenderer()->SetBackground(1, 1, 1);
    view->GetRenderWindow()->SetSize(width, height);
    view->GetRenderWindow()->SetOffScreenRendering(1);
    vtkNew<vtkChartXY> chart;
    view->GetScene()->AddItem(chart);
    chart->SetTitle("Max error against run time (log-log); line: Pareto front");
    chart->GetTitleProperties()->SetFontSize(16);

    auto table = [](const std::vector<const Point*>& sel) {
        vtkNew<vtkTable> t;
        vtkNew<vtkFloatArray> x, y;
        x->SetName("log10 ns per voxel");
        y->SetName("log10 max abs error");
        t->AddColumn(x);
        t->AddColumn(y);
        t->SetNumberOfRows(vtkIdType(sel.size()));
        for (size_t i = 0; i < sel.size(); ++i) {
            t->SetValue(vtkIdType(i), 0, sel[i]->x);
            t->SetValue(vtkIdType(i), 1, sel[i]->y);
        }
        return vtkSmartPointer<vtkTable>(t.GetPointer());
    };
    std::vector<const Point*> all, front;
    for (const Point& p : pts) {
        all.push_back(&p);
        if (p.pareto) front.push_back(&p);
    }
    std::sort(front.begin(), front.end(), [](const Point* a, const Point* b) { return a->x < b->x; });
    auto tAll = table(all), tFront = table(front);
    if (front.size() >= 2) {
        vtkPlot* line = chart->AddPlot(vtkChart::LINE);
        line->SetInputData(tFront, 0, 1);
        line->SetColor(220, 60, 40, 255);
        line->SetWidth(2.0);
        line->SetLabel("Pareto front");
    }
    auto points = [&](vtkTable* t, unsigned char r, unsigned char g, unsigned char b, const char* label, int marker,
                      float size) {
        vtkPlot* p = chart->AddPlot(vtkChart::POINTS);
        p->SetInputData(t, 0, 1);
        p->SetColor(r, g, b, 255);
        p->SetLabel(label);
        if (auto* pp = vtkPlotPoints::SafeDownCast(p)) {
            pp->SetMarkerStyle(marker);
            pp->SetMarkerSize(size);
        }
    };
    points(tAll, 40, 90, 200, "paths", vtkPlotPoints::CIRCLE, 8);
    if (!front.empty()) points(tFront, 220, 60, 40, "on the Pareto front", vtkPlotPoints::DIAMOND, 14);
    vtkAxis* xAxis = chart->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* yAxis = chart->GetAxis(vtkAxis::LEFT);
    xAxis->SetTitle("ns per voxel (one thread, whole fractal sum)");
    yAxis->SetTitle("max abs error against double direct");
    decadeTicks(xAxis, xlo, xhi);
    decadeTicks(yAxis, ylo, yhi);
    chart->SetShowLegend(true);
    chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::LEFT);
    chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);

    vtkNew<PointLabels> labels;
    labels->xAxis = xAxis;
    labels->yAxis = yAxis;
    labels->points = pts;
    view->GetScene()->AddItem(labels);

    view->GetRenderWindow()->Render();
    writeWindowPng(view->GetRenderWindow(), png);
    std::cout << "plot " << csv << " (" << pts.size() << " points, " << front.size() << " on the Pareto front) -> " << png << "\n";
    return 0;
}

}  // namespace

std::function<int()> setupPlot(CLI::App& sub, int argc, char** argv)
{
    struct Opts {
        std::string csv, png;
        int width = 1400, height = 900;
    };
    auto o = std::make_shared<Opts>();
    sub.add_option("csv", o->csv, "accuracy.csv written by voxnoise report accuracy")->required();
    sub.add_option("-o,--output", o->png, "PNG to write (default: the CSV with .png)");
    sub.add_option("--width", o->width, "Image width")->capture_default_str()->check(CLI::Range(200, 8192));
    sub.add_option("--height", o->height, "Image height")->capture_default_str()->check(CLI::Range(200, 8192));
    sub.footer("Log-log chart (VTK vtkChartXY): max abs error against ns per voxel, every point labelled, the Pareto\n"
               "front as a line. With no DISPLAY it re-runs itself under xvfb-run (package xvfb).");
    return [o, argc, argv]() -> int {
        readCsv(o->csv);  // bad input is reported before any display is started
        ensureDisplay(argc, argv);
        std::string png = o->png;
        if (png.empty()) {
            const size_t dot = o->csv.rfind('.');
            png = (dot == std::string::npos ? o->csv : o->csv.substr(0, dot)) + ".png";
        }
        return drawPlot(o->csv, png, o->width, o->height);
    };
}

}  // namespace voxnoise::render
