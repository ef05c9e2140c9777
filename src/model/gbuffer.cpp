#include <clshade/gbuffer.hpp>

namespace clshade {

GBuffer::GBuffer(int w, int h, bool with_material, bool with_coverage) : width(w), height(h) {
    const std::size_t n = padded_pixels(pixel_count());
    for (auto* a : {&px, &py, &pz, &nx, &ny, &nz}) a->assign(n, 0.0f);
    if (with_material) material.assign(n, 0u);
    if (with_coverage) coverage.assign(n, 0.0f);
}

bool GBuffer::is_background(std::size_t i) const {
    if (!alpha.empty() && !(alpha[i] > 0.0f)) return true;
    if (!coverage.empty() && !(coverage[i] > 0.0f)) return true;
    return nx[i] == 0.0f && ny[i] == 0.0f && nz[i] == 0.0f;
}

void GBuffer::add_alpha() { alpha.assign(padded_pixels(pixel_count()), 0.0f); }
void GBuffer::add_kd() {
    for (auto* a : {&kd_r, &kd_g, &kd_b}) a->assign(padded_pixels(pixel_count()), 0.0f);
}
void GBuffer::add_ks() {
    for (auto* a : {&ks_r, &ks_g, &ks_b}) a->assign(padded_pixels(pixel_count()), 0.0f);
}

} // namespace clshade
