// bench_outputs: what the output format costs a batch, beside the floor of reading and
// writing the same files with OpenImageIO alone on the same cores; the kernel's time
// inside `clshade shade` against the library's; and what split outputs cost the kernel.
//
// Batch: frames/s of read (G-buffer, and with --keep-channels the input's channels,
// from one decode) -> shade -> write, the next frame read while this one is shaded and
// written, the reader paused while the kernel runs (as `clshade shade` does), for float
// zip, half zip, half piz, half dwaa, --keep-channels on a 20-channel Blender-style
// input, and RGBA outputs from the Blender-style inputs' alpha (issue 12). Floor: the
// same pipeline with OpenImageIO alone: read every channel of the input as stored,
// write an output of the same channels, types, codec and pixel values (the batch's
// results, shaded beforehand; no shading). Batch and floor alternate, `reps` times;
// the other processes' CPU use is shown. Goal: batch >= 0.9 x floor.
// Kernel in the batch: `clshade shade --json` (the CLI itself) at 1080p, 64 lights:
// its per-frame kernel_ms against Engine::shade alone on the same frame (goal: within
// 10%), with and without --read-during-kernel, and its steady per-frame wall time
// beside the floor's for the same files.
// AOVs: kernel ms at 1080p, 8 point lights, beauty alone vs diffuse + specular + 8
// per-light layers (goal: within 1.5x), the layers in float and in half
// (AovRequest::half), on a synthetic G-buffer of one material and on the default
// scene's (bench_shadows' lights), beside a pure-store probe of the same bytes (StoreProbe) in
// several layouts of the layers (a stream each, written layer by layer or group by
// group; 5, 2 and 1 streams of layers blocked by group) and the floor each gives; kernel
// time and PoCL's worker threads' CPU time a call.
//
//   bench_outputs [--quick] [--out DIR] [--aov-only]
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <future>
#include <memory>
#include <mutex>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <clshade/batch.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>
#include <clshade/scene_io.hpp>

#include "bench_util.hpp"
#include "engine/opencl.hpp"

using namespace clshade;
using namespace clshade::bench;
using OIIO::TypeDesc;

namespace {

/// A 1080p G-buffer: a sphere (positions and normals) over background, and with
/// `blender` 20 channels in all (Blender's pass names, other passes half; Combined.A
/// is the coverage, 1 on the sphere, 0 elsewhere), with `alpha` an A channel. Written with zip, as renderers write.
void write_input(const std::string& path, int w, int h, bool blender, bool alpha, float shift) {
    std::vector<std::string> names;
    std::vector<TypeDesc> types;
    const std::string P = blender ? "ViewLayer.Position." : "P.", N = blender ? "ViewLayer.Normal." : "N.";
    for (const char* c : {"X", "Y", "Z"}) names.push_back(P + c), types.push_back(TypeDesc::FLOAT);
    for (const char* c : {"X", "Y", "Z"}) names.push_back(N + c), types.push_back(TypeDesc::FLOAT);
    if (blender)
        for (const char* n : {"Combined.R", "Combined.G", "Combined.B", "Combined.A", "Depth.Z", "DiffCol.R",
                              "DiffCol.G", "DiffCol.B", "GlossCol.R", "GlossCol.G", "GlossCol.B", "Emit.R",
                              "Emit.G", "IndexMA.X"})
            names.push_back(std::string("ViewLayer.") + n), types.push_back(TypeDesc::HALF);
    if (alpha) names.push_back("A"), types.push_back(TypeDesc::HALF);
    OIIO::ImageSpec spec(w, h, int(names.size()), TypeDesc::FLOAT);
    spec.channelnames = names;
    spec.channelformats = types;
    spec.attribute("compression", "zip");
    spec.attribute("renderer", "bench_outputs");
    const std::size_t px = spec.pixel_bytes(true);
    std::vector<unsigned char> data(std::size_t(w) * std::size_t(h) * px);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            unsigned char* p = data.data() + (std::size_t(y) * std::size_t(w) + std::size_t(x)) * px;
            const float u = (float(x) + 0.5f) / float(h) * 2 - float(w) / float(h) + shift, v = 1 - (float(y) + 0.5f) / float(h) * 2;
            const float r2 = u * u + v * v, z = r2 < 1 ? std::sqrt(1 - r2) : 0.0f;
            const float f[6] = {u, v, z, r2 < 1 ? u : 0, r2 < 1 ? v : 0, z};
            std::memcpy(p, f, sizeof f);
            p += sizeof f;
            for (std::size_t c = 6; c < names.size(); ++c) {
                const bool index = names[c] == "ViewLayer.IndexMA.X",
                           a = (c + 1 == names.size() && alpha) || names[c] == "ViewLayer.Combined.A";
                const Imath::half hv(a ? (r2 < 1 ? 1.0f : 0.0f) : index ? 0.0f : 0.5f * std::fabs(u) * float(c % 3));
                std::memcpy(p, &hv, 2);
                p += 2;
            }
        }
    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->open(path, spec) || !out->write_image(TypeDesc::UNKNOWN, data.data()) || !out->close())
        throw std::runtime_error(path + ": cannot write the input");
}

