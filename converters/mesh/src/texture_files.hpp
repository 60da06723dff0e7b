// texture_files.hpp - the textures a model refers to by file name: where
// the file is (the model's folder, Windows separators, the bare name), its
// decoding under the scene's texture budget, and one decoded copy per file.
// Shared by the Assimp loader and the PLY mesh reader.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "scene.hpp"

namespace svdag_mesh_impl {

class TextureFiles {
  public:
    TextureFiles(svdag_mesh_scene &scene, const std::string &dir, uint64_t budget)
        : scene_(scene), dir_(dir), budget_(budget) {}

    // The file for a reference as written in the source: Windows-style
    // separators turned around, relative paths taken from the model's
    // folder, and when that fails the bare file name there (exports often
    // carry the author's absolute paths). "" when none exists.
    std::string resolve(std::string ref) const;

    // Index of the decoded texture for a file reference, or -1 (warned,
    // counted as missing): not found, unreadable, not decodable, or above
    // the budget. srgb false: a data texture (metallic-roughness), decoded
    // linear and kept apart from an sRGB use of the same file.
    int load(const std::string &ref, bool srgb = true);

    // Bytes of the budget left, and the bookkeeping of a texture decoded
    // elsewhere (embedded images) under key.
    uint64_t remaining() const { return budget_ > used_ ? budget_ - used_ : 0; }
    int add(Texture &&texture, const std::string &key);
    // key -> index seen before (-1 included); false when new.
    bool known(const std::string &key, int *index) const;
    void refuse(const std::string &key, const std::string &ref, const std::string &reason);

    // A warning once, however many materials share its cause.
    void warn(const std::string &text);

  private:
    svdag_mesh_scene &scene_;
    std::string dir_;
    uint64_t budget_, used_ = 0;
    std::map<std::string, int> by_key_;
};

} // namespace svdag_mesh_impl
