#include "support/blender_render.hpp"

#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <glm/geometric.hpp>

namespace clshade::testsupport {

namespace {

const glm::dvec3 kEye(0.0, 1.0, 4.2);
const glm::dvec3 kTarget(0.0, 0.35, 0.0);
constexpr double kTanHalfFov = 0.3153; // tan(17.5 deg): a 35 degree vertical field of view

struct Hit {
    bool hit = false;
    double t = 0;
    glm::dvec3 P{0.0}, N{0.0}, kd{0.0}, ks{0.0};
    std::uint32_t material = 0;
};

struct Sphere {
    glm::dvec3 c;
    double r;
    std::uint32_t material;
    glm::dvec3 kd, ks;
};
const Sphere kSpheres[2] = {{{-0.75, 0.5, 0.0}, 0.5, 0, {0.8, 0.35, 0.2}, {0.6, 0.6, 0.6}},
                            {{0.8, 0.45, -0.4}, 0.45, 1, {0.2, 0.45, 0.85}, {0.3, 0.3, 0.5}}};

/// The nearest hit of the ray through frame point (u, v) (pixels, y down).
Hit trace(double u, double v, int frame_w, int frame_h) {
    const glm::dvec3 f = glm::normalize(kTarget - kEye);
    const glm::dvec3 r = glm::normalize(glm::cross(f, glm::dvec3(0, 1, 0)));
    const glm::dvec3 up = glm::cross(r, f);
    const double aspect = double(frame_w) / double(frame_h);
    const double x = (2.0 * u / frame_w - 1.0) * aspect * kTanHalfFov;
    const double y = (1.0 - 2.0 * v / frame_h) * kTanHalfFov;
    const glm::dvec3 d = glm::normalize(f + x * r + y * up);
    Hit best;
    for (const Sphere& s : kSpheres) {
        const glm::dvec3 oc = kEye - s.c;
        const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - s.r * s.r, disc = b * b - c;
        if (disc < 0) continue;
        const double t = -b - std::sqrt(disc);
        if (t <= 0 || (best.hit && t >= best.t)) continue;
        best.hit = true;
        best.t = t;
        best.P = kEye + t * d;
        best.N = (best.P - s.c) / s.r;
        best.material = s.material;
        best.kd = s.kd;
        best.ks = s.ks;
    }
    if (d.y < 0) { // the plane y = 0, |x| < 2.5, -3 < z < 1.5
        const double t = -kEye.y / d.y;
        const glm::dvec3 P = kEye + t * d;
        if (std::fabs(P.x) < 2.5 && P.z > -3.0 && P.z < 1.5 && (!best.hit || t < best.t)) {
            best.hit = true;
            best.t = t;
            best.P = P;
            best.N = glm::dvec3(0, 1, 0);
            best.material = 2;
            const bool odd = (int(std::floor(P.x * 2.0)) + int(std::floor(P.z * 2.0))) & 1;
            best.kd = odd ? glm::dvec3(0.6) : glm::dvec3(0.35, 0.35, 0.3);
            best.ks = glm::dvec3(0.05);
        }
    }
    return best;
}

} // namespace

Scene blender_scene() {
    Scene s;
    s.eye = kEye;
    s.ambient = glm::dvec3(0.08);
    s.background = glm::dvec3(0.0);
    s.lights = {Light::directional({-0.4, -1.0, -0.5}, {0.8, 0.8, 0.8}), Light::point({1.5, 2.5, 2.0}, {6, 5.5, 5}),
                Light::point({-2.0, 1.5, 1.0}, {2, 2, 3})};
    s.materials = {Material::plastic({0.8, 0.35, 0.2}, 24), Material::plastic({0.2, 0.45, 0.85}, 24),
                   Material::plastic({0.5, 0.5, 0.5}, 24)};
    return s;
}

BlenderRender blender_render(int frame_w, int frame_h, const Window& window) {
    BlenderRender r;
    r.frame = Window{0, 0, frame_w, frame_h};
    r.window = window;
    const int w = window.width, h = window.height;
    r.samples = GBuffer(2 * w, 2 * h, true, false);
    r.samples.add_kd();
    r.samples.add_ks();
    r.filtered = GBuffer(w, h, true, false);
    r.filtered.add_alpha();
    r.filtered.add_kd();
    r.filtered.add_ks();
    r.filtered.origin_x = window.x;
    r.filtered.origin_y = window.y;
    r.filtered.display = r.frame;
    r.hits.assign(std::size_t(w) * std::size_t(h), 0);
    r.one_object.assign(std::size_t(w) * std::size_t(h), true);
    GBuffer& s = r.samples;
    GBuffer& f = r.filtered;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = f.index(x, y);
            glm::dvec3 N(0.0), kd(0.0), ks(0.0);
            int hits = 0;
            int first_material = -1;
            for (int sy = 0; sy < 2; ++sy)
                for (int sx = 0; sx < 2; ++sx) {
                    const Hit hit = trace(window.x + x + 0.25 + 0.5 * sx, window.y + y + 0.25 + 0.5 * sy, frame_w,
                                          frame_h);
                    const std::size_t j = s.index(2 * x + sx, 2 * y + sy);
                    if (!hit.hit) {
                        r.one_object[i] = false;
                        continue;
                    }
                    s.px[j] = float(hit.P.x); s.py[j] = float(hit.P.y); s.pz[j] = float(hit.P.z);
                    s.nx[j] = float(hit.N.x); s.ny[j] = float(hit.N.y); s.nz[j] = float(hit.N.z);
                    s.material[j] = hit.material;
                    s.kd_r[j] = float(hit.kd.x); s.kd_g[j] = float(hit.kd.y); s.kd_b[j] = float(hit.kd.z);
                    s.ks_r[j] = float(hit.ks.x); s.ks_g[j] = float(hit.ks.y); s.ks_b[j] = float(hit.ks.z);
                    if (first_material < 0) first_material = int(hit.material);
                    else if (int(hit.material) != first_material) r.one_object[i] = false;
                    // The filter sums what the samples hold, in float as a renderer's does;
                    // the position is the first sample's, unfiltered (as Cycles writes it).
                    N += glm::dvec3(s.nx[j], s.ny[j], s.nz[j]);
                    kd += glm::dvec3(s.kd_r[j], s.kd_g[j], s.kd_b[j]);
                    ks += glm::dvec3(s.ks_r[j], s.ks_g[j], s.ks_b[j]);
                    ++hits;
                }
            r.hits[i] = hits;
            f.alpha[i] = float(hits) / 4.0f;
            N /= 4.0; kd /= 4.0; ks /= 4.0;
            // The first sample's position: (0, 0, 0) where it missed, whatever the others hit.
            const std::size_t first = s.index(2 * x, 2 * y);
            f.px[i] = s.px[first]; f.py[i] = s.py[first]; f.pz[i] = s.pz[first];
            f.nx[i] = float(N.x); f.ny[i] = float(N.y); f.nz[i] = float(N.z);
            f.kd_r[i] = float(kd.x); f.kd_g[i] = float(kd.y); f.kd_b[i] = float(kd.z);
            f.ks_r[i] = float(ks.x); f.ks_g[i] = float(ks.y); f.ks_b[i] = float(ks.z);
            f.material[i] = first_material < 0 ? 0u : std::uint32_t(first_material);
        }
    return r;
}

