// The clshade binary against hostile and careless inputs (the hardening issue's cases,
// end to end): FIFOs and devices as inputs and scenes, signals during a batch, size
// limits and their flags, non-UTF-8 file names in --json, kept output modes, stale
// temporaries. Every run is bounded by `timeout` and every wait by a deadline, so a
// regression fails instead of hanging CI.
#include <catch2/catch.hpp>

#ifdef CLSHADE_CLI_PATH

#include <clshade/io.hpp>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

extern char** environ;

using namespace clshade;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

using test::q;
using test::Result;
using test::run;

const char* const kScene = R"({
  "eye": [0, 0, 4],
  "lights": [{"type": "directional", "direction": [0, -1, -1], "color": [1, 1, 1]},
             {"type": "point", "position": [1, 2, 2], "color": [5, 5, 5]}],
  "materials": [{"ka": [0.1, 0.1, 0.1], "kd": [0.7, 0.5, 0.3], "ks": [0.3, 0.3, 0.3], "shininess": 16}]
})";

GBuffer sphere(int w, int h) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            const float u = (float(x) + 0.5f) / float(w) * 2 - 1, v = 1 - (float(y) + 0.5f) / float(h) * 2;
            if (u * u + v * v > 1) continue;
            const float z = std::sqrt(1 - u * u - v * v);
            g.px[i] = u, g.py[i] = v, g.pz[i] = z;
            g.nx[i] = u, g.ny[i] = v, g.nz[i] = z;
        }
    return g;
}

/// scene.json and ok.exr (w x h) in `dir`.
void make_inputs(const test::TempDir& dir, int w = 24, int h = 16) {
    test::write_file(dir.file("scene.json"), kScene);
    write_gbuffer_exr(dir.file("ok.exr"), sphere(w, h));
}

std::string shade_args(const test::TempDir& dir) { return "shade --scene " + q(dir.file("scene.json")); }

/// A process started with posix_spawn: its pid, for signals; its stdout and stderr in files.
struct Child {
    pid_t pid = -1;
    std::string out, err;
    /// Waits at most `limit`; -1 when it did not end (it is then killed).
    int wait(std::chrono::seconds limit) {
        const auto deadline = std::chrono::steady_clock::now() + limit;
        int status = 0;
        while (std::chrono::steady_clock::now() < deadline) {
            const pid_t r = ::waitpid(pid, &status, WNOHANG);
            if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        return -1;
    }
};

Child spawn(const test::TempDir& dir, const std::string& args) {
    Child c;
    c.out = dir.file(".child.out");
    c.err = dir.file(".child.err");
    const std::string cmd = "exec " + q(CLSHADE_CLI_PATH) + " " + args + " > " + q(c.out) + " 2> " + q(c.err);
    const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
    REQUIRE(::posix_spawn(&c.pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) == 0);
    return c;
}

/// Waits (at most `limit`) for `path` to exist.
bool wait_for_file(const std::string& path, std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < deadline) {
        if (fs::exists(path)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
}

std::vector<std::string> temporaries(const std::string& dir) {
    std::vector<std::string> t;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) t.push_back(e.path().string());
    return t;
}

} // namespace

TEST_CASE("cli hardening: a FIFO or device among the inputs fails that frame, the batch goes on", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    REQUIRE(::mkfifo(dir.file("f.exr").c_str(), 0600) == 0);
    fs::create_directory(dir.file("o"));
    const Result r = run(dir, shade_args(dir) + " " + q(dir.file("ok.exr")) + " " + q(dir.file("f.exr")) +
                                  " /dev/zero " + q(dir.file("ok.exr")) + " -o " + q(dir.file("o/%d.png")), 120);
    INFO(r.err);
    REQUIRE(r.code == 1); // not 124: it did not hang
    CHECK(fs::exists(dir.file("o/0.png")));
    CHECK(fs::exists(dir.file("o/3.png")));
    CHECK_THAT(r.err, Contains(dir.file("f.exr") + ": not a regular file"));
    CHECK_THAT(r.err, Contains("/dev/zero: not a regular file"));
    CHECK(temporaries(dir.file("o")).empty());
}

