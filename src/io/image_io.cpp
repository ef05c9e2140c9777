// Image files: write_image / read_image (io.hpp), and the atomic OIIO writer the
// G-buffer writer shares.
#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <random>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>

#include "io/exr_header_check.hpp"
#include "io/oiio_util.hpp"

namespace clshade {
namespace detail {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) { return std::strerror(e); }

/// Removes the file at `path` on destruction unless released.
class TempFile {
public:
    explicit TempFile(std::string path) : path_(std::move(path)) {}
    ~TempFile() {
        if (!path_.empty()) std::remove(path_.c_str());
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
    const std::string& path() const { return path_; }
    void release() { path_.clear(); }

private:
    std::string path_;
};

/// The temporary-file name prefix and extension for `target`:
/// ".<stem>.tmp-" ... "<ext>" (OIIO picks the format by the extension). A name as
/// long as the target's may be at the file system's limit (255 bytes): the stem is
/// shortened rather than fail where the target itself would not.
std::pair<std::string, std::string> temp_name_parts(const fs::path& t) {
    std::string stem = t.stem().string();
    if (stem.size() > 200) stem.resize(200);
    return {"." + stem + ".tmp-", t.extension().string().substr(0, 16)};
}

/// The directory `target` goes into must exist and be writable: checked before any
/// encoding, so an unwritable place fails before the work.
void check_writable_directory(const std::string& target) {
    const fs::path dir = fs::path(target).parent_path();
    std::error_code ec;
    if (!dir.empty() && !fs::is_directory(dir, ec))
        throw IoError(target + ": cannot write: directory " + dir.string() + " does not exist");
    if (::access(dir.empty() ? "." : dir.c_str(), W_OK | X_OK) != 0)
        throw IoError(target + ": cannot write: " + errno_text(errno));
}

/// Creates a new file next to `target` ".<name>.tmp-<pid>-<n>-<random><ext>"
/// (exclusive creation, mode 0666 less the umask, like a new target would get) and
/// returns its path and an open descriptor.
std::pair<std::string, int> create_temp_next_to(const std::string& target) {
    const fs::path t(target);
    const fs::path dir = t.parent_path();
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    const auto [prefix, ext] = temp_name_parts(t);
    for (int attempt = 0; attempt < 16; ++attempt) {
        const std::string name = prefix + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" +
                                 std::to_string(rd() % 1000000) + ext;
        const std::string tmp = (dir / name).string();
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) return {tmp, fd};
        if (errno != EEXIST) throw IoError(target + ": cannot write: " + errno_text(errno));
    }
    throw IoError(target + ": cannot write: no unique temporary file name in " + dir.string());
}

} // namespace

std::string one_line(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s.empty() ? "unknown error" : s;
}

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

void check_size_limits(const std::string& path, std::int64_t width, std::int64_t height, const SizeLimits& limits) {
    const double pixels = double(width) * double(height); // sides up to 2^32: no overflow
    const bool side = limits.max_side > 0 && (width > limits.max_side || height > limits.max_side);
    const bool all = limits.max_pixels > 0 && pixels > double(limits.max_pixels);
    if (!side && !all) return;
    // The count in 128 bits: 2^32 x 2^32 is 2^64, one past std::uint64_t (it printed 0).
    unsigned __int128 count = (unsigned __int128)(std::uint64_t(std::max<std::int64_t>(width, 0))) *
                              std::uint64_t(std::max<std::int64_t>(height, 0));
    std::string digits;
    do digits.insert(digits.begin(), char('0' + int(count % 10))), count /= 10;
    while (count > 0);
    throw IoError(path + ": image size " + std::to_string(width) + " x " + std::to_string(height) + " (" +
                  digits + " pixels) is above the limit of " +
                  std::to_string(limits.max_side) + " pixels a side and " + std::to_string(limits.max_pixels) +
                  " pixels in all");
}

std::unique_ptr<OIIO::ImageInput> open_image(const std::string& path, const char* expected_format,
                                             const SizeLimits* limits) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec == std::errc::too_many_symbolic_link_levels)
        throw IoError(path + ": too many levels of symbolic links (a symlink loop)");
    if (!fs::exists(st)) throw IoError(path + ": no such file");
    if (fs::is_directory(st)) throw IoError(path + ": is a directory, not an image file");
    // A regular file only: OIIO would block for good opening a FIFO (while holding a
    // lock that every other open waits on) and read a device such as /dev/zero forever.
    if (!fs::is_regular_file(st)) throw IoError(path + ": not a regular file (a device, FIFO or socket)");
    check_exr_header_sizes(path, fs::file_size(path, ec), limits);
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        std::string err = one_line(OIIO::geterror());
        std::FILE* f = std::fopen(path.c_str(), "rb");
        if (!f) throw IoError(path + ": cannot open for reading: " + errno_text(errno));
        std::fclose(f);
        throw IoError(path + ": not a readable image" +
                      std::string(expected_format && std::strcmp(expected_format, "openexr") == 0
                                      ? " (expected OpenEXR)" : "") + ": " + err);
    }
    if (expected_format && std::strcmp(in->format_name(), expected_format) != 0) {
        const std::string actual = in->format_name();
        in->close();
        throw IoError(path + ": not an " + std::string(std::strcmp(expected_format, "openexr") == 0
                                                          ? "OpenEXR" : expected_format) +
                      " file (it reads as " + actual + ")");
    }
    return in;
}