namespace {

struct Plane {
    std::string pass, comp; ///< "Position", "X"
    OIIO::TypeDesc type;
    std::vector<float> values;
};

std::vector<Plane> planes_of(const BlenderRender& r, bool half, double kd_scale) {
    const GBuffer& g = r.filtered;
    const std::size_t n = g.pixel_count();
    const OIIO::TypeDesc t = half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
    auto v = [n](const AlignedVector<float>& a, double k = 1.0) {
        std::vector<float> o(n);
        for (std::size_t i = 0; i < n; ++i) o[i] = float(a[i] * k);
        return o;
    };
    std::vector<float> depth(n), index(n);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec3 P(g.px[i], g.py[i], g.pz[i]);
        const bool written = P != glm::dvec3(0.0); // depth, like the position, from the first sample
        depth[i] = written ? float(glm::length(P - kEye)) : 0.0f;
        index[i] = float(g.material[i]);
    }
    const OIIO::TypeDesc h = OIIO::TypeDesc::HALF, fl = OIIO::TypeDesc::FLOAT;
    return {{"Combined", "R", h, v(g.kd_r, kd_scale)}, {"Combined", "G", h, v(g.kd_g, kd_scale)},
            {"Combined", "B", h, v(g.kd_b, kd_scale)}, {"Combined", "A", h, v(g.alpha)},
            {"Position", "X", t, v(g.px)},             {"Position", "Y", t, v(g.py)},
            {"Position", "Z", t, v(g.pz)},             {"Normal", "X", t, v(g.nx)},
            {"Normal", "Y", t, v(g.ny)},               {"Normal", "Z", t, v(g.nz)},
            {"Depth", "Z", fl, depth},                 {"IndexMA", "X", fl, index},
            {"DiffCol", "R", t, v(g.kd_r, kd_scale)},  {"DiffCol", "G", t, v(g.kd_g, kd_scale)},
            {"DiffCol", "B", t, v(g.kd_b, kd_scale)},  {"GlossCol", "R", t, v(g.ks_r)},
            {"GlossCol", "G", t, v(g.ks_g)},           {"GlossCol", "B", t, v(g.ks_b)}};
}