TEST_CASE("cli hardening: the first SIGINT or SIGTERM stops a batch promptly", "[cli][hardening]") {
    for (int sig : {SIGINT, SIGTERM}) {
        test::TempDir dir;
        make_inputs(dir, 256, 256);
        fs::create_directory(dir.file("o"));
        std::string inputs;
        for (int k = 0; k < 400; ++k) inputs += " " + q(dir.file("ok.exr"));
        Child c = spawn(dir, shade_args(dir) + " --json" + inputs + " -o " + q(dir.file("o/%d.png")));
        INFO("signal " << sig);
        const bool started = wait_for_file(dir.file("o/0.png"), std::chrono::seconds(120));
        if (!started) c.wait(std::chrono::seconds(0));
        REQUIRE(started);
        REQUIRE(::kill(c.pid, sig) == 0);
        const auto t0 = std::chrono::steady_clock::now();
        const int code = c.wait(std::chrono::seconds(30));
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::string err = test::read_file(c.err), out = test::read_file(c.out);
        INFO(err);
        REQUIRE(code == 130);
        CHECK(seconds < 30);
        CHECK_THAT(err, Contains("clshade: interrupted; ") && Contains("(Ctrl-C again to stop now)"));
        const nlohmann::json j = nlohmann::json::parse(out);
        CHECK(j["totals"]["skipped"].get<int>() > 0);
        CHECK(j["totals"]["ok"].get<int>() >= 1);
        CHECK(temporaries(dir.file("o")).empty());
    }
}

TEST_CASE("cli hardening: G-buffer size limits: flags, environment, a lying header", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir); // 24 x 16 = 384 pixels
    const std::string in = q(dir.file("ok.exr")), out = " -o " + q(dir.file("o.png"));
    Result r = run(dir, shade_args(dir) + " --max-pixels 100 " + in + out);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains("image size 24 x 16 (384 pixels) is above the limit of 16384 pixels a side and 100 pixels in all"));
    r = run(dir, shade_args(dir) + " " + in + out, 120, "CLSHADE_MAX_PIXELS=100");
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains("100 pixels in all"));
    r = run(dir, shade_args(dir) + " --max-side 20 " + in + out);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains("limit of 20 pixels a side"));
    r = run(dir, shade_args(dir) + " --max-pixels 384 --max-side 24 " + in + out);
    CHECK(r.code == 0);
    r = run(dir, shade_args(dir) + " --max-pixels 0 " + in + out);
    CHECK(r.code == 2);

    // A small file whose header claims 16384 x 16384: refused at once.
    GBuffer g = sphere(128, 128);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.px[i] = float(std::sin(double(i)));
    write_gbuffer_exr(dir.file("liar.exr"), g);
    std::string bytes = test::read_file(dir.file("liar.exr"));
    for (const char* attr : {"dataWindow", "displayWindow"}) {
        const std::string key = std::string(attr) + '\0' + "box2i" + '\0';
        const std::size_t at = bytes.find(key);
        REQUIRE(at != std::string::npos);
        const std::int32_t v[4] = {0, 0, 16383, 16383};
        std::memcpy(&bytes[at + key.size() + 4], v, sizeof v);
    }
    test::write_file(dir.file("liar.exr"), bytes);
    const auto t0 = std::chrono::steady_clock::now();
    r = run(dir, shade_args(dir) + " " + q(dir.file("liar.exr")) + out, 120);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains("image size 16384 x 16384 (268435456 pixels) is above the limit"));
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(50));
    // Raised limit: the missing data fails the frame, still without a 12 GB allocation
    // (an address-space limit of 4 GB would turn one into "out of memory").
    r = run(dir, shade_args(dir) + " --max-pixels 300000000 " + q(dir.file("liar.exr")) + out, 120);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains(dir.file("liar.exr") + ": "));
    CHECK_THAT(r.err, !Contains("out of memory"));
}