Scene bench_scene(int n_lights) {
    Scene s;
    s.eye = {0, 0, 4};
    s.ambient = dvec3(0.05);
    for (int j = 0; j < n_lights; ++j) {
        const double a = 6.2831853 * j / n_lights;
        s.lights.push_back(Light::point({2 * std::cos(a), 2 * std::sin(a), 2.5}, dvec3(2.0), {0.2, 0.1, 0.2}));
        s.lights.back().name = "l" + std::to_string(j);
    }
    s.materials = {Material{{0.2, 0.2, 0.2}, {0.7, 0.5, 0.3}, {0.4, 0.4, 0.4}, 24}};
    return s;
}

struct Config {
    std::string name;
    OutputOptions output;
    bool blender = false; ///< the 20-channel Blender-style inputs (alpha, DiffCol, GlossCol)
    bool keep = false;
};

/// Time spent per stage, summed over the frames (the stages overlap: read runs beside
/// the rest).
struct Stages {
    std::atomic<double> read{0}, work{0};
    void add(std::atomic<double>& a, double v) {
        double cur = a.load();
        while (!a.compare_exchange_weak(cur, cur + v)) {}
    }
};

/// The next frame read on a thread while `work` handles this one. Returns the wall
/// seconds; `done` gets the seconds since the start at which each frame was done.
template <class Read, class Work>
double pipelined_seconds(const std::vector<std::string>& inputs, Read&& read, Work&& work,
                         std::vector<double>* done = nullptr) {
    const auto t0 = Clock::now();
    auto next = std::async(std::launch::async, read, inputs[0]);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
        auto frame = next.get();
        if (k + 1 < inputs.size()) next = std::async(std::launch::async, read, inputs[k + 1]);
        work(k, frame);
        if (done) done->push_back(ms_since(t0) / 1e3);
    }
    return ms_since(t0) / 1e3;
}

/// A frame as the floor reads it: every part's channels as stored.
struct Raw {
    OIIO::ImageSpec spec;
    std::unique_ptr<unsigned char[]> px; // not zeroed first: the decoder fills it
};

Raw floor_read(const std::string& p) {
    auto in = OIIO::ImageInput::open(p);
    if (!in) throw std::runtime_error(p + ": cannot open");
    Raw r{in->spec(), {}};
    r.px.reset(new unsigned char[r.spec.image_bytes(true)]);
    if (!in->read_image(0, 0, 0, r.spec.nchannels, TypeDesc::UNKNOWN, r.px.get()))
        throw std::runtime_error(p + ": cannot read");
    return r;
}

/// The result's pixels as the floor hands them to OpenImageIO: R, G, B (, A)
/// interleaved, float (OIIO converts to half where the output is half).
std::vector<float> interleaved(const Image& img) {
    const std::size_t n = img.pixel_count(), c = img.alpha.empty() ? 3 : 4;
    std::vector<float> v(n * c);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < 3; ++k) v[i * c + k] = img.rgb[3 * i + k];
        if (c == 4) v[i * c + 3] = img.alpha[i];
    }
    return v;
}

/// The floor's write: the same file the batch writes (the same channels, types, codec
/// and pixel values), with OpenImageIO alone. Plain: the result as float, converted by
/// OIIO; kept: the input's channels as stored, then the result's, one native buffer.
void floor_write(const std::string& path, const Raw& r, const std::vector<float>& result, int result_ch,
                 const Config& cf) {
    const TypeDesc rt = cf.output.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    OIIO::ImageSpec s(r.spec.width, r.spec.height, result_ch, rt);
    static const char* const kRGBA[] = {"R", "G", "B", "A"};
    s.channelnames.clear();
    for (int c = 0; c < result_ch; ++c) s.channelnames.push_back(kRGBA[c]);
    std::unique_ptr<unsigned char[]> buf;
    const void* data = result.data();
    TypeDesc type = TypeDesc::FLOAT;
    if (cf.keep) {
        s = r.spec;
        std::vector<TypeDesc> f = s.channelformats;
        if (int(f.size()) != s.nchannels) f.assign(std::size_t(s.nchannels), s.format);
        for (int c = 0; c < result_ch; ++c) s.channelnames.push_back(std::string("relit.") + kRGBA[c]), f.push_back(rt);
        s.nchannels = int(s.channelnames.size());
        s.channelformats = f;
        const std::size_t in_b = r.spec.pixel_bytes(true), out_b = in_b + std::size_t(result_ch) * rt.size();
        const std::size_t n = std::size_t(r.spec.width) * std::size_t(r.spec.height);
        buf.reset(new unsigned char[n * out_b]);
        for (std::size_t i = 0; i < n; ++i) {
            unsigned char* d = buf.get() + i * out_b;
            std::memcpy(d, r.px.get() + i * in_b, in_b);
            const float* v = result.data() + i * std::size_t(result_ch);
            if (cf.output.half) {
                Imath::half hv[4];
                for (int c = 0; c < result_ch; ++c) hv[c] = Imath::half(v[c]);
                std::memcpy(d + in_b, hv, std::size_t(result_ch) * 2);
            } else {
                std::memcpy(d + in_b, v, std::size_t(result_ch) * 4);
            }
        }
        data = buf.get();
        type = TypeDesc::UNKNOWN;
    }
    s.attribute("compression", to_string(cf.output.compression.value_or(Compression::Zip)));
    auto o = OIIO::ImageOutput::create(path);
    if (!o || !o->open(path, s) || !o->write_image(type, data) || !o->close())
        throw std::runtime_error(path + ": cannot write");
}

