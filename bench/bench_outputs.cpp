// bench_outputs: what the output format costs a batch, beside the floor of reading and
// writing the same files with OpenImageIO alone on the same cores; and what split
// outputs cost the kernel.
//
// Batch: frames/s of read (G-buffer, and with --keep-channels the input's channels) ->
// shade -> write, the next frame read while this one is shaded and written (as
// `clshade shade` does), for float zip, half zip, half piz, half dwaa, and
// --keep-channels on a 20-channel Blender-style input. Floor: the same pipeline with
// OpenImageIO alone: read every channel of the input, write an output of the same
// channels, type and codec (no shading). Goal: batch >= 0.9 x floor.
// AOVs: kernel ms at 1080p, 8 point lights, beauty alone vs diffuse + specular + 8
// per-light layers (goal: within 1.5x), the layers in float and in half
// (AovRequest::half), beside a pure-store probe of the same bytes (StoreProbe) and the
// floor it gives.
//
//   bench_outputs [--quick] [--out DIR] [--alpha] [--aov-only]
//   (--alpha: inputs carry an A channel; --aov-only: the kernel comparison alone)
#include <future>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "bench_util.hpp"
#include "engine/opencl.hpp"

using namespace clshade;
using namespace clshade::bench;
using OIIO::TypeDesc;

namespace {

/// A 1080p G-buffer: a sphere (positions and normals) over background, and with
/// `blender` 20 channels in all (Blender's pass names, other passes half), with `alpha`
/// an A channel. Written with zip, as renderers write.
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
                const bool index = names[c] == "ViewLayer.IndexMA.X", a = c + 1 == names.size() && alpha;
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
    bool blender = false;
    bool keep = false;
};