TEST_CASE("cli hardening: read-ahead flags", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    fs::create_directory(dir.file("o"));
    const std::string three = " " + q(dir.file("ok.exr")) + " " + q(dir.file("ok.exr")) + " " + q(dir.file("ok.exr"));
    for (const std::string flags : {"--read-ahead 0", "--read-ahead 1 --read-ahead-mb 0", "--read-ahead 8"}) {
        INFO(flags);
        const Result r = run(dir, shade_args(dir) + " " + flags + three + " -o " + q(dir.file("o/%d.png")));
        CHECK(r.code == 0);
        CHECK(fs::exists(dir.file("o/2.png")));
    }
    CHECK(run(dir, shade_args(dir) + " --read-ahead 65" + three + " -o " + q(dir.file("o/%d.png"))).code == 2);
    const Result r = run(dir, shade_args(dir) + three + " -o " + q(dir.file("o/%d.png")), 120, "CLSHADE_READ_AHEAD=0");
    CHECK(r.code == 0);
}

TEST_CASE("cli hardening: scene files: devices, FIFOs, size cap, NUL, huge keys", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string rest = " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("o.png"));
    Result r = run(dir, "shade --scene /dev/zero" + rest, 120);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("/dev/zero: not a regular file"));
    REQUIRE(::mkfifo(dir.file("fifo.json").c_str(), 0600) == 0);
    r = run(dir, "shade --scene " + q(dir.file("fifo.json")) + rest, 120);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("not a regular file"));

    // Over 1 MiB with --max-scene-mb 1 (and by the environment variable).
    std::string big = kScene;
    big.insert(big.size() - 2, std::string(",\n  \"background\": [0, 0, 0]") + std::string(1200000, ' '));
    test::write_file(dir.file("big.json"), big);
    r = run(dir, "shade --scene " + q(dir.file("big.json")) + " --max-scene-mb 1" + rest);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("above the scene file size limit of 1048576 bytes"));
    r = run(dir, "shade --scene " + q(dir.file("big.json")) + rest, 120, "CLSHADE_MAX_SCENE_MB=1");
    CHECK(r.code == 2);
    CHECK(run(dir, "shade --scene " + q(dir.file("big.json")) + rest).code == 0);

    test::write_file(dir.file("nul.json"), std::string(kScene) + std::string(1, '\0') + "garbage");
    r = run(dir, "shade --scene " + q(dir.file("nul.json")) + rest);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("NUL byte"));

    std::string huge = kScene;
    huge.insert(1, "\"" + std::string(1 << 20, 'k') + "\": 1,");
    test::write_file(dir.file("key.json"), huge);
    r = run(dir, "shade --scene " + q(dir.file("key.json")) + rest);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("unknown key"));
    CHECK(r.err.size() < 2000);
}

TEST_CASE("cli hardening: --json with a non-UTF-8 file name still prints the summary", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string odd = dir.file("fr\xff\xfe" "ame.exr");
    fs::copy_file(dir.file("ok.exr"), odd);
    fs::create_directory(dir.file("o"));
    const Result r = run(dir, shade_args(dir) + " --json " + q(odd) + " " + q(dir.file("ok.exr")) + " -o " +
                                  q(dir.file("o/%d.png")));
    INFO(r.err);
    CHECK(r.code == 0);
    CHECK(fs::exists(dir.file("o/0.png")));
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK(j["totals"]["ok"] == 2);
    CHECK_THAT(j["frames"][0]["input"].get<std::string>(), Contains("fr\xef\xbf\xbd")); // U+FFFD
    // And the error summary of a failing run with such a name.
    const Result e = run(dir, "shade --json --scene " + q(dir.file("sc\xff.json")) + " " + q(odd) + " -o " +
                                  q(dir.file("o.png")));
    CHECK(e.code == 2);
    CHECK(nlohmann::json::parse(e.out)["exit_code"] == 2);
}

