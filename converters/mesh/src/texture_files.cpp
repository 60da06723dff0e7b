// texture_files.cpp - textures referred to by file name (texture_files.hpp).
#include "texture_files.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace svdag_mesh_impl {

std::string TextureFiles::resolve(std::string ref) const {
    std::replace(ref.begin(), ref.end(), '\\', '/');
    std::vector<std::string> candidates;
    if (!ref.empty() && ref[0] == '/')
        candidates.push_back(ref);
    else
        candidates.push_back(dir_ + ref);
    size_t slash = ref.find_last_of('/');
    if (slash != std::string::npos) candidates.push_back(dir_ + ref.substr(slash + 1));
    for (const std::string &c : candidates) {
        FILE *f = std::fopen(c.c_str(), "rb");
        if (f) {
            std::fclose(f);
            return c;
        }
    }
    return std::string();
}

void TextureFiles::warn(const std::string &text) {
    if (std::find(scene_.warnings.begin(), scene_.warnings.end(), text) == scene_.warnings.end())
        scene_.warnings.push_back(text);
}

bool TextureFiles::known(const std::string &key, int *index) const {
    auto found = by_key_.find(key);
    if (found == by_key_.end()) return false;
    *index = found->second;
    return true;
}

int TextureFiles::add(Texture &&texture, const std::string &key) {
    used_ += texture.memory_bytes();
    scene_.textures.push_back(std::move(texture));
    const int index = int(scene_.textures.size() - 1);
    by_key_[key] = index;
    return index;
}

void TextureFiles::refuse(const std::string &key, const std::string &ref,
                          const std::string &reason) {
    warn("texture " + ref + " is not used: " + reason + " (using the material color)");
    scene_.missing_texture_count++;
    by_key_[key] = -1;
}

int TextureFiles::load(const std::string &ref, bool srgb) {
    const std::string path = resolve(ref);
    if (path.empty()) {
        int index;
        if (known("missing:" + ref, &index)) return -1;
        warn("texture not found: " + ref + " (using the material color)");
        scene_.missing_texture_count++;
        by_key_["missing:" + ref] = -1;
        return -1;
    }
    const std::string key = srgb ? path : "linear:" + path;
    int index;
    if (known(key, &index)) return index;
    std::vector<uint8_t> bytes;
    std::string reason;
    Texture t;
    t.name = ref;
    t.srgb = srgb;
    bool ok = read_whole_file(path, bytes);
    if (!ok)
        reason = std::string("the file cannot be read: ") + std::strerror(errno);
    else
        ok = t.decode(bytes.data(), bytes.size(), remaining(), &reason);
    if (!ok) {
        refuse(key, ref, reason);
        return -1;
    }
    return add(std::move(t), key);
}

} // namespace svdag_mesh_impl