struct Measured {
    double batch_fps, floor_fps;
    double read_ms, work_ms, floor_read_ms, floor_work_ms; // per frame, summed stages
};

/// One alternation: the batch (clshade::Batch, what `clshade shade` runs: one decode per
/// frame, the reader paused while the kernel runs), then the floor on the same inputs
/// writing the same outputs.
Measured measure(const Config& cf, const std::vector<std::string>& inputs, const std::vector<std::vector<float>>& results,
                 int result_ch, Engine& engine, const Scene& scene, const std::string& dir) {
    const double frames = double(inputs.size());
    Stages bs, fs;
    std::vector<BatchFrame> list;
    for (std::size_t k = 0; k < inputs.size(); ++k)
        list.push_back({k, inputs[k], dir + "/out_" + std::to_string(k) + ".exr", 0});
    BatchOptions bo;
    bo.output = cf.output;
    bo.keep_channels = cf.keep;
    const Batch batch(std::move(list), {BatchScene{scene, {}}}, bo);
    const auto t_batch = Clock::now();
    const BatchResult br = batch.run(engine);
    const double batch_s = ms_since(t_batch) / 1e3;
    for (const FrameRecord& r : br.records)
        if (r.status != FrameStatus::Ok) throw std::runtime_error("batch: " + r.error);
    for (const FrameRecord& r : br.records) {
        bs.add(bs.read, r.read_ms);
        bs.add(bs.work, r.shade_ms + r.write_ms);
    }
    const double floor_s = pipelined_seconds(
        inputs,
        [&](const std::string& p) {
            const auto t0 = Clock::now();
            Raw r = floor_read(p);
            fs.add(fs.read, ms_since(t0));
            return r;
        },
        [&](std::size_t k, Raw& r) {
            const auto t0 = Clock::now();
            floor_write(dir + "/floor_" + std::to_string(k) + ".exr", r, results[k], result_ch, cf);
            fs.add(fs.work, ms_since(t0));
        });
    return {frames / batch_s, frames / floor_s, bs.read / frames, bs.work / frames, fs.read / frames, fs.work / frames};
}

/// A pure-store probe on the engine's device (the same PoCL threads and streaming
/// stores as the shading kernel, its dispatch shape: one work-item per 32 runs of
/// 2 x 16 pixels): reads the six position and normal planes, writes an RGB float image
/// and `layers` more RGB layers (float, or half bits), no shading. Its time is what
/// those bytes cost on this machine now.
class StoreProbe {
public:
    StoreProbe(const DeviceInfo& device, const GBuffer& g, int max_layers) : npix_(g.pixel_count()) {
        std::vector<cl::Platform> platforms;
        cl::Platform::get(&platforms);
        for (cl::Platform& p : platforms) {
            std::vector<cl::Device> ds;
            p.getDevices(CL_DEVICE_TYPE_ALL, &ds);
            for (cl::Device& d : ds)
                if (d.getInfo<CL_DEVICE_NAME>() == device.name && device_() == nullptr) device_ = d;
        }
        if (device_() == nullptr) throw std::runtime_error("store probe: no device " + device.name);
        ctx_ = cl::Context(device_);
        queue_ = cl::CommandQueue(ctx_, device_, CL_QUEUE_PROFILING_ENABLE);
        const float* planes[6] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()};
        for (int c = 0; c < 6; ++c)
            in_[c] = cl::Buffer(ctx_, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, padded_pixels(npix_) * 4,
                                const_cast<float*>(planes[c]));
        out_.resize(3 * padded_pixels(npix_));
        stride_ = (3 * padded_pixels(npix_) + 15) / 16 * 16; // the engine's stride (64 bytes)
        aov_.resize(stride_ * std::size_t(max_layers));
        out_b_ = cl::Buffer(ctx_, CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR, out_.size() * 4, out_.data());
        aov_b_ = cl::Buffer(ctx_, CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR, aov_.size() * 4, aov_.data());
    }

    /// Kernel ms of one run writing `layers` layers besides the image; `blocked`: the
    /// layers in one stream (per 16 pixels, every layer's 48 channels in turn), else each
    /// layer a stream of its own.
    double run(int layers, bool half, int blocked = 0, bool groupwise = false) {
        groupwise = groupwise || blocked > 0;
        const std::string key = std::to_string(layers) + (half ? "h" : "f") + std::to_string(blocked) + (groupwise ? "g" : "");
        auto it = kernels_.find(key);
        if (it == kernels_.end()) {
            cl::Program p(ctx_, source());
            p.build({device_}, ("-DLAYERS=" + std::to_string(layers) + " -DHALF=" + (half ? "1" : "0") +
                                " -DBLOCKED=" + std::to_string(blocked) + " -DGROUPWISE=" + (groupwise ? "1" : "0"))
                                   .c_str());
            it = kernels_.emplace(key, cl::Kernel(p, "store_probe")).first;
        }
        cl::Kernel& k = it->second;
        for (int c = 0; c < 6; ++c) k.setArg(cl_uint(c), in_[c]);
        k.setArg(6, out_b_);
        k.setArg(7, aov_b_);
        k.setArg(8, cl_uint(half ? 2 * stride_ : stride_));
        k.setArg(9, cl_uint(npix_));
        const std::size_t per_item = 32 * 32, items = (npix_ + per_item - 1) / per_item;
        cl::Event e;
        queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(items), cl::NDRange(1), nullptr, &e);
        e.wait();
        return double(e.getProfilingInfo<CL_PROFILING_COMMAND_END>() - e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
               1e-6;
    }