TEST_CASE("cli hardening: outputs keep their mode, stale temporaries are cleaned", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    fs::create_directory(dir.file("o"));
    const std::string args = shade_args(dir) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("o/out.png"));
    REQUIRE(run(dir, args).code == 0);
    REQUIRE(::chmod(dir.file("o/out.png").c_str(), 0604) == 0);

    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) ::_exit(0);
    REQUIRE(::waitpid(child, nullptr, 0) == child);
    const std::string dead = dir.file("o/.out.tmp-" + std::to_string(child) + "-3-777.png");
    const std::string alive = dir.file("o/.out.tmp-" + std::to_string(::getpid()) + "-3-777.png");
    test::write_file(dead, "");
    test::write_file(alive, "");

    const Result r = run(dir, args);
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Contains("removed 1 stale temporary file(s)"));
    CHECK(!fs::exists(dead));
    CHECK(fs::exists(alive));
    struct stat st {};
    REQUIRE(::stat(dir.file("o/out.png").c_str(), &st) == 0);
    CHECK((st.st_mode & 07777) == 0604);
}

// --- Issue 28: three ways to lose a file; usage errors ---------------------------

TEST_CASE("issue 28.1: an output never replaces the scene file", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir);
    // A scene file with an image's name (the JSON is read whatever the extension).
    test::write_file(dir.file("s.png"), kScene);
    test::write_file(dir.file("s.exr"), R"({"eye": [0, 0, 4], "lights": [{"type": "point", "position": [1, 2, 2], "color": [5, 5, 5]}],
      "materials": [{"preset": "plastic", "color": [0.5, 0.5, 0.5], "shininess": 8}],
      "meshes": [{"shape": "sphere"}], "width": 16, "height": 12})");
    const std::string png = test::read_file(dir.file("s.png")), exr = test::read_file(dir.file("s.exr"));
    Result r = run(dir, "shade --scene " + q(dir.file("s.png")) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("s.png")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("scene file"));
    CHECK(test::read_file(dir.file("s.png")) == png);
    // Through another spelling of the same path.
    r = run(dir, "shade --scene " + q(dir.file("s.png")) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("o/../s.png")));
    CHECK(r.code == 2);
    r = run(dir, "render " + q(dir.file("s.exr")) + " -o " + q(dir.file("s.exr")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("scene file"));
    r = run(dir, "render " + q(dir.file("s.exr")) + " -o " + q(dir.file("i.png")) + " --gbuffer " + q(dir.file("s.exr")));
    CHECK(r.code == 2);
    CHECK(test::read_file(dir.file("s.exr")) == exr);
    CHECK(!fs::exists(dir.file("i.png")));
}

TEST_CASE("issue 28.2: render's image and G-buffer cannot be one file", "[cli][hardening][issue28]") {
    test::TempDir dir;
    Result r = run(dir, "render -o " + q(dir.file("img.exr")) + " --gbuffer " + q(dir.file("img.exr")) + " --width 16 --height 12");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("the same file"));
    CHECK(!fs::exists(dir.file("img.exr")));
    r = run(dir, "render -o " + q(dir.file("img.exr")) + " --gbuffer " + q(dir.file("./x/../img.exr")) + " --width 16 --height 12");
    CHECK(r.code == 2);
}

TEST_CASE("issue 28.3: the overwrite check compares files (device and inode), not paths", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir);
    fs::create_directories(dir.file("a"));
    fs::create_directories(dir.file("b"));
    fs::copy_file(dir.file("ok.exr"), dir.file("a/x.exr"));
    const std::string before = test::read_file(dir.file("a/x.exr"));
    // A hard link: another path, the same file.
    fs::create_hard_link(dir.file("a/x.exr"), dir.file("h.exr"));
    Result r = run(dir, shade_args(dir) + " " + q(dir.file("a/x.exr")) + " -o " + q(dir.file("h.exr")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("would overwrite an input"));
    // A bind mount of a onto b, in a private mount namespace (skipped where that is not allowed).
    const std::string cmd = "unshare -m sh -c " +
                            q("mount --bind " + q(dir.file("a")) + " " + q(dir.file("b")) + " && exec timeout -k 5 240 " +
                              q(CLSHADE_CLI_PATH) + " " + shade_args(dir) + " " + q(dir.file("a/x.exr")) + " -o " +
                              q(dir.file("b/x.exr"))) +
                            " > " + q(dir.file(".bind.out")) + " 2> " + q(dir.file(".bind.err"));
    if (std::system("unshare -m sh -c 'mount --bind / /mnt' 2>/dev/null") != 0) {
        WARN("no private mount namespace here: the bind-mount case is skipped");
    } else {
        const int status = std::system(cmd.c_str());
        CHECK(WEXITSTATUS(status) == 2);
        CHECK_THAT(test::read_file(dir.file(".bind.err")), Contains("would overwrite an input"));
    }
    CHECK(test::read_file(dir.file("a/x.exr")) == before);
}

