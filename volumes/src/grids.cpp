/// @file grids.cpp  The grid channels of a frame (density, temperature, velocity) and their producers.
#include "grids.h"
#include "vdb_serialize.h"


namespace voxnoise::volumes::detail {

namespace {

/// The density: the fill's own values.
const float* densityLeaf(const FrameProducers&, const LeafInput& in, float*) { return in.density; }

/// The temperature: the shape envelope e at the active voxels.
const float* temperatureLeaf(const FrameProducers&, const LeafInput& in, float* out)
{
    for (int v = 0; v < 512; ++v) out[v] = (in.mask[v >> 6] >> (v & 63)) & 1 ? float(in.envelope[v]) : 0.0f;
    return out;
}

/// The velocity: curl noise at the active voxels (velocity.h).
const float* velocityLeaf(const FrameProducers& p, const LeafInput& in, float* out)
{
    const int64_t o[3] = {in.origin.x(), in.origin.y(), in.origin.z()};
    p.velocity->leafVelocity(o, in.mask, out);
    return out;
}

bool always(const Scene&) { return true; }
bool temperatureOn(const Scene& s) { return s.temperature; }
bool velocityOn(const Scene& s) { return s.velocity; }

}  // namespace

const std::vector<GridChannel>& gridChannels()
{
    // Blender 3.4 reads density and temperature as fog volumes and velocity as a vector grid of
    // class unknown; velocity is never made a tile (curl noise is never constant over a leaf).
    static const std::vector<GridChannel> rows = {
        {"density", ValueType::Float, openvdb::GRID_FOG_VOLUME, true, nullptr, always, densityLeaf, nullptr},
        {"temperature", ValueType::Float, openvdb::GRID_FOG_VOLUME, true, nullptr, temperatureOn, temperatureLeaf, nullptr},
        {kVelocityGridName, ValueType::Vec3s, openvdb::GRID_UNKNOWN, false, "world units per second", velocityOn, velocityLeaf,
         &FrameStats::velocityCpuSeconds},
    };
    return rows;
}

std::vector<const GridChannel*> channelsOf(const Scene& s)
{
    std::vector<const GridChannel*> on;
    for (const GridChannel& c : gridChannels())
        if (c.enabled(s)) on.push_back(&c);
    return on;
}

std::string gridName(const GridChannel& c, const Scene& s) { return &c == &gridChannels()[0] ? s.grid : c.name; }

FrameProducers::FrameProducers(const Scene& s, int frame, FrameStats& st)
{
    if (!s.velocity) return;
    velocity = std::make_unique<VelocityModel>(s, frame);
    st.velocityOctaves = velocity->potential().octavesEvaluated();
    st.velocityOctavesRequested = velocity->potential().octavesRequested();
}

FrameProducers::~FrameProducers() = default;

double heldBytesPerLeaf(const Scene& s, bool ahead)
{
    // Serialised in the fill: the leaf node without values, its bytes and 48 bytes of bookkeeping
    // (candidate origin, pointer, byte span, tile value).  Otherwise the leaf with its values, 128
    // bytes for the internal nodes' share and allocator overhead, and the writer's compressed copy.
    double bytes = 0;
    for (const GridChannel* c : channelsOf(s)) {
        const int k = components(c->type);
        const double node = double(c->type == ValueType::Vec3s ? sizeof(Vec3Leaf) : sizeof(FloatLeaf));
        bytes += ahead ? node + double(maxLeafBytes(k)) + 48 : node + 512.0 * 4 * k + 128 + double(maxLeafBytes(k));
    }
    return bytes;
}

double maxLeafBytesOf(const Scene& s)
{
    double bytes = 0;
    for (const GridChannel* c : channelsOf(s)) bytes += double(maxLeafBytes(components(c->type)));
    return bytes;
}

}  // namespace voxnoise::volumes::detail
