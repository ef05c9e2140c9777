// simd_loop.hpp - the loop an HPC programmer writes for the throughput workload in an
// afternoon: structure-of-arrays G-buffer, OpenMP threads over rows; per row, unit N,
// unit V and n.V computed once into row buffers; then per light one `#pragma omp simd`
// loop over the row accumulating six sums (diffuse and specular RGB) with 1/std::sqrt,
// attenuation rd*rd, R.V = 2 (n.L)(n.V) - L.V and an integer shininess (<= 64) by repeated
// squaring (any other: std::pow, vectorised by libmvec); kd, ks and ka applied after the light loop. Compiled with
// -O3 -march=native -mprefer-vector-width=512 -ffast-math -fopenmp (bench/CMakeLists.txt).
#pragma once
#include <clshade/gbuffer.hpp>
#include <clshade/scene.hpp>

namespace clshade::bench::simd_loop {
/// Point lights with 1/d^2 of `scene`, material 0, Phong, shininess an integer <= 64
/// (repeated squaring) or any other (std::pow); background (zero normal) pixels get the scene's background. 3 floats per
/// pixel into out (unpadded, row-major).
void shade(const GBuffer& g, const Scene& scene, float* out);
/// The flags this file was compiled with.
const char* flags();
} // namespace clshade::bench::simd_loop