TEST_CASE("issue 28.3: the atomic writers refuse a protected file just before the rename", "[hardening][issue28][unit]") {
    test::TempDir dir;
    write_gbuffer_exr(dir.file("in.exr"), sphere(8, 6));
    const std::string before = test::read_file(dir.file("in.exr"));
    fs::create_hard_link(dir.file("in.exr"), dir.file("alias.exr"));
    fs::create_symlink(dir.file("in.exr"), dir.file("link.exr"));
    protect_from_overwrite({dir.file("in.exr")});
    Image img(8, 6);
    for (const char* target : {"in.exr", "alias.exr", "link.exr"}) {
        INFO(target);
        CHECK_THROWS_WITH(write_image(dir.file(target), img), Contains("is an input of this run"));
        CHECK_THROWS_AS(write_gbuffer_exr(dir.file(target), sphere(8, 6)), IoError);
    }
    CHECK(test::read_file(dir.file("in.exr")) == before);
    CHECK_NOTHROW(write_image(dir.file("other.exr"), img));
    clear_overwrite_protection();
    CHECK_NOTHROW(write_image(dir.file("alias.exr"), img));
    // No temporaries left behind.
    for (const std::string& e : dir.entries()) CHECK(e.find(".tmp-") == std::string::npos);
}

TEST_CASE("issue 28.15/16: usage errors print the --json summary; counts say 'at least 1'", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string in = q(dir.file("ok.exr")), out = q(dir.file("o.png"));
    for (const std::string& args : {shade_args(dir) + " --json --bogus " + in + " -o " + out,
                                    "shade --json " + in + " -o " + out,
                                    shade_args(dir) + " --json --alpha sideways " + in + " -o " + out,
                                    shade_args(dir) + " --json --max-pixels 0 " + in + " -o " + out,
                                    "render --json --bogus -o " + out, std::string("bogus --json")}) {
        INFO(args);
        const Result r = run(dir, args);
        CHECK(r.code == 2);
        REQUIRE_FALSE(r.out.empty());
        const auto j = nlohmann::json::parse(r.out);
        CHECK(j["exit_code"] == 2);
        CHECK_FALSE(j["error"].get<std::string>().empty());
    }
    Result r = run(dir, shade_args(dir) + " --json " + in + " -o " + out, 240, "CLSHADE_MAX_PIXELS=abc");
    CHECK(r.code == 2);
    CHECK(nlohmann::json::parse(r.out)["exit_code"] == 2);
    r = run(dir, shade_args(dir) + " --max-pixels 0 " + in + " -o " + out);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("must be at least 1, got 0"));
    CHECK(r.err.size() < 300);
    r = run(dir, shade_args(dir) + " --max-side -3 " + in + " -o " + out);
    CHECK_THAT(r.err, Contains("must be at least 1"));
    // Decided: `clshade bogus` names the word and the subcommands.
    r = run(dir, "bogus");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("unknown subcommand \"bogus\"") && Contains("shade, render"));
}

