/// @file test_accuracy.cpp  The accuracy report (tools/report/accuracy.h) on a quick run: reference, ordering, Pareto front.
#include "report/accuracy.h"

#include <gtest/gtest.h>

#include <map>

namespace {

using voxnoise::report::AccuracyRow;

const voxnoise::report::AccuracyReport& quickReport()
{
    static const voxnoise::report::AccuracyReport rep = [] {
        voxnoise::report::AccuracyOptions o;
        o.quick = true;
        o.tableRes = {2, 8, 32};
        return voxnoise::report::runAccuracy(o);
    }();
    return rep;
}

std::map<std::string, AccuracyRow> byPath()
{
    std::map<std::string, AccuracyRow> m;
    for (const auto& r : quickReport().rows) m[r.path] = r;
    return m;
}

TEST(Accuracy, ReferenceIsExactAndEveryPathIsMeasured)
{
    const auto m = byPath();
    ASSERT_TRUE(m.count("double direct"));
    EXPECT_TRUE(m.at("double direct").reference);
    EXPECT_EQ(m.at("double direct").maxAbs, 0.0);
    for (const char* p : {"float direct", "float batch", "factored float", "factored double", "rows float batch", "rows double",
                          "table r=2", "table r=32", "band limit on", "half storage"}) {
        ASSERT_TRUE(m.count(p)) << p;
        EXPECT_GT(m.at(p).nsPerPoint, 0.0) << p;
        EXPECT_GE(m.at(p).maxAbs, m.at(p).rms) << p;
        EXPECT_EQ(m.at(p).points, m.at("double direct").points) << p;
    }
}

TEST(Accuracy, ErrorsOrderAsTheArithmeticSays)
{
    const auto m = byPath();
    // Batch stores float(scalar float path) (batch.h contract): the same values up to the final
    // rounding of the double sum to float (half an ulp of a value <= 1, 6e-8).
    EXPECT_NE(m.at("float batch").detail.find("differs from the scalar float path at 0 points"), std::string::npos)
        << m.at("float batch").detail;
    EXPECT_NEAR(m.at("float batch").maxAbs, m.at("float direct").maxAbs, 6e-8);
    // Factored double agrees with direct to 1e-12 (spec); float to 2e-6 per octave sum.
    EXPECT_LT(m.at("factored double").maxAbs, 1e-12);
    EXPECT_LT(m.at("float direct").maxAbs, 1e-5);
    // Rows is the direct sum in another order: double as exact, float as accurate as float direct.
    EXPECT_LT(m.at("rows double").maxAbs, 1e-12);
    EXPECT_LT(m.at("rows float batch").maxAbs, 2.0 * m.at("float direct").maxAbs + 1e-7);
    // The table converges like r^-2: r = 32 is far better than r = 2.
    EXPECT_LT(m.at("table r=32").maxAbs * 20, m.at("table r=2").maxAbs);
    // Half storage rounds to 11 significant bits: worse than float, better than 1e-2.
    EXPECT_GT(m.at("half storage").maxAbs, m.at("float batch").maxAbs);
    EXPECT_LT(m.at("half storage").maxAbs, 1e-2);
}

TEST(Accuracy, ParetoFrontIsTheNonDominatedSet)
{
    std::vector<AccuracyRow> rows(4);
    rows[0].nsPerPoint = 1, rows[0].maxAbs = 1;      // fastest
    rows[1].nsPerPoint = 2, rows[1].maxAbs = 0.5;
    rows[2].nsPerPoint = 3, rows[2].maxAbs = 0.7;    // dominated by row 1
    rows[3].nsPerPoint = 10, rows[3].maxAbs = 0;     // exact
    voxnoise::report::markPareto(rows);
    EXPECT_TRUE(rows[0].pareto);
    EXPECT_TRUE(rows[1].pareto);
    EXPECT_FALSE(rows[2].pareto);
    EXPECT_TRUE(rows[3].pareto);
    // In the real report, the reference (exact) is on the front and at least one other row is too.
    int front = 0;
    for (const auto& r : quickReport().rows) front += r.pareto;
    EXPECT_GE(front, 2);
}

}  // namespace
