// omp_glm.hpp - the workload as a user would write it in C++: OpenMP over rows,
// glm::vec3, std::pow. Compiled twice (bench/CMakeLists.txt): with the project's
// Release flags only (omp_glm_generic) and with -march=native added (omp_glm_native),
// because PoCL compiles the kernels for the host CPU's ISA (AVX-512) and a fair
// comparison shows both.
#pragma once
#include <clshade/gbuffer.hpp>
#include <clshade/scene.hpp>

namespace clshade::bench {
namespace omp_glm_generic {
/// Point lights with 1/d^2 of `scene`, material 0, Phong; 3 floats per pixel into out.
void shade(const GBuffer& g, const Scene& scene, float* out);
/// Reads the 6 float planes, writes 3 floats per pixel (a bandwidth probe with the
/// kernel's memory traffic and almost no arithmetic).
void stream_probe(const GBuffer& g, float* out);
} // namespace omp_glm_generic
namespace omp_glm_native {
void shade(const GBuffer& g, const Scene& scene, float* out);
void stream_probe(const GBuffer& g, float* out);
} // namespace omp_glm_native
} // namespace clshade::bench
