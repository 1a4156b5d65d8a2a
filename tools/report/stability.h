/// @file stability.h  `voxnoise report stability`: stiff and extreme cases, each with the property it must keep.
///
/// The suite is a list of cases; each case measures one thing and gives one or more rows
/// (property, measured value, pass/fail).  tests/reports runs every case as its own test, and
/// `voxnoise report stability` runs them all and writes stability.md / stability.csv.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::report {

struct StabilityRow {
    std::string id;        ///< case id and item, e.g. "coords/float-vs-double/1e9"
    std::string property;  ///< what must hold
    std::string value;     ///< what was measured
    bool pass = false;
};

/// What the cases need from outside: the voxnoise binary (CLI rows), a scratch folder, a GL context.
struct StabilityContext {
    std::string voxnoiseExe;  ///< path of the voxnoise executable (the CLI rows run it)
    std::string scratchDir;   ///< writable folder for scene files
    bool gpu = true;          ///< run the GPU rows (when gpu/ is compiled in)
    std::shared_ptr<void> gl; ///< the OSMesa context, made on first use
};

struct StabilityCase {
    std::string id;
    std::string group;
    std::function<std::vector<StabilityRow>(StabilityContext&)> run;
};

/// Every case, in report order.
const std::vector<StabilityCase>& stabilityCases();

/// Runs one case; an exception becomes a failing row that names it.
std::vector<StabilityRow> runStabilityCase(const StabilityCase& c, StabilityContext& ctx);

/// stability.csv (id,group,property,value,pass) and stability.md, with @a header lines on top of the .md.
void writeStabilityFiles(const std::vector<std::pair<std::string, StabilityRow>>& rows, const std::string& dir,
                         const std::string& header);

/// Whether this build has gpu/ (the GPU rows run only then).
bool stabilityHasGpu();

}  // namespace voxnoise::report
