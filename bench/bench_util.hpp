// bench_util.hpp - shared helpers of the clshade benchmarks: command line, timing
// (warm-up, then median/min/max), error metrics against the double reference,
// CSV/JSON output, the environment line every result file starts with, and the
// zmm check of PoCL's compiled kernels.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <clshade/defaults.hpp>
#include <clshade/engine.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/reference.hpp>
#include <clshade/scene.hpp>

#include "support/image_compare.hpp"

#ifndef CLSHADE_BENCH_CXX_FLAGS
#define CLSHADE_BENCH_CXX_FLAGS "?"
#endif

namespace clshade::bench {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

inline double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------
// Command line
struct Args {
    bool quick = false;
    std::string out = "bench/results";
    int reps = 0;   ///< 0: the program's default (7 full, 3... never below 5 quick)
    std::vector<std::string> rest; ///< unrecognised arguments (child modes)
};

inline Args parse_args(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        std::string s = argv[i];
        if (s == "--quick") a.quick = true;
        else if (s == "--out" && i + 1 < argc) a.out = argv[++i];
        else if (s.rfind("--out=", 0) == 0) a.out = s.substr(6);
        else if (s == "--reps" && i + 1 < argc) a.reps = std::atoi(argv[++i]);
        else if (s == "--help" || s == "-h") {
            std::printf("usage: %s [--quick] [--out DIR] [--reps N]\n"
                        "  --quick   fewer sizes, modes and repetitions (run times: docs/performance.md)\n"
                        "  --out     result directory (default bench/results)\n"
                        "  --reps    timed repetitions after warm-up (default 7, quick 5)\n",
                        argv[0]);
            std::exit(0);
        } else a.rest.push_back(s);
    }
    if (a.reps <= 0) a.reps = a.quick ? 5 : 7;
    return a;
}

/// Sets variables that must be in place before OpenMP or PoCL start: OpenMP threads
/// sleep when idle, so they do not steal the 2 cores from PoCL's threads.
inline void early_environment() { ::setenv("OMP_WAIT_POLICY", "PASSIVE", 0); }

/// The default scene's geometry and materials (ray_cast_gbuffer of default_shapes()) lit
/// by 8 point lights in a ring above it, no fog: bench_shadows' workload, and
/// bench_outputs' second one for the split outputs. `jitter` raises every light (a
/// moved light: its shadow plane is rebuilt).
inline Scene default_scene_eight_lights(double jitter = 0) {
    Scene s = default_scene();
    s.lights.clear();
    s.fog = Fog{};
    for (int k = 0; k < 8; ++k) {
        const double a = 6.2831853071795862 * k / 8 + 0.3;
        const dvec3 p(2.8 * std::cos(a), 2.2 + 0.6 * std::sin(3 * a) + jitter, 2.8 * std::sin(a));
        s.lights.push_back(Light::point(p, dvec3(1.2 + 0.1 * k, 1.1, 1.0 - 0.05 * k)));
    }
    return s;
}

inline int omp_threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
}

inline std::string self_exe() {
    std::error_code ec;
    auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : p.string();
}

/// A fresh directory under $TMPDIR (or /tmp).
inline std::string make_temp_dir(const std::string& stem) {
    const char* t = std::getenv("TMPDIR");
    std::string tmpl = std::string(t && *t ? t : "/tmp") + "/" + stem + "XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data())) return {};
    return std::string(buf.data());
}

/// Runs a shell command, returns its stdout (empty on failure).
inline std::string run_capture(const std::string& cmd, int* status = nullptr) {
    std::string out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) {
        if (status) *status = -1;
        return out;
    }
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    int st = ::pclose(p);
    if (status) *status = st;
    return out;
}

inline std::string one_line(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    std::string r;
    for (char c : s) {
        if (c == ' ' && !r.empty() && r.back() == ' ') continue;
        r += c;
    }
    return r;
}

// ---------------------------------------------------------------------------------
// Timing
struct Stats {
    double median = 0, min = 0, max = 0;
    int n = 0;
    /// CPU use of other processes while these runs were timed, as a fraction of the
    /// whole machine (0 = quiet, 0.5 = one of 2 cores busy elsewhere); -1 unknown.
    double foreign = -1;
};