private:
    static std::string source() {
        return R"CL(
typedef float16 floatV;
typedef ushort16 ushortV;
#define NT(v, p) __builtin_nontemporal_store((v), (p))
__kernel void store_probe(__global const float* px, __global const float* py, __global const float* pz,
                          __global const float* nx, __global const float* ny, __global const float* nz,
                          __global float* out, __global float* aov, const uint stride, const uint npix) {
    for (int c = 0; c < 32; ++c) {
        const size_t first = (get_global_id(0) * 32 + (size_t)c) * 32;
        if (first >= npix) return;
        floatV r[2], g[2], b[2];
        #pragma unroll
        for (int h = 0; h < 2; ++h) {
            const size_t f = first + (size_t)(16 * h);
            r[h] = vload16(0, px + f) + vload16(0, nx + f);
            g[h] = vload16(0, py + f) + vload16(0, ny + f);
            b[h] = vload16(0, pz + f) + vload16(0, nz + f);
            __global floatV* d = (__global floatV*)(out + 3 * f);
            NT(r[h], d); NT(g[h], d + 1); NT(b[h], d + 2);
        }
#if GROUPWISE
        /* Group after group (as the split kernel at PIXVEC 1): a group's every layer,
         * then the next group's. */
        #pragma unroll
        for (int h = 0; h < 2; ++h)
            #pragma unroll
            for (int k = 0; k < LAYERS; ++k) {
#else
        /* Layer after layer: a layer's 32 pixels (both groups) together. */
        #pragma unroll
        for (int k = 0; k < LAYERS; ++k)
            #pragma unroll
            for (int h = 0; h < 2; ++h) {
#endif
                const size_t f = first + (size_t)(16 * h);
#if BLOCKED
                /* BLOCKED layers to a stream: a stream's layers of 16 pixels, one after
                 * the other (the last stream holds what is left). */
                const int s = k / BLOCKED, in_s = k % BLOCKED;
                const int gs = min(BLOCKED, LAYERS - s * BLOCKED);
                const size_t at = (size_t)s * BLOCKED * stride + (f / 16) * (size_t)(48 * gs) + (size_t)(48 * in_s);
#else
                const size_t at = (size_t)k * stride + 3 * f;
#endif
#if HALF
                __global ushortV* d = (__global ushortV*)((__global ushort*)aov + at);
                NT(convert_ushort16(as_uint16(r[h]) >> 16), d);
                NT(convert_ushort16(as_uint16(g[h]) >> 16), d + 1);
                NT(convert_ushort16(as_uint16(b[h]) >> 16), d + 2);
#else
                __global floatV* d = (__global floatV*)(aov + at);
                NT(r[h], d); NT(g[h], d + 1); NT(b[h], d + 2);
#endif
            }
    }
}
)CL";
    }
    std::size_t npix_, stride_ = 0;
    cl::Device device_;
    cl::Context ctx_;
    cl::CommandQueue queue_;
    cl::Buffer in_[6], out_b_, aov_b_;
    AlignedVector<float> out_, aov_;
    std::map<std::string, cl::Kernel> kernels_;
};