namespace {

/// All of `bytes` into the open temporary `fd`, checking every write and the close:
/// a full disk or a file size limit is an error here, not a short file. The file
/// takes the mode and (where permitted) owner and group of an existing `target`,
/// which it is about to replace.
void write_all(const std::string& target, int fd, const std::vector<unsigned char>& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        ssize_t k = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) {
            const int e = k < 0 ? errno : EIO;
            ::close(fd);
            throw IoError(target + ": cannot write: " + errno_text(e));
        }
        done += std::size_t(k);
    }
    struct stat old {};
    if (::stat(target.c_str(), &old) == 0 && S_ISREG(old.st_mode)) {
        // Owner first: chown may clear set-id bits that fchmod then restores. Only root
        // (or the owner, for the group) may give a file away: failing that is no error.
        if (old.st_uid != ::geteuid() || old.st_gid != ::getegid())
            if (::fchown(fd, old.st_uid, old.st_gid) != 0) (void)::fchown(fd, (uid_t)-1, old.st_gid);
        if (::fchmod(fd, old.st_mode & 07777) != 0) {
            const int e = errno;
            ::close(fd);
            throw IoError(target + ": cannot write: cannot keep the file's mode: " + errno_text(e));
        }
    }
    if (::close(fd) != 0) throw IoError(target + ": cannot write: " + errno_text(errno));
}

} // namespace

namespace {

std::mutex protected_mutex;
std::set<std::pair<dev_t, ino_t>>& protected_files() {
    static std::set<std::pair<dev_t, ino_t>> files;
    return files;
}

/// Throws IoError when `target` (the entry itself, or what it links to) is a protected
/// file: called just before each rename over it.
void check_not_protected(const std::string& target) {
    std::lock_guard<std::mutex> lock(protected_mutex);
    if (protected_files().empty()) return;
    struct stat st {};
    for (int follow = 0; follow < 2; ++follow)
        if ((follow ? ::stat(target.c_str(), &st) : ::lstat(target.c_str(), &st)) == 0 &&
            protected_files().count({st.st_dev, st.st_ino}))
            throw IoError(target + ": cannot write: it is an input of this run (the same file; nothing was replaced)");
}

} // namespace

void write_image_atomic(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc format,
                        const void* data) {
    write_parts_atomic(path, {spec}, {format}, {data});
}