/// Measures how much CPU other processes took over an interval: /proc/stat's busy
/// time of all CPUs minus this process's user + system time (PoCL's threads are ours).
class ForeignLoad {
public:
    ForeignLoad() { ok_ = sample(busy0_, self0_); t0_ = Clock::now(); }
    double fraction() const {
        double busy1, self1;
        if (!ok_ || !sample(busy1, self1)) return -1;
        const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
        const long ncpu = std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN));
        if (wall <= 0) return -1;
        return std::clamp(((busy1 - busy0_) - (self1 - self0_)) / (wall * double(ncpu)), 0.0, 1.0);
    }

private:
    static bool sample(double& busy_s, double& self_s) {
        std::ifstream f("/proc/stat");
        std::string cpu;
        if (!(f >> cpu) || cpu != "cpu") return false;
        long long v[10] = {0};
        for (long long& x : v) f >> x;
        long long total = 0;
        for (long long x : v) total += x;
        const long long idle = v[3] + v[4];
        const double hz = double(::sysconf(_SC_CLK_TCK));
        busy_s = double(total - idle) / hz;
        rusage ru{};
        ::getrusage(RUSAGE_SELF, &ru);
        self_s = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
        return true;
    }
    bool ok_ = false;
    double busy0_ = 0, self0_ = 0;
    Clock::time_point t0_;
};

inline std::string load_pct(double f) { return f < 0 ? std::string("?") : std::to_string(int(std::lround(100 * f))) + "%"; }

inline Stats stats_of(std::vector<double> v) {
    Stats s;
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    s.n = int(v.size());
    s.min = v.front();
    s.max = v.back();
    const std::size_t m = v.size() / 2;
    s.median = v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
    return s;
}

inline json to_json(const Stats& s) {
    return json{{"median", s.median}, {"min", s.min}, {"max", s.max}, {"n", s.n}, {"foreign_load", s.foreign}};
}

/// Kernel time (ShadeStats::kernel_ms) and end-to-end wall time of Engine::shade into
/// a reused Image, from the same runs; `last`: one more call's statistics, with
/// ShadeOptions::cull_stats.
struct ShadeTiming {
    Stats kernel, wall;
    ShadeStats last;
};

/// Warm-up is `warmup` calls and then more, up to 200, until `kMinWarmupMs` of shading has
/// passed: on this 2-vCPU machine the first few dozen 1-light frames after a pause often
/// run on one PoCL worker while the other's vCPU wakes (about twice as long, measured).
/// Batch shading sees the settled rate; the cold one is in the first warm-up calls.
inline constexpr double kMinWarmupMs = 400;

/// `G`: a GBuffer or an EncodedGBuffer.
template <class G>
ShadeTiming time_shade(Engine& engine, const G& g, const Scene& scene, Image& img, const ShadeOptions& opts,
                       int warmup, int reps) {
    const auto w0 = Clock::now();
    for (int i = 0; i < 200 && (i < warmup || ms_since(w0) < kMinWarmupMs); ++i) engine.shade(g, scene, img, opts);
    std::vector<double> k, w;
    ForeignLoad load;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        const ShadeStats st = engine.shade(g, scene, img, opts);
        w.push_back(ms_since(t0));
        k.push_back(st.kernel_ms);
    }
    ShadeTiming t;
    t.kernel = stats_of(k);
    t.wall = stats_of(w);
    t.kernel.foreign = t.wall.foreign = load.fraction();
    // One more, untimed, that also measures the culled lights per pixel (a read-back).
    ShadeOptions measured = opts;
    measured.cull_stats = true;
    t.last = engine.shade(g, scene, img, measured);
    return t;
}

/// Wall-clock timing of any callable.
inline Stats time_fn(const std::function<void()>& fn, int warmup, int reps) {
    for (int i = 0; i < warmup; ++i) fn();
    std::vector<double> v;
    ForeignLoad load;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        fn();
        v.push_back(ms_since(t0));
    }
    Stats s = stats_of(v);
    s.foreign = load.fraction();
    return s;
}

/// Repetitions so that a config costs about `budget_ms` at `frame_ms` per frame,
/// clamped to [lo, hi].
inline int reps_for(double frame_ms, double budget_ms, int lo, int hi) {
    if (frame_ms <= 0) return hi;
    return std::clamp(int(budget_ms / frame_ms), lo, hi);
}

