#!/usr/bin/python3
"""The GLSL examples of shaders/README.md compile: the complete shader as it
stands, the host-resolved variant built from it as the README describes,
and the custom accessor inside a minimal shader.

    check_readme_glsl.py GLSLANG README SHADER_DIR WORKDIR
"""
import os
import re
import subprocess
import sys


def compile_shader(glslang, source, include, path):
    with open(path, "w") as f:
        f.write(source)
    proc = subprocess.run([glslang, "-V", "--target-env", "vulkan1.2", "-I" + include, path,
                           "-o", path + ".spv"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        print("FAIL: %s does not compile:\n%s" % (path, proc.stdout.decode(errors="replace")))
        return False
    return True


def main():
    glslang, readme, include, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    blocks = re.findall(r"```glsl\n(.*?)```", open(readme).read(), re.S)
    if len(blocks) < 3:
        print("FAIL: expected 3 glsl blocks in %s, found %d" % (readme, len(blocks)))
        return 1
    complete = blocks[0]
    # The host-resolved variant: the push constants gain the summary's
    # address, the include moves after them, the dag argument becomes 0u.
    resolved = complete.replace('#include "svdag_decode.h"\n', "")
    resolved = resolved.replace("layout(push_constant) uniform Push {\n",
                                "layout(push_constant) uniform Push {\n    uint64_t dag;\n", 1)
    resolved = resolved.replace("} pc;\n", '} pc;\n#define SVDAG_DAG_ADDRESS pc.dag\n#include "svdag_decode.h"\n', 1)
    resolved = resolved.replace("    svdag_dag dag = svdag_dag_load(pc.image);\n", "    uint dag = 0u;\n")
    accessor = ("#version 450\n#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require\n"
                "#extension GL_EXT_nonuniform_qualifier : require\n"
                "#extension GL_GOOGLE_include_directive : require\n" + blocks[2] +
                "layout(local_size_x = 1) in;\n"
                "layout(binding = 1, std430) writeonly buffer Out { uint o[]; };\n"
                "void main() {\n    svdag_dag d = svdag_dag_load(0u);\n"
                "    svdag_part p = svdag_part_load(0u, d, 0u);\n"
                "    o[0] = svdag_node_at(0u, d, p, 1u, 2u, 3u, p.depth, 1u).found;\n}\n")
    ok = all([compile_shader(glslang, complete, include, os.path.join(work, "complete.comp")),
              compile_shader(glslang, resolved, include, os.path.join(work, "resolved.comp")),
              compile_shader(glslang, accessor, include, os.path.join(work, "accessor.comp"))])
    if ok:
        print("ok: the README's GLSL examples compile")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