void write_parts_atomic(const std::string& path, const std::vector<OIIO::ImageSpec>& specs,
                        const std::vector<OIIO::TypeDesc>& formats, const std::vector<const void*>& data) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw IoError(path + ": cannot write: is a directory");
    check_writable_directory(path); // first: an unwritable place fails before any work
    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw IoError(path + ": cannot write: " + one_line(OIIO::geterror()));
    // Encode into memory, then write the bytes ourselves: OIIO's writers do not all
    // notice a failed write (PNG), and this way every failure is caught before the rename.
    if (!out->supports("ioproxy"))
        throw IoError(path + ": cannot write: the " + std::string(out->format_name()) +
                      " writer cannot encode to memory");
    if (specs.size() > 1 && !out->supports("multiimage"))
        throw IoError(path + ": cannot write: the " + std::string(out->format_name()) +
                      " writer holds one image, not " + std::to_string(specs.size()) + " parts");
    if (specs.size() > 1 || std::strcmp(out->format_name(), "tiff") == 0) {
        // OIIO 2.4 does not route a multi-part OpenEXR through an IOProxy (it writes
        // nothing there), and its TIFF writer leaves out the image directory there: these
        // go straight into the temporary, which OpenEXR's and libtiff's own write checks
        // cover (an error fails the write here).
        auto [tmp_path, fd] = create_temp_next_to(path);
        ::close(fd);
        TempFile tmp(tmp_path);
        bool ok = out->open(tmp.path(), int(specs.size()), specs.data());
        for (std::size_t i = 0; i < specs.size() && ok; ++i) {
            if (i > 0) ok = out->open(tmp.path(), specs[i], OIIO::ImageOutput::AppendSubimage);
            ok = ok && out->write_image(formats[i], data[i]);
        }
        std::string err = ok ? "" : one_line(out->geterror());
        if (!out->close() && ok) {
            ok = false;
            err = one_line(out->geterror());
        }
        if (!ok) throw IoError(path + ": cannot write: " + err);
        struct stat old {};
        if (::stat(path.c_str(), &old) == 0 && S_ISREG(old.st_mode)) (void)::chmod(tmp.path().c_str(), old.st_mode & 07777);
        check_not_protected(path);
        if (std::rename(tmp.path().c_str(), path.c_str()) != 0)
            throw IoError(path + ": cannot write: " + errno_text(errno));
        tmp.release();
        return;
    }
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    const bool opened = out->set_ioproxy(&proxy) && out->open(path, specs[0]);
    if (!opened) throw IoError(path + ": cannot write: " + one_line(out->geterror()));
    bool ok = out->write_image(formats[0], data[0]);
    std::string err = ok ? "" : one_line(out->geterror());
    if (!out->close() && ok) {
        ok = false;
        err = one_line(out->geterror());
    }
    if (!ok) throw IoError(path + ": cannot write: " + err);

    // Only now, with the bytes ready, does the temporary exist: an interruption
    // during the encoding (the long part) leaves nothing behind.
    auto [tmp_path, fd] = create_temp_next_to(path);
    TempFile tmp(tmp_path);
    write_all(path, fd, bytes);
    check_not_protected(path);
    if (std::rename(tmp.path().c_str(), path.c_str()) != 0)
        throw IoError(path + ": cannot write: " + errno_text(errno));
    tmp.release();
}

} // namespace detail

void protect_from_overwrite(const std::vector<std::string>& paths) {
    std::lock_guard<std::mutex> lock(detail::protected_mutex);
    for (const std::string& p : paths) {
        struct stat st {};
        if (::stat(p.c_str(), &st) == 0) detail::protected_files().insert({st.st_dev, st.st_ino});
    }
}

void clear_overwrite_protection() {
    std::lock_guard<std::mutex> lock(detail::protected_mutex);
    detail::protected_files().clear();
}

std::string file_identity(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    std::error_code ec;
    const std::filesystem::path abs = std::filesystem::absolute(path, ec).lexically_normal();
    // "missing/../x": the kernel cannot resolve it, its lexical form can.
    if (!ec && ::stat(abs.c_str(), &st) == 0) return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    std::filesystem::path parent = abs.parent_path();
    if (parent.empty()) parent = ".";
    if (!ec && ::stat(parent.c_str(), &st) == 0 && abs.has_filename())
        return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) + "/" + abs.filename().string();
    return ec ? path : abs.string();
}

std::size_t remove_stale_temporaries(const std::vector<std::string>& targets) {
    namespace fs = std::filesystem;
    // One scan per directory, whatever the number of outputs in it.
    std::map<std::string, std::set<std::pair<std::string, std::string>>> wanted; // dir -> (prefix, ext)
    for (const std::string& target : targets) {
        const fs::path t(target);
        wanted[t.parent_path().empty() ? std::string(".") : t.parent_path().string()].insert(
            detail::temp_name_parts(t));
    }
    std::size_t removed = 0;
    for (const auto& [dir, names] : wanted) {
        std::error_code ec;
        for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
            // ".<stem>.tmp-<pid>-<n>-<random><ext>" of a process that no longer runs.
            const std::string name = it->path().filename().string();
            const std::size_t at = name.rfind(".tmp-");
            if (name.empty() || name[0] != '.' || at == std::string::npos || at == 0) continue;
            const std::string prefix = name.substr(0, at + 5);
            std::size_t p = at + 5, fields = 0;
            std::string pid_text;
            while (fields < 3) {
                const std::size_t q = name.find_first_not_of("0123456789", p);
                if (q == p || q - p > 12) break;
                if (fields == 0) pid_text = name.substr(p, q - p);
                ++fields;
                p = q;
                if (fields < 3) {
                    if (p >= name.size() || name[p] != '-') break;
                    ++p;
                }
            }
            if (fields != 3 || !names.count({prefix, name.substr(p)})) continue;
            const long pid = std::stol(pid_text);
            if (pid <= 0 || pid == long(::getpid())) continue;
            if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue; // alive, or not ours to ask
            std::error_code rm;
            if (it->is_regular_file(rm) && fs::remove(it->path(), rm)) ++removed;
        }
    }
    return removed;
}

namespace detail {
} // namespace detail

// --- Public -------------------------------------------------------------------------

void write_image(const std::string& path, const Image& image) { write_image(path, image, OutputOptions{}); }

} // namespace clshade
