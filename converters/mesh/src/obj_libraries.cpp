// obj_libraries.cpp - what Assimp does not say about an OBJ file's
// materials: a `mtllib` library that is missing, or a `usemtl` material that
// no library defines, silently becomes Assimp's default material. We read
// the statements ourselves and warn, naming the line.
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "scene.hpp"

namespace svdag_mesh_impl {

namespace {

// The statement's argument: the rest of the line without surrounding
// blanks (Assimp, too, takes the rest of the line as one name).
bool statement(const std::string &line, const char *keyword, std::string &argument) {
    size_t at = line.find_first_not_of(" \t");
    if (at == std::string::npos) return false;
    const size_t n = std::char_traits<char>::length(keyword);
    if (line.compare(at, n, keyword) != 0 || at + n >= line.size() ||
        (line[at + n] != ' ' && line[at + n] != '\t'))
        return false;
    size_t begin = line.find_first_not_of(" \t", at + n);
    size_t end = line.find_last_not_of(" \t\r");
    if (begin == std::string::npos || end < begin) return false;
    argument = line.substr(begin, end - begin + 1);
    return true;
}

} // namespace

void check_obj_libraries(const std::string &path, const std::string &dir,
                         std::vector<std::string> &warnings) {
    std::ifstream in(path);
    if (!in) return; // Assimp has read it; nothing to add
    std::set<std::string> defined, reported;
    std::vector<std::pair<std::string, unsigned>> used;
    bool any_library = false, library_missing = false;
    std::string line, name;
    unsigned number = 0;
    while (std::getline(in, line)) {
        number++;
        if (statement(line, "mtllib", name)) {
            any_library = true;
            std::string file = name;
            for (char &c : file)
                if (c == '\\') c = '/';
            std::ifstream library(!file.empty() && file[0] == '/' ? file : dir + file);
            if (!library) {
                library_missing = true;
                warnings.push_back(
                    "material library '" + name + "' (mtllib, line " + std::to_string(number) +
                    ") not found beside the OBJ file: its materials use the default color");
                continue;
            }
            std::string entry, material;
            while (std::getline(library, entry))
                if (statement(entry, "newmtl", material)) defined.insert(material);
        } else if (statement(line, "usemtl", name)) {
            used.emplace_back(name, number);
        }
    }
    // Without any library every usemtl is undefined: one warning says it.
    if (!any_library && !used.empty()) {
        warnings.push_back("material '" + used[0].first + "' (usemtl, line " +
                           std::to_string(used[0].second) +
                           ") is used but the OBJ file names no material library (mtllib): the "
                           "default color is used");
        return;
    }
    if (library_missing) return; // its materials were reported with it
    for (const auto &u : used) {
        if (defined.count(u.first) || reported.count(u.first)) continue;
        reported.insert(u.first);
        if (reported.size() > 8) {
            warnings.push_back("more undefined materials follow (not listed)");
            break;
        }
        warnings.push_back("material '" + u.first + "' (usemtl, line " + std::to_string(u.second) +
                           ") is not defined by any material library: the default color is used");
    }
}

} // namespace svdag_mesh_impl
