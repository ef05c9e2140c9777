// The shadow builder (src/engine/shadows/impl.hpp): the occluders' BVH (Embree 3).
#include "engine/shadows/impl.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>

#include <glm/geometric.hpp>

#include <clshade/error.hpp>
#include <clshade/reference.hpp>

namespace clshade::detail {

ShadowBuilder::Impl::~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
}

void ShadowBuilder::Impl::fail(const char* what) const {
    const RTCError e = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
    throw Error(std::string("shadows: Embree ") + what + " failed (error " + std::to_string(int(e)) + ")");
}

void ShadowBuilder::Impl::set_occluders(const std::vector<Mesh>& meshes) {
    if (have_scene && occluders.same(meshes)) return;
    if (!device) {
        device = rtcNewDevice("verbose=0");
        if (!device) fail("device creation");
    }
    if (scene) rtcReleaseScene(scene);
    scene = rtcNewScene(device);
    if (!scene) fail("scene creation");
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const Mesh& m : meshes)
        for (const glm::vec3& p : m.positions) {
            lo = glm::min(lo, glm::dvec3(p));
            hi = glm::max(hi, glm::dvec3(p));
        }
    centre = lo.x <= hi.x ? 0.5 * (lo + hi) : glm::dvec3(0.0);
    reach = lo.x <= hi.x ? 0.5 * glm::length(hi - lo) * 1.001 + 1e-30 : 0.0;
    for (const Mesh& m : meshes) {
        const std::size_t nt = m.indices.size() / 3;
        if (nt == 0 || m.positions.empty()) continue;
        RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        if (!g) fail("geometry creation");
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), m.positions.size()));
        auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                  3 * sizeof(unsigned), nt));
        if (!v || !ix) fail("buffer allocation");
        for (std::size_t i = 0; i < m.positions.size(); ++i)
            for (int c = 0; c < 3; ++c) v[3 * i + std::size_t(c)] = float(double(m.positions[i][c]) - centre[c]);
        std::memcpy(ix, m.indices.data(), nt * 3 * sizeof(unsigned));
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) fail("BVH build");
    occluders.positions.clear();
    occluders.indices.clear();
    for (const Mesh& m : meshes) {
        occluders.positions.push_back(m.positions);
        occluders.indices.push_back(m.indices);
    }
    have_scene = true;
    ++generation;
}

} // namespace clshade::detail
