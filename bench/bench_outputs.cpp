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
// per-light layers (goal: within 1.5x).
//
//   bench_outputs [--quick] [--out DIR] [--alpha] [--aov-only]
//   (--alpha: inputs carry an A channel; --aov-only: the kernel comparison alone)
#include <future>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "bench_util.hpp"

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
    auto add = [&](std::string name, bool half, Compression c, bool keep) {
        Config cf;
        cf.name = std::move(name);
        cf.output.half = half;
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

    // AOVs: the kernel alone, beauty vs diffuse + specular + 8 per-light layers.
    const GBuffer g = read_gbuffer_exr(plain[0]);
    ShadeOptions beauty, split;
    split.aovs.diffuse = split.aovs.specular = true;
    for (std::size_t j = 0; j < 8; ++j) split.aovs.lights.push_back(j);
    Image img;
    std::vector<Layer> layers;
    const int reps = args.quick ? 5 : 9;
    std::vector<double> kb, ks;
    for (int r = 0; r < reps + 1; ++r) { // the first of each: warm-up (program build)
        const ShadeStats a = engine.shade(g, scene, img, beauty);
        const ShadeStats b = engine.shade(g, scene, img, layers, split);
        if (r > 0) kb.push_back(a.kernel_ms), ks.push_back(b.kernel_ms);
    }
    const Stats sb = stats_of(kb), ss = stats_of(ks);
    table.rows.push_back(json{{"output", "kernel: beauty alone"}, {"kernel_ms", to_json(sb)}});
    table.rows.push_back(json{{"output", "kernel: diffuse + specular + 8 lights"}, {"kernel_ms", to_json(ss)},
                              {"ratio", ss.median / sb.median}});
    md << "\n| kernel at 1080p, 8 point lights | median ms | ratio | goal |\n|---|---|---|---|\n"
       << "| beauty alone | " << bench::fmt(sb.median, 3) << " | 1 | |\n"
       << "| + diffuse, specular, 8 per-light layers | " << bench::fmt(ss.median, 3) << " | " << bench::fmt(ss.median / sb.median, 2)
       << " | <= 1.5 |\n";

    Environment env = environment_of(engine, "");
    env.note = std::to_string(frames) + " frames of 1920x1080" + (alpha ? ", inputs with alpha" : "");
    write_json(args.out + "/outputs.json", env, json::object(), table);
    std::ofstream(args.out + "/outputs.md") << env.line() << "\n\n" << md.str();
    std::cout << env.line() << "\n\n" << md.str();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return 0;
}