TEST_CASE("issue 28.18: CLSHADE_DUMP_DIR that is not a writable directory is a usage error", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string args = shade_args(dir) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("o.png"));
    Result r = run(dir, args, 240, "CLSHADE_DUMP_DIR=" + q(dir.file("missing")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("CLSHADE_DUMP_DIR") && Contains("no such directory"));
    r = run(dir, args, 240, "CLSHADE_DUMP_DIR=" + q(dir.file("scene.json")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("not a directory"));
    CHECK(!fs::exists(dir.file("o.png")));
    fs::create_directories(dir.file("dumps"));
    r = run(dir, args, 240, "CLSHADE_DUMP_DIR=" + q(dir.file("dumps")));
    CHECK(r.code == 0);
}

TEST_CASE("issue 28 decided: SIGHUP stops like SIGTERM, with the --json summary", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir, 64, 48);
    std::string list;
    for (int i = 0; i < 40; ++i) list += " " + q(dir.file("ok.exr"));
    // Forty frames of one file: a pattern gives each its own output.
    Child c = spawn(dir, shade_args(dir) + " --json" + list + " -o " + q(dir.file("out/%03d.png")));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!fs::exists(dir.file("out/000.png")) && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ::kill(c.pid, SIGHUP);
    const int code = c.wait(std::chrono::seconds(120));
    CHECK(code == 130);
    const std::string out = test::read_file(c.out);
    REQUIRE_FALSE(out.empty());
    CHECK(nlohmann::json::parse(out).contains("frames"));
}