/// CPU time of the other threads of this process (PoCL's workers: the kernel), ms: the
/// process's CPU clock less this thread's (the host's part of shade(), the layers' copy).
double worker_cpu_ms() {
    timespec p{}, t{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &p);
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * (double(p.tv_sec - t.tv_sec) + 1e-9 * double(p.tv_nsec - t.tv_nsec));
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    const bool aov_only = std::find(args.rest.begin(), args.rest.end(), "--aov-only") != args.rest.end();
    const int w = 1920, h = 1080, frames = args.quick ? 2 : 4, reps = args.quick ? 2 : 3;
    const std::string dir = make_temp_dir("clshade_bench_outputs");
    ensure_dir(args.out);

    std::vector<std::string> plain, blender;
    for (int k = 0; k < (aov_only ? 1 : frames); ++k) {
        plain.push_back(dir + "/in_" + std::to_string(k) + ".exr");
        blender.push_back(dir + "/bl_" + std::to_string(k) + ".exr");
        write_input(plain.back(), w, h, false, false, 0.01f * float(k));
        write_input(blender.back(), w, h, true, false, 0.01f * float(k));
    }

    Engine engine;
    const Scene scene = bench_scene(8);
    std::vector<Config> configs;
    auto add = [&](std::string name, bool as_half, Compression c, bool blender_in, bool keep) {
        Config cf;
        cf.name = std::move(name);
        cf.output.half = as_half;
        cf.output.compression = c;
        cf.blender = blender_in;
        cf.keep = keep;
        configs.push_back(cf);
    };
    add("float zip", false, Compression::Zip, false, false);
    add("half zip", true, Compression::Zip, false, false);
    add("half piz", true, Compression::Piz, false, false);
    add("half dwaa", true, Compression::Dwaa, false, false);
    add("keep-channels (20 ch) float zip", false, Compression::Zip, true, true);
    add("alpha in (Blender-style), RGBA float zip", false, Compression::Zip, true, false);
    add("alpha in (Blender-style), RGBA half zip", true, Compression::Zip, true, false);

    // The results the floor writes: the batch's own pixels (shaded once, untimed), so
    // that both write the same values (a codec's speed depends on them).
    auto results_of = [&](const std::vector<std::string>& inputs, const Scene& sc) {
        std::vector<std::vector<float>> v;
        for (const std::string& p : inputs) {
            Image img;
            engine.shade(read_gbuffer_exr(p), sc, img);
            v.push_back(interleaved(img));
        }
        return v;
    };
    const std::vector<std::vector<float>> plain_results = aov_only ? decltype(plain_results){} : results_of(plain, scene);
    const std::vector<std::vector<float>> blender_results = aov_only ? decltype(plain_results){} : results_of(blender, scene);

    Table table;
    std::ostringstream md;
    md << "| output | batch frames/s (median, min) | OIIO floor frames/s (median, min) | ratio of medians | goal | "
          "batch read / rest ms a frame | floor read / write ms a frame | other load |\n|---|---|---|---|---|---|---|---|\n";
    for (const Config& cf : configs) {
        if (aov_only) break;
        const std::vector<std::string>& inputs = cf.blender ? blender : plain;
        const auto& results = cf.blender ? blender_results : plain_results;
        const int result_ch = cf.blender ? 4 : 3;
        std::vector<double> bf, ff, br, bw, fr, fw;
        const ForeignLoad load;
        for (int r = 0; r < reps; ++r) {
            const Measured m = measure(cf, inputs, results, result_ch, engine, scene, dir);
            bf.push_back(m.batch_fps), ff.push_back(m.floor_fps);
            br.push_back(m.read_ms), bw.push_back(m.work_ms), fr.push_back(m.floor_read_ms), fw.push_back(m.floor_work_ms);
        }
        const double foreign = load.fraction();
        const Stats b = stats_of(bf), f = stats_of(ff);
        table.rows.push_back(json{{"output", cf.name},
                                  {"frames", frames},
                                  {"batch_fps", to_json(b)},
                                  {"floor_fps", to_json(f)},
                                  {"ratio", b.median / f.median},
                                  {"batch_read_ms", stats_of(br).median},
                                  {"batch_shade_write_ms", stats_of(bw).median},
                                  {"floor_read_ms", stats_of(fr).median},
                                  {"floor_write_ms", stats_of(fw).median},
                                  {"foreign_load", foreign}});
        md << "| " << cf.name << " | " << bench::fmt(b.median, 2) << " (" << bench::fmt(b.min, 2) << ") | "
           << bench::fmt(f.median, 2) << " (" << bench::fmt(f.min, 2) << ") | " << bench::fmt(b.median / f.median, 2)
           << " | >= 0.9 | " << bench::fmt(stats_of(br).median, 0) << " / " << bench::fmt(stats_of(bw).median, 0)
           << " | " << bench::fmt(stats_of(fr).median, 0) << " / " << bench::fmt(stats_of(fw).median, 0) << " | "
           << load_pct(foreign) << " |\n";
        std::cerr << cf.name << ": batch " << b.median << " frames/s, floor " << f.median << " (load "
                  << load_pct(foreign) << ")\n";
    }

    // The kernel inside `clshade shade` (its --json per-frame kernel_ms) against
    // Engine::shade on the same frame alone: 1080p, 64 lights, float zip outputs; the
    // reader paused while the kernel runs (the default) and not (--read-during-kernel);
    // the per-frame wall time of each beside the OIIO floor's for the same files.
    if (!aov_only) {
        const Scene s64 = bench_scene(64);
        const std::string scene_path = dir + "/scene64.json";
        std::ofstream(scene_path) << scene_to_json(s64);
        std::vector<std::string> cli_inputs;
        const int cli_frames = args.quick ? 4 : 8;
        for (int k = 0; k < cli_frames; ++k) cli_inputs.push_back(plain[std::size_t(k) % plain.size()]);
        const GBuffer g = read_gbuffer_exr(plain[0]);
        std::vector<double> lib_k, cli_k[2], cli_wall[2], floor_wall;
        Image img;
        engine.shade(g, s64, img); // warm-up (program build)
        std::vector<std::vector<float>> results64;
        results64 = results_of(plain, s64);
        std::vector<std::vector<float>> results64_all;
        for (int k = 0; k < cli_frames; ++k) results64_all.push_back(results64[std::size_t(k) % results64.size()]);
        Config fz;
        fz.output.compression = Compression::Zip;
        const ForeignLoad load;
        const int kreps = args.quick ? 2 : 3;
        for (int r = 0; r < kreps; ++r) {
            for (int i = 0; i < 5; ++i) lib_k.push_back(engine.shade(g, s64, img).kernel_ms);
            for (int mode = 0; mode < 2; ++mode) {
                std::string cmd = std::string("'") + CLSHADE_CLI_PATH + "' shade --quiet --json --scene '" + scene_path +
                                  "' -o '" + dir + "/cli_%04d.exr'" + (mode ? " --read-during-kernel" : "");
                for (const std::string& p : cli_inputs) cmd += " '" + p + "'";
                FILE* pipe = ::popen(cmd.c_str(), "r");
                if (!pipe) throw std::runtime_error("cannot run " + cmd);
                std::string out;
                char buf[4096];
                for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
                if (::pclose(pipe) != 0) throw std::runtime_error("clshade shade failed: " + cmd);
                const json j = json::parse(out);
                const json& fr = j["frames"];
                for (std::size_t k = 0; k < fr.size(); ++k) cli_k[mode].push_back(fr[k]["kernel_ms"].get<double>());
                // Steady state: from the end of the first frame to the end of the last.
                cli_wall[mode].push_back((fr.back()["done_ms"].get<double>() - fr[0]["done_ms"].get<double>()) /
                                         double(fr.size() - 1));
            }
            std::vector<double> done;
            pipelined_seconds(
                cli_inputs, floor_read,
                [&](std::size_t k, Raw& raw) {
                    floor_write(dir + "/floor_" + std::to_string(k) + ".exr", raw, results64_all[k], 3, fz);
                },
                &done);
            floor_wall.push_back(1e3 * (done.back() - done.front()) / double(done.size() - 1));
        }
        const double foreign = load.fraction();
        const Stats lk = stats_of(lib_k), fw = stats_of(floor_wall);
        md << "\n| 1080p, 64 lights, float zip | kernel ms (median, min) | kernel vs library | wall ms a frame "
              "(median, min) | OIIO floor ms a frame (median, min) | other load |\n|---|---|---|---|---|---|\n"
           << "| `Engine::shade` alone | " << bench::fmt(lk.median, 1) << " (" << bench::fmt(lk.min, 1)
           << ") | 1 | | | " << load_pct(foreign) << " |\n";
        table.rows.push_back(json{{"output", "kernel: Engine::shade alone, 64 lights"}, {"kernel_ms", to_json(lk)}});
        for (int mode = 0; mode < 2; ++mode) {
            const Stats ck = stats_of(cli_k[mode]), cw = stats_of(cli_wall[mode]);
            const std::string name = mode ? "`clshade shade --read-during-kernel`" : "`clshade shade` (reader paused during the kernel)";
            md << "| " << name << " | " << bench::fmt(ck.median, 1) << " (" << bench::fmt(ck.min, 1) << ") | "
               << bench::fmt(ck.median / lk.median, 2) << " (goal <= 1.10) | " << bench::fmt(cw.median, 0) << " ("
               << bench::fmt(cw.min, 0) << ") | " << bench::fmt(fw.median, 0) << " (" << bench::fmt(fw.min, 0)
               << ") | " << load_pct(foreign) << " |\n";
            table.rows.push_back(json{{"output", mode ? "kernel: clshade shade --read-during-kernel" : "kernel: clshade shade"},
                                      {"kernel_ms", to_json(ck)},
                                      {"kernel_ratio", ck.median / lk.median},
                                      {"wall_ms_per_frame", to_json(cw)},
                                      {"floor_ms_per_frame", to_json(fw)},
                                      {"foreign_load", foreign}});
            std::cerr << name << ": kernel " << ck.median << " ms (library " << lk.median << "), wall " << cw.median
                      << " ms a frame (floor " << fw.median << ")\n";
        }
    }

    // AOVs: the kernel alone, beauty vs diffuse + specular + 8 per-light layers, in
    // float and in half (AovRequest::half), beside a pure-store probe of the same bytes
    // on the same device, all interleaved in one loop (the machine's load hits each).
    const GBuffer g = read_gbuffer_exr(plain[0]);
    ShadeOptions beauty, split, split_half;
    split.aovs.diffuse = split.aovs.specular = true;
    for (std::size_t j = 0; j < 8; ++j) split.aovs.lights.push_back(j);
    split_half.aovs = split.aovs;
    split_half.aovs.half = true;
    const int n_layers = int(split.aovs.count());
    StoreProbe probe(engine.device(), g, n_layers);
    Image img;
    std::vector<Layer> layers;
    const int areps = args.reps > 0 ? args.reps : args.quick ? 7 : 15;
    const GBuffer dg = ray_cast_gbuffer(default_shapes(), default_camera(), g.width, g.height);
    for (int r = 0; r < 2; ++r) { // warm-up: program builds, first touch of every buffer
        engine.shade(g, scene, img, beauty);
        engine.shade(g, scene, img, layers, split);
        engine.shade(g, scene, img, layers, split_half);
        probe.run(0, false), probe.run(n_layers, false), probe.run(n_layers, true);
        for (int b : {0, 2, 5, 10}) probe.run(n_layers, false, b, true), probe.run(n_layers, true, b, true);
    }
    // Every row runs once a round, interleaved; kernel time and the CPU time of PoCL's
    // worker threads a call (the host's copy of the layers left out), which the other
    // engineers' load sways much less than the kernel's wall time.
    struct Row {
        std::string name;
        std::function<double()> fn;
        double mb;
        int ratio_to; // -1 none, else the row whose median this one is divided by
        std::vector<double> k, cpu;
    };
    const double px = double(g.pixel_count()), mb = 1e-6;
    const double beauty_mb = px * (6 * 4 + 3 * 4) * mb; // 6 float planes read, RGB float written
    const double float_mb = beauty_mb + px * n_layers * 3 * 4 * mb, half_mb = beauty_mb + px * n_layers * 3 * 2 * mb;
    std::vector<Row> rows_;
    rows_.push_back({"beauty alone", [&] { return engine.shade(g, scene, img, beauty).kernel_ms; }, beauty_mb, -1, {}, {}});
    rows_.push_back({"+ diffuse, specular, 8 per-light layers (float)",
                     [&] { return engine.shade(g, scene, img, layers, split).kernel_ms; }, float_mb, 0, {}, {}});
    rows_.push_back({"+ the same layers stored as half (AovRequest::half, `--half`)",
                     [&] { return engine.shade(g, scene, img, layers, split_half).kernel_ms; }, half_mb, 0, {}, {}});
    // The same layers over the default scene's G-buffer (its spheres and floor, their
    // materials a pixel each) and bench_shadows' 8 point lights, unshadowed (no
    // occluders): a beauty that costs more a pixel, the layers' bytes the same (MB
    // moved: the synthetic frame's, the material plane left out).
    Scene dscene = default_scene_eight_lights();
    dscene.occluders.clear();
    for (int r = 0; r < 2; ++r) { // warm-up, as above
        engine.shade(dg, dscene, img, beauty);
        engine.shade(dg, dscene, img, layers, split);
        engine.shade(dg, dscene, img, layers, split_half);
    }
    const int db0 = int(rows_.size());
    rows_.push_back({"default scene: beauty alone", [&] { return engine.shade(dg, dscene, img, beauty).kernel_ms; },
                     beauty_mb, -1, {}, {}});
    rows_.push_back({"default scene: + the 10 float layers",
                     [&] { return engine.shade(dg, dscene, img, layers, split).kernel_ms; }, float_mb, db0, {}, {}});
    rows_.push_back({"default scene: + the 10 half layers",
                     [&] { return engine.shade(dg, dscene, img, layers, split_half).kernel_ms; }, half_mb, db0, {},
                     {}});
    const int pb0 = int(rows_.size());
    rows_.push_back({"store probe: the beauty's bytes, no shading", [&] { return probe.run(0, false); }, beauty_mb, -1, {}, {}});
    rows_.push_back({"store probe: + 10 float layers, a stream each, layer by layer",
                     [&] { return probe.run(n_layers, false); }, float_mb, pb0, {}, {}});
    rows_.push_back({"store probe: + 10 half layers, a stream each, layer by layer",
                     [&] { return probe.run(n_layers, true); }, half_mb, pb0, {}, {}});
    for (int b : {0, 2, 5, 10})
        for (bool hf : {false, true}) {
            const std::string what = std::string(hf ? "half" : "float") + " layers, ";
            const std::string how = b == 0 ? "a stream each, group by group"
                                  : b == n_layers ? "one stream (blocked: a group's every layer in turn)"
                                                  : std::to_string((n_layers + b - 1) / b) + " streams of " +
                                                        std::to_string(b) + " layers (blocked)";
            rows_.push_back({"store probe: + 10 " + what + how,
                             [&probe, n_layers, hf, b] { return probe.run(n_layers, hf, b, true); },
                             hf ? half_mb : float_mb, pb0, {}, {}});
        }
    ForeignLoad load;
    for (int r = 0; r < areps; ++r)
        for (Row& row : rows_) {
            const double c0 = worker_cpu_ms();
            row.k.push_back(row.fn());
            row.cpu.push_back(worker_cpu_ms() - c0);
        }
    const double foreign = load.fraction();
    md << "\n| kernel at 1080p, 8 point lights (" << areps << " runs each, interleaved; other load "
       << load_pct(foreign) << ") | min ms | median ms | MB moved | GB/s | ratio (median) | PoCL workers' CPU ms a call, median | CPU ratio | goal |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < rows_.size(); ++i) {
        const Row& row = rows_[i];
        const Stats k = stats_of(row.k), c = stats_of(row.cpu);
        const bool split_row = row.ratio_to >= 0 && int(i) < pb0, probe_row = int(i) > pb0;
        const bool beauty_row = row.ratio_to < 0 && int(i) < pb0;
        std::string ratio = beauty_row ? "1" : "", cratio = beauty_row ? "1" : "";
        if (row.ratio_to >= 0) {
            const Row& base = rows_[std::size_t(row.ratio_to)];
            ratio = bench::fmt(k.median / stats_of(base.k).median, 2) + (probe_row ? " of the probe" : "");
            cratio = bench::fmt(c.median / stats_of(base.cpu).median, 2) + (probe_row ? " of the probe" : "");
        }
        md << "| " << row.name << " | " << bench::fmt(k.min, 3) << " | " << bench::fmt(k.median, 3) << " | "
           << bench::fmt(row.mb, 0) << " | " << bench::fmt(row.mb / k.median, 1) << " | " << ratio << " | "
           << bench::fmt(c.median, 1) << " | " << cratio << " | " << (split_row ? "<= 1.5" : "") << " |\n";
        json j{{"output", (int(i) < pb0 ? "kernel: " : "") + row.name}, {"kernel_ms", to_json(k)},
               {"cpu_ms_per_call", to_json(c)}, {"mb", row.mb}, {"gb_per_s", row.mb / k.median},
               {"foreign_load", foreign}};
        if (row.ratio_to >= 0) j["ratio"] = k.median / stats_of(rows_[std::size_t(row.ratio_to)].k).median;
        table.rows.push_back(j);
    }
    // The floor of the split kernel: the beauty kernel plus what the probe says the
    // layers' stores cost (their traffic not hidden under the shading at all).
    md << "\nFloor of the split kernel (the beauty kernel + the probe's extra store time, by kernel time; by CPU "
          "time in brackets):";
    const Stats sb = stats_of(rows_[0].k), sbc = stats_of(rows_[0].cpu);
    const Stats qb = stats_of(rows_[std::size_t(pb0)].k), qbc = stats_of(rows_[std::size_t(pb0)].cpu);
    json floors = json::array();
    for (std::size_t i = std::size_t(pb0) + 1; i < rows_.size(); ++i) {
        const double fk = (sb.median + stats_of(rows_[i].k).median - qb.median) / sb.median;
        const double fc = (sbc.median + stats_of(rows_[i].cpu).median - qbc.median) / sbc.median;
        md << (i == std::size_t(pb0) + 1 ? " " : "; ") << rows_[i].name.substr(std::string("store probe: + ").size())
           << " " << bench::fmt(fk, 2) << "x (" << bench::fmt(fc, 2) << "x)";
        floors.push_back(json{{"layout", rows_[i].name}, {"kernel_ratio", fk}, {"cpu_ratio", fc}});
    }
    md << ".\n";
    table.rows.push_back(json{{"output", "floor: beauty + probe's extra stores"}, {"floors", floors}, {"foreign_load", foreign}});
    std::cerr << "aov: beauty " << sb.median << " ms, float layers " << stats_of(rows_[1].k).median << ", half layers "
              << stats_of(rows_[2].k).median << "; default scene: beauty " << stats_of(rows_[3].k).median
              << ", float " << stats_of(rows_[4].k).median << ", half " << stats_of(rows_[5].k).median << "; load "
              << load_pct(foreign) << "\n";

    Environment env = environment_of(engine, "");
    env.note = std::to_string(frames) + " frames of 1920x1080 a measurement, " + std::to_string(reps) +
               " alternations of batch and floor";
    write_json(args.out + "/outputs.json", env, json::object(), table);
    std::ofstream(args.out + "/outputs.md") << env.line() << "\n\n" << md.str();
    std::cout << env.line() << "\n\n" << md.str();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return 0;
}
