#include "engine/kernel_source.hpp"

#include <set>
#include <sstream>

#include <clshade/error.hpp>

#include "engine/embedded_kernels.hpp"

namespace clshade::detail {

const std::string& embedded_file(const std::string& name) {
    for (const EmbeddedFile& f : embedded_kernels())
        if (name == f.name) return f.text;
    throw Error("internal: kernel source '" + name + "' is not embedded in the library");
}

namespace {

void expand(const std::string& name, std::set<std::string>& seen, std::ostringstream& out) {
    if (!seen.insert(name).second) return;
    std::istringstream in(embedded_file(name));
    std::string line;
    out << "#line 1 \"" << name << "\"\n";
    int lineno = 0;
    while (std::getline(in, line)) {
        ++lineno;
        const auto first = line.find_first_not_of(" \t");
        if (first != std::string::npos && line.compare(first, 8, "#include") == 0) {
            const auto q1 = line.find('"', first);
            const auto q2 = q1 == std::string::npos ? q1 : line.find('"', q1 + 1);
            if (q2 != std::string::npos) {
                expand(line.substr(q1 + 1, q2 - q1 - 1), seen, out);
                out << "#line " << lineno + 1 << " \"" << name << "\"\n";
                continue;
            }
        }
        out << line << '\n';
    }
}

} // namespace

std::string assemble_source(const std::string& prolog, const std::vector<std::string>& roots) {
    std::ostringstream out;
    out << prolog;
    std::set<std::string> seen;
    for (const std::string& r : roots) expand(r, seen, out);
    return out.str();
}

std::string kernel_source(const std::string& prolog) {
    return assemble_source(prolog, {"deferred.cl", "cull.cl", "vertex.cl"});
}

} // namespace clshade::detail