// ---------------------------------------------------------------------------------
// The double reference (every n-th row) and the error metrics against it, shared with
// the tests: support/image_compare.hpp. kRelFloor: max rel error = max |a-b| /
// max(|b|, kRelFloor).
using testsupport::compare;
using testsupport::ErrorMetrics;
using testsupport::kRelFloor;
using testsupport::reference_rows;
using testsupport::ReferenceImage;

/// Row step for the reference: every row when the image's pixel-light count is small
/// (W*H*work <= budget), else every `step`-th row.
inline int ref_row_step(const GBuffer& g, double work_per_pixel, double budget = 2.5e7, int step = 7) {
    return double(g.pixel_count()) * work_per_pixel <= budget ? 1 : step;
}

/// The JSON form of the metrics in every result file (keys read by readme_tables.py).
inline json to_json(const ErrorMetrics& e) {
    json j;
    j["max_rel"] = e.max_rel;
    j["max_abs"] = e.max_abs;
    j["mean_abs"] = e.mean_abs;
    if (std::isfinite(e.psnr_db)) j["psnr_db"] = e.psnr_db;
    else j["psnr_db"] = "inf";
    j["nonfinite"] = e.nonfinite;
    j["max_srgb8"] = e.max_srgb8;
    j["srgb8_diff_count"] = e.srgb8_diff_count;
    j["samples"] = e.compared;
    return j;
}

// ---------------------------------------------------------------------------------
// Output: an ordered table written as CSV and as JSON rows.
struct Table {
    std::vector<json> rows;
    void add(json row) { rows.push_back(std::move(row)); }

    static std::string cell(const json& v) {
        if (v.is_string()) {
            std::string s = v.get<std::string>();
            if (s.find_first_of(",\"\n") != std::string::npos) {
                std::string q = "\"";
                for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
                return q + "\"";
            }
            return s;
        }
        if (v.is_number_float()) {
            std::ostringstream o;
            o << std::setprecision(6) << v.get<double>();
            return o.str();
        }
        if (v.is_null()) return "";
        return v.dump();
    }

    /// Flattens nested objects as parent_child columns.
    static void flatten(const json& j, const std::string& prefix, json& out) {
        for (auto it = j.begin(); it != j.end(); ++it) {
            const std::string k = prefix.empty() ? it.key() : prefix + "_" + it.key();
            if (it->is_object()) flatten(*it, k, out);
            else out[k] = *it;
        }
    }

    void write_csv(const std::string& path, const std::string& comment) const {
        std::vector<json> flat;
        std::vector<std::string> cols;
        for (const json& r : rows) {
            json f = json::object();
            flatten(r, "", f);
            for (auto it = f.begin(); it != f.end(); ++it)
                if (std::find(cols.begin(), cols.end(), it.key()) == cols.end()) cols.push_back(it.key());
            flat.push_back(std::move(f));
        }
        std::ofstream o(path);
        o << "# " << comment << "\n";
        for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << cols[c];
        o << "\n";
        for (const json& f : flat) {
            for (std::size_t c = 0; c < cols.size(); ++c) {
                if (c) o << ",";
                if (f.contains(cols[c])) o << cell(f[cols[c]]);
            }
            o << "\n";
        }
    }
};

/// The environment: device, build options, threads, host compiler flags.
struct Environment {
    std::string device, platform, version, build_options, note;
    int compute_units = 0, omp = 1;
    unsigned hw_threads = 0;

    std::string line() const {
        std::ostringstream o;
        o << "device: " << device << " (" << platform << ", " << version << ", " << compute_units
          << " CU) | build options: " << build_options << " | threads: OpenMP " << omp
          << ", hardware " << hw_threads << " | host C++ flags: " << CLSHADE_BENCH_CXX_FLAGS;
        if (!note.empty()) o << " | " << note;
        return o.str();
    }
    json to_json() const {
        return json{{"device", device},       {"platform", platform},
                    {"version", version},     {"compute_units", compute_units},
                    {"build_options", build_options}, {"omp_threads", omp},
                    {"hardware_threads", hw_threads}, {"host_cxx_flags", CLSHADE_BENCH_CXX_FLAGS},
                    {"note", note}};
    }
};