struct Part {
    OIIO::ImageSpec spec;
    std::vector<const Plane*> planes;
};

std::vector<unsigned char> interleave(const Part& p, std::size_t n) {
    const std::size_t bytes = p.spec.pixel_bytes(true);
    std::vector<unsigned char> data(n * bytes);
    for (std::size_t i = 0; i < n; ++i) {
        unsigned char* d = data.data() + i * bytes;
        for (const Plane* pl : p.planes) {
            if (pl->type == OIIO::TypeDesc::HALF) {
                const Imath::half hv(pl->values[i]);
                std::memcpy(d, &hv, 2);
                d += 2;
            } else {
                std::memcpy(d, &pl->values[i], 4);
                d += 4;
            }
        }
    }
    return data;
}

} // namespace

void write_blender_exr(const std::string& path, const BlenderRender& r, const BlenderLayout& layout) {
    struct Layer {
        std::string name;
        std::vector<Plane> planes;
    };
    std::vector<Layer> layers{{layout.layer, planes_of(r, layout.half, 1.0)}};
    if (layout.two_layers) layers.push_back({"Layer2", planes_of(r, layout.half, 0.5)});

    auto base_spec = [&] {
        OIIO::ImageSpec spec(r.window.width, r.window.height, 0, OIIO::TypeDesc::FLOAT);
        spec.x = r.window.x;
        spec.y = r.window.y;
        spec.full_x = r.frame.x;
        spec.full_y = r.frame.y;
        spec.full_width = r.frame.width;
        spec.full_height = r.frame.height;
        spec.channelnames.clear();
        spec.channelformats.clear();
        spec.nchannels = 0;
        spec.alpha_channel = -1;
        spec.attribute("compression", layout.compression);
        return spec;
    };
    std::vector<Part> parts;
    if (layout.parts == BlenderLayout::Parts::Single) parts.push_back({base_spec(), {}});
    for (const Layer& l : layers)
        for (const Plane& p : l.planes) {
            const std::string part_name = l.name + "." + p.pass;
            Part* part = &parts.front();
            if (layout.parts != BlenderLayout::Parts::Single) {
                part = nullptr;
                for (Part& q : parts)
                    if (q.spec.get_string_attribute("oiio:subimagename") == part_name) part = &q;
                if (!part) {
                    parts.push_back({base_spec(), {}});
                    part = &parts.back();
                    part->spec.attribute("oiio:subimagename", part_name);
                }
            }
            const bool short_names = layout.parts == BlenderLayout::Parts::ShortNames;
            part->spec.channelnames.push_back(short_names ? p.comp : part_name + "." + p.comp);
            part->spec.channelformats.push_back(p.type);
            part->spec.nchannels = int(part->spec.channelnames.size());
            part->planes.push_back(&p);
        }
    for (Part& p : parts) p.spec.format = OIIO::TypeDesc::FLOAT;

    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw std::runtime_error("cannot create " + path);
    std::vector<OIIO::ImageSpec> specs;
    for (const Part& p : parts) specs.push_back(p.spec);
    const std::size_t n = r.filtered.pixel_count();
    if (parts.size() == 1) {
        if (!out->open(path, specs[0])) throw std::runtime_error(out->geterror());
    } else if (!out->open(path, int(specs.size()), specs.data())) {
        throw std::runtime_error(out->geterror());
    }
    for (std::size_t k = 0; k < parts.size(); ++k) {
        if (k > 0 && !out->open(path, specs[k], OIIO::ImageOutput::AppendSubimage))
            throw std::runtime_error(out->geterror());
        const std::vector<unsigned char> data = interleave(parts[k], n);
        if (!out->write_image(OIIO::TypeDesc::UNKNOWN, data.data())) throw std::runtime_error(out->geterror());
    }
    if (!out->close()) throw std::runtime_error(out->geterror());
}

} // namespace clshade::testsupport