TEST_CASE("issue 28 decided: a sign is not part of a frame number (shot_-5 is frame 5)", "[cli][hardening][issue28]") {
    test::TempDir dir;
    make_inputs(dir);
    fs::copy_file(dir.file("ok.exr"), dir.file("shot_-5.exr"));
    fs::copy_file(dir.file("ok.exr"), dir.file("shot_5.exr"));
    Result r = run(dir, shade_args(dir) + " " + q(dir.file("shot_-5.exr")) + " " + q(dir.file("shot_5.exr")) + " -o " +
                            q(dir.file("out/####.png")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("would both write") && Contains("0005.png"));
    r = run(dir, shade_args(dir) + " " + q(dir.file("shot_-5.exr")) + " -o " + q(dir.file("out/####.png")));
    CHECK(r.code == 0);
    CHECK(fs::exists(dir.file("out/0005.png")));
}

#endif // CLSHADE_CLI_PATH

// --- The CLI red team (issue 28's second round) ----------------------------------

#ifdef CLSHADE_CLI_PATH
TEST_CASE("red team: an output never replaces an OBJ file the scene reads", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    // OBJ files with an image's name (an OBJ is read whatever its extension).
    const std::string obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";
    for (const char* name : {"occ.png", "mesh.png", "mesh.exr"}) test::write_file(dir.file(name), obj);
    const std::string lights = R"("eye": [0, 0, 4], "lights": [{"type": "point", "position": [1, 2, 2], "color": [5, 5, 5]}],
      "materials": [{"preset": "plastic", "color": [0.5, 0.5, 0.5], "shininess": 8}])";
    test::write_file(dir.file("occ.json"), "{" + lights + R"(, "occluders": [{"obj": "occ.png"}]})");
    test::write_file(dir.file("mesh.json"),
                     "{" + lights + R"(, "width": 16, "height": 12, "meshes": [{"obj": "mesh.png"}, {"obj": "mesh.exr"}]})");
    Result r = run(dir, "shade --scene " + q(dir.file("occ.json")) + " " + q(dir.file("ok.exr")) + " -o " +
                            q(dir.file("sub/../occ.png")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("would overwrite the OBJ file") && Contains("occ.png"));
    r = run(dir, "render " + q(dir.file("mesh.json")) + " -o " + q(dir.file("mesh.png")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("would overwrite the OBJ file"));
    r = run(dir, "render " + q(dir.file("mesh.json")) + " -o " + q(dir.file("r.png")) + " --gbuffer " + q(dir.file("mesh.exr")));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("would overwrite the OBJ file"));
    for (const char* name : {"occ.png", "mesh.png", "mesh.exr"}) CHECK(test::read_file(dir.file(name)) == obj);
    CHECK(!fs::exists(dir.file("r.png")));
}
#endif // CLSHADE_CLI_PATH

#ifdef CLSHADE_CLI_PATH
TEST_CASE("red team: demo and figures that cannot write their outputs exit 1, not 2", "[cli][hardening]") {
    test::TempDir dir;
    // A directory where the image goes: the write fails as a full disk's does.
    fs::create_directories(dir.file("d/default.png"));
    fs::create_directories(dir.file("f/fig1_light_directions.png"));
    for (const std::string& args :
         {"demo --json -o " + q(dir.file("d")) + " --width 16 --height 16",
          "figures --json -o " + q(dir.file("f")) + " --quick --only fig1_light_directions.png"}) {
        INFO(args);
        const Result r = run(dir, args);
        CHECK(r.code == 1);
        CHECK_THAT(r.err, Contains("cannot write"));
        REQUIRE_FALSE(r.out.empty());
        CHECK(nlohmann::json::parse(r.out)["exit_code"] == 1);
    }
}
#endif // CLSHADE_CLI_PATH

#ifdef CLSHADE_CLI_PATH
TEST_CASE("red team: a second signal of another kind stops at once too", "[cli][hardening]") {
    for (auto [first, second] : {std::pair<int, int>{SIGINT, SIGTERM}, {SIGTERM, SIGINT}, {SIGHUP, SIGINT}}) {
        INFO("signals " << first << " then " << second);
        test::TempDir dir;
        make_inputs(dir, 512, 512);
        std::string list;
        for (int i = 0; i < 40; ++i) list += " " + q(dir.file("ok.exr"));
        Child c = spawn(dir, shade_args(dir) + " --json" + list + " -o " + q(dir.file("out/%03d.exr")));
        const bool started = wait_for_file(dir.file("out/000.exr"), std::chrono::seconds(120));
        if (!started) c.wait(std::chrono::seconds(0));
        REQUIRE(started);
        ::kill(c.pid, first);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        ::kill(c.pid, second);
        CHECK(c.wait(std::chrono::seconds(60)) == 130);
        CHECK_THAT(test::read_file(c.out), Contains("interrupted again: stopped at once"));
    }
}

TEST_CASE("red team: a --json summary that cannot be written is an error, not exit 0", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string cmd = q(CLSHADE_CLI_PATH) + " " + shade_args(dir) + " --json " + q(dir.file("ok.exr")) + " -o " +
                            q(dir.file("o.png")) + " > /dev/full 2> " + q(dir.file("err"));
    const int status = std::system(("timeout -k 5 240 sh -c " + q(cmd)).c_str());
    CHECK(WEXITSTATUS(status) == 1);
    CHECK_THAT(test::read_file(dir.file("err")), Contains("cannot write the --json summary"));
    CHECK(fs::exists(dir.file("o.png"))); // the image itself was written
}
#endif // CLSHADE_CLI_PATH

#ifdef CLSHADE_CLI_PATH
TEST_CASE("red team decided: a plain -o keeps %%; a shard reads only its own frames' scenes", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    // Only a pattern (one %d or a # run) unescapes %%: a plain file name is taken as it is.
    Result r = run(dir, shade_args(dir) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("a%%b.png")));
    CHECK(r.code == 0);
    CHECK(fs::exists(dir.file("a%%b.png")));
    r = run(dir, shade_args(dir) + " " + q(dir.file("ok.exr")) + " -o " + q(dir.file("p/a%%b%d.png")));
    CHECK(r.code == 0);
    CHECK(fs::exists(dir.file("p/a%b0.png")));
    // Frames 1 and 2, a scene for frame 1 only: shard 0/2 (frame 1) runs, shard 1/2 fails.
    fs::copy_file(dir.file("ok.exr"), dir.file("f.0001.exr"));
    fs::copy_file(dir.file("ok.exr"), dir.file("f.0002.exr"));
    fs::copy_file(dir.file("scene.json"), dir.file("s.0001.json"));
    const std::string shot = "shade --scene " + q(dir.file("s.####.json")) + " " + q(dir.file("f.0001.exr")) + " " +
                             q(dir.file("f.0002.exr")) + " -o " + q(dir.file("o/r.####.png")) + " --shard ";
    r = run(dir, shot + "0/2");
    CHECK(r.code == 0);
    CHECK(fs::exists(dir.file("o/r.0001.png")));
    r = run(dir, shot + "1/2");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("s.0002.json: no such file"));
}
#endif // CLSHADE_CLI_PATH