inline Environment environment_of(const Engine& engine, const std::string& build_options) {
    Environment e;
    const DeviceInfo& d = engine.device();
    e.device = d.name;
    e.platform = d.platform;
    e.version = d.version;
    e.compute_units = d.compute_units;
    e.build_options = one_line(build_options);
    e.omp = omp_threads();
    e.hw_threads = std::thread::hardware_concurrency();
    return e;
}

inline void write_json(const std::string& path, const Environment& env, const json& extra,
                       const Table& t) {
    json j;
    j["environment"] = env.to_json();
    j["environment_line"] = env.line();
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = *it;
    j["rows"] = t.rows;
    std::ofstream(path) << j.dump(2) << "\n";
}

inline void ensure_dir(const std::string& d) {
    std::error_code ec;
    std::filesystem::create_directories(d, ec);
}

/// Formatting helpers for the Markdown tables.
inline std::string fmt(double v, int prec = 3) {
    if (!std::isfinite(v)) return v > 0 ? "inf" : "nan";
    std::ostringstream o;
    o << std::fixed << std::setprecision(prec) << v;
    return o.str();
}
inline std::string sci(double v, int prec = 1) {
    if (!std::isfinite(v)) return v > 0 ? "inf" : "nan";
    if (v == 0) return "0";
    std::ostringstream o;
    o << std::scientific << std::setprecision(prec) << v;
    return o.str();
}

// ---------------------------------------------------------------------------------
// zmm check: objdump the shade_deferred .so files PoCL left in a cache directory.
struct ZmmCount {
    bool ok = false;
    std::string why;          ///< when !ok
    std::size_t files = 0;
    std::size_t total = 0;    ///< all instructions
    std::size_t vector = 0;   ///< instructions naming an xmm/ymm/zmm register
    std::size_t zmm = 0, ymm = 0, xmm = 0;
    std::string summary() const {
        if (!ok) return "zmm: skipped (" + why + ")";
        std::ostringstream o;
        o << "zmm: " << (zmm ? "yes" : "no") << " (" << zmm << " of " << vector
          << " vector instructions; ymm " << ymm << ", xmm-only " << xmm << "; " << total
          << " instructions in " << files << " shade_deferred .so)";
        return o.str();
    }
};

inline ZmmCount count_zmm(const std::string& cache_dir, const std::string& kernel = "shade_deferred") {
    ZmmCount z;
    if (run_capture("command -v objdump").empty()) {
        z.why = "objdump not found";
        return z;
    }
    std::vector<std::string> sos;
    std::error_code ec;
    for (auto it = std::filesystem::recursive_directory_iterator(cache_dir, ec);
         it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        const std::string p = it->path().string();
        if (it->is_regular_file() && it->path().extension() == ".so" && p.find(kernel) != std::string::npos)
            sos.push_back(p);
    }
    if (sos.empty()) {
        z.why = "no " + kernel + " .so under " + cache_dir;
        return z;
    }
    for (const std::string& so : sos) {
        int st = 0;
        const std::string dis = run_capture("objdump -d --no-show-raw-insn '" + so + "' 2>/dev/null", &st);
        std::istringstream in(dis);
        std::string line;
        while (std::getline(in, line)) {
            // Instruction lines: "  addr:\tmnemonic operands"
            const auto tab = line.find(":\t");
            if (tab == std::string::npos || line.empty() || line[0] != ' ') continue;
            const std::string ins = line.substr(tab + 2);
            if (ins.empty() || ins[0] == '(') continue;
            ++z.total;
            const bool has_z = ins.find("%zmm") != std::string::npos;
            const bool has_y = ins.find("%ymm") != std::string::npos;
            const bool has_x = ins.find("%xmm") != std::string::npos;
            if (has_z || has_y || has_x) ++z.vector;
            if (has_z) ++z.zmm;
            else if (has_y) ++z.ymm;
            else if (has_x) ++z.xmm;
        }
    }
    z.files = sos.size();
    z.ok = z.total > 0;
    if (!z.ok) z.why = "objdump gave no instructions";
    return z;
}

} // namespace clshade::bench