/// The next frame read on a thread while `work` handles this one.
template <class Read, class Work>
double pipelined_seconds(const std::vector<std::string>& inputs, Read&& read, Work&& work) {
    const auto t0 = Clock::now();
    auto next = std::async(std::launch::async, read, inputs[0]);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
        auto frame = next.get();
        if (k + 1 < inputs.size()) next = std::async(std::launch::async, read, inputs[k + 1]);
        work(k, frame);
    }
    return ms_since(t0) / 1e3;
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

    /// Kernel ms of one run writing `layers` layers besides the image.
    double run(int layers, bool half) {
        const std::string key = std::to_string(layers) + (half ? "h" : "f");
        auto it = kernels_.find(key);
        if (it == kernels_.end()) {
            cl::Program p(ctx_, source());
            p.build({device_}, ("-DLAYERS=" + std::to_string(layers) + " -DHALF=" + (half ? "1" : "0")).c_str());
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
        #pragma unroll
        for (int k = 0; k < LAYERS; ++k)
            #pragma unroll
            for (int h = 0; h < 2; ++h) {
                const size_t f = first + (size_t)(16 * h);
#if HALF
                __global ushortV* d = (__global ushortV*)((__global ushort*)aov + (size_t)k * stride + 3 * f);
                NT(convert_ushort16(as_uint16(r[h]) >> 16), d);
                NT(convert_ushort16(as_uint16(g[h]) >> 16), d + 1);
                NT(convert_ushort16(as_uint16(b[h]) >> 16), d + 2);
#else
                __global floatV* d = (__global floatV*)(aov + (size_t)k * stride + 3 * f);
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

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    const bool alpha = std::find(args.rest.begin(), args.rest.end(), "--alpha") != args.rest.end();
    const bool aov_only = std::find(args.rest.begin(), args.rest.end(), "--aov-only") != args.rest.end();
    const int w = 1920, h = 1080, frames = args.quick ? 2 : 4;
    const std::string dir = make_temp_dir("clshade_bench_outputs");
    ensure_dir(args.out);

    std::vector<std::string> plain, blender;
    for (int k = 0; k < (aov_only ? 1 : frames); ++k) {
        plain.push_back(dir + "/in_" + std::to_string(k) + ".exr");
        blender.push_back(dir + "/bl_" + std::to_string(k) + ".exr");
        write_input(plain.back(), w, h, false, alpha, 0.01f * float(k));
        write_input(blender.back(), w, h, true, alpha, 0.01f * float(k));
    }

    Engine engine;
    const Scene scene = bench_scene(8);
    std::vector<Config> configs;
    auto add = [&](std::string name, bool half_out, Compression c, bool keep) {
        Config cf;
        cf.name = std::move(name);
        cf.output.half = half_out;
        cf.output.compression = c;
        cf.blender = cf.keep = keep;
        configs.push_back(cf);
    };
    add("float zip", false, Compression::Zip, false);
    add("half zip", true, Compression::Zip, false);
    add("half piz", true, Compression::Piz, false);
    add("half dwaa", true, Compression::Dwaa, false);
    add("keep-channels (20 ch) float zip", false, Compression::Zip, true);
    { // warm-up: the program is built before anything is timed
        Image img;
        engine.shade(read_gbuffer_exr(plain[0]), scene, img);
    }

    Table table;
    std::ostringstream md;
    md << "| output | batch frames/s | OIIO floor frames/s | ratio | goal |\n|---|---|---|---|---|\n";
    for (const Config& cf : configs) {
        if (aov_only) break;
        const std::vector<std::string>& inputs = cf.blender ? blender : plain;
        // The batch: as `clshade shade` does it.
        struct Read {
            GBuffer g;
            std::shared_ptr<const InputChannels> kept;
        };
        const double batch_s = pipelined_seconds(
            inputs,
            [&](const std::string& p) {
                Read r{read_gbuffer_exr(p), nullptr};
                if (cf.keep) r.kept = read_input_channels(p);
                return r;
            },
            [&](std::size_t k, Read& r) {
                Image img;
                engine.shade(r.g, scene, img);
                OutputOptions o = cf.output;
                o.keep = r.kept;
                write_image(dir + "/out_" + std::to_string(k) + ".exr", img, o);
            });
        // The floor: OIIO reads every channel, writes the same channels (+ the result's).
        struct Raw {
            OIIO::ImageSpec spec;
            std::vector<float> px;
        };
        const double floor_s = pipelined_seconds(
            inputs,
            [&](const std::string& p) {
                auto in = OIIO::ImageInput::open(p);
                Raw r{in->spec(), {}};
                r.px.resize(std::size_t(r.spec.image_pixels()) * std::size_t(r.spec.nchannels));
                in->read_image(0, 0, 0, r.spec.nchannels, TypeDesc::FLOAT, r.px.data());
                return r;
            },
            [&](std::size_t k, Raw& r) {
                // Plain outputs: R, G, B (and A) of the result's type; kept: the input's
                // channels as they were plus three float channels.
                const int nout = cf.keep ? r.spec.nchannels + 3 : (alpha ? 4 : 3);
                OIIO::ImageSpec s(w, h, nout, cf.output.half ? TypeDesc::HALF : TypeDesc::FLOAT);
                if (cf.keep) {
                    s = r.spec;
                    std::vector<TypeDesc> f = s.channelformats;
                    for (const char* c : {"relit.R", "relit.G", "relit.B"}) s.channelnames.push_back(c), f.push_back(TypeDesc::FLOAT);
                    s.nchannels = nout;
                    s.channelformats = f;
                }
                s.attribute("compression", to_string(cf.output.compression));
                std::vector<float> out(std::size_t(w) * std::size_t(h) * std::size_t(nout));
                for (std::size_t i = 0; i < std::size_t(w) * std::size_t(h); ++i)
                    for (int c = 0; c < nout; ++c)
                        out[i * std::size_t(nout) + std::size_t(c)] = r.px[i * std::size_t(r.spec.nchannels) + std::size_t(c % r.spec.nchannels)];
                const std::string path = dir + "/floor_" + std::to_string(k) + ".exr";
                auto o = OIIO::ImageOutput::create(path);
                o->open(path, s);
                o->write_image(TypeDesc::FLOAT, out.data());
                o->close();
            });
        const double batch_fps = frames / batch_s, floor_fps = frames / floor_s;
        table.rows.push_back(json{{"output", cf.name}, {"frames", frames}, {"batch_fps", batch_fps},
                                  {"floor_fps", floor_fps}, {"ratio", batch_fps / floor_fps}});
        md << "| " << cf.name << " | " << bench::fmt(batch_fps, 2) << " | " << bench::fmt(floor_fps, 2) << " | "
           << bench::fmt(batch_fps / floor_fps, 2) << " | >= 0.9 |\n";
        std::cerr << cf.name << ": batch " << batch_fps << " frames/s, floor " << floor_fps << "\n";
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
    const int reps = args.reps > 0 ? args.reps : args.quick ? 7 : 15;
    std::vector<double> kb, ks, kh, pb, ps, ph;
    for (int r = 0; r < 2; ++r) { // warm-up: program builds, first touch of every buffer
        engine.shade(g, scene, img, beauty);
        engine.shade(g, scene, img, layers, split);
        engine.shade(g, scene, img, layers, split_half);
        probe.run(0, false), probe.run(n_layers, false), probe.run(n_layers, true);
    }
    ForeignLoad load;
    for (int r = 0; r < reps; ++r) {
        kb.push_back(engine.shade(g, scene, img, beauty).kernel_ms);
        ks.push_back(engine.shade(g, scene, img, layers, split).kernel_ms);
        kh.push_back(engine.shade(g, scene, img, layers, split_half).kernel_ms);
        pb.push_back(probe.run(0, false));
        ps.push_back(probe.run(n_layers, false));
        ph.push_back(probe.run(n_layers, true));
    }
    const double foreign = load.fraction();
    const Stats sb = stats_of(kb), ss = stats_of(ks), sh = stats_of(kh), qb = stats_of(pb), qs = stats_of(ps),
                qh = stats_of(ph);
    const double px = double(g.pixel_count()), mb = 1e-6;
    const double beauty_mb = px * (6 * 4 + 3 * 4) * mb; // 6 float planes read, RGB float written
    const double float_mb = beauty_mb + px * n_layers * 3 * 4 * mb, half_mb = beauty_mb + px * n_layers * 3 * 2 * mb;
    // The floor of the split kernel: the beauty kernel plus what the probe says the
    // layers' stores cost (their traffic not hidden under the shading at all), and,
    // lower still, the probe alone (all of the shading hidden under the traffic).
    auto floor_of = [&](const Stats& q) { return sb.median + (q.median - qb.median); };
    auto row = [&](const std::string& name, const Stats& k, double bytes_mb, double ratio_of) {
        json j{{"output", name}, {"kernel_ms", to_json(k)}, {"mb", bytes_mb}, {"gb_per_s", bytes_mb / k.median}};
        if (ratio_of > 0) j["ratio"] = k.median / ratio_of;
        table.rows.push_back(j);
    };
    row("kernel: beauty alone", sb, beauty_mb, 0);
    row("kernel: diffuse + specular + 8 lights", ss, float_mb, sb.median);
    row("kernel: diffuse + specular + 8 lights, half layers", sh, half_mb, sb.median);
    row("store probe: beauty bytes", qb, beauty_mb, 0);
    row("store probe: + 10 float layers", qs, float_mb, qb.median);
    row("store probe: + 10 half layers", qh, half_mb, qb.median);
    table.rows.push_back(json{{"output", "floor: beauty + probe's extra stores"},
                              {"float_ms", floor_of(qs)}, {"half_ms", floor_of(qh)},
                              {"float_ratio", floor_of(qs) / sb.median}, {"half_ratio", floor_of(qh) / sb.median},
                              {"foreign_load", foreign}});
    auto line = [&](const std::string& name, const Stats& k, double bytes_mb, const std::string& ratio,
                    const std::string& goal) {
        md << "| " << name << " | " << bench::fmt(k.min, 3) << " | " << bench::fmt(k.median, 3) << " | "
           << bench::fmt(bytes_mb, 0) << " | " << bench::fmt(bytes_mb / k.median, 1) << " | " << ratio << " | " << goal
           << " |\n";
    };
    md << "\n| kernel at 1080p, 8 point lights (" << reps << " runs each, interleaved; other load "
       << load_pct(foreign) << ") | min ms | median ms | MB moved | GB/s | ratio (median) | goal |\n"
       << "|---|---|---|---|---|---|---|\n";
    line("beauty alone", sb, beauty_mb, "1", "");
    line("+ diffuse, specular, 8 per-light layers (float)", ss, float_mb, bench::fmt(ss.median / sb.median, 2),
         "<= 1.5");
    line("+ the same layers stored as half (AovRequest::half, `--half`)", sh, half_mb,
         bench::fmt(sh.median / sb.median, 2), "<= 1.5");
    line("store probe: the beauty's bytes, no shading", qb, beauty_mb, "", "");
    line("store probe: + 10 float layers", qs, float_mb, bench::fmt(qs.median / qb.median, 2) + " of the probe", "");
    line("store probe: + 10 half layers", qh, half_mb, bench::fmt(qh.median / qb.median, 2) + " of the probe", "");
    md << "\nFloor of the split kernel (the beauty kernel + the probe's extra store time): float "
       << bench::fmt(floor_of(qs), 3) << " ms = " << bench::fmt(floor_of(qs) / sb.median, 2) << "x the beauty, half "
       << bench::fmt(floor_of(qh), 3) << " ms = " << bench::fmt(floor_of(qh) / sb.median, 2) << "x.\n";
    std::cerr << "aov: beauty " << sb.median << " ms, float layers " << ss.median << ", half layers " << sh.median
              << "; probe " << qb.median << " / " << qs.median << " / " << qh.median << " ms; load "
              << load_pct(foreign) << "\n";

    Environment env = environment_of(engine, "");
    env.note = std::to_string(frames) + " frames of 1920x1080" + (alpha ? ", inputs with alpha" : "");
    write_json(args.out + "/outputs.json", env, json::object(), table);
    std::ofstream(args.out + "/outputs.md") << env.line() << "\n\n" << md.str();
    std::cout << env.line() << "\n\n" << md.str();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return 0;
}
