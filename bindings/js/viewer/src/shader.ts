// The fragment shader: one ray per pixel through the DAG of every part
// (node words and per-child prefix sums in integer textures), the colour of
// the hit from the attribute texture, lit as `svdag render` lights it.

export const MAX_PARTS = 16;
export const TEXTURE_WIDTH_LOG = 12; // 4096 texels per row

export const VERTEX_SHADER = `#version 300 es
in vec2 aPosition;
void main() { gl_Position = vec4(aPosition, 0.0, 1.0); }
`;

export const FRAGMENT_SHADER = `#version 300 es
precision highp float;
precision highp int;
precision highp usampler2D;

uniform usampler2D uWords;   // node words; leaves as (lo, hi) word pairs
uniform usampler2D uPrefix;  // per pointer word: the attributes of the siblings before it
uniform highp sampler2D uColors; // RGBA8 sRGB per attribute index; alpha 0: not loaded
uniform highp sampler2D uNormals; // RGBA8 (n + 1) / 2 per attribute index; alpha 0: none
uniform int uLevelBase[22];  // first word of each file level
uniform int uLeafLevel;      // file level of the leaves (depth - 2)
uniform int uPartCount;
uniform int uPartRootLevel[${MAX_PARTS}];
uniform int uPartRoot[${MAX_PARTS}];     // word address of the root, -1: nothing to draw
uniform uint uPartBase[${MAX_PARTS}];    // attribute_base
uniform int uPartStop[${MAX_PARTS}];     // part level of the cubes drawn
uniform int uDepth;
uniform bool uLod;
uniform bool uHasColors;
uniform int uShading;        // 0 lambert (face normals), 1 flat, 2 lambert (stored normals)
uniform vec3 uEye, uForward, uRight, uUp, uLight;
uniform vec2 uHalf;          // half extents of the image plane at distance 1
uniform vec2 uSize;          // pixels
uniform vec3 uBackground;    // sRGB 0..1

layout(location = 0) out vec4 outColor;
layout(location = 1) out uvec4 outIndex; // attribute index + 1 of the hit, 0 for none

const int TW = ${1 << 12};
const int TW_LOG = ${12};

uint word(int a) { return texelFetch(uWords, ivec2(a & (TW - 1), a >> TW_LOG), 0).r; }
uint prefixAt(int a) { return texelFetch(uPrefix, ivec2(a & (TW - 1), a >> TW_LOG), 0).r; }

uint popc(uint v) {
  v = v - ((v >> 1) & 0x55555555u);
  v = (v & 0x33333333u) + ((v >> 2) & 0x33333333u);
  return (((v + (v >> 4)) & 0x0F0F0F0Fu) * 0x01010101u) >> 24;
}

uint cellOf(uint lo, uint hi, int c) {
  return c < 4 ? (lo >> uint(8 * c)) & 255u : (hi >> uint(8 * (c - 4))) & 255u;
}

struct Hit { float t; int axis; uint index; bool found; };

Hit tracePart(int p, vec3 o, vec3 d) {
  Hit miss = Hit(1e30, -1, 0u, false);
  int R = uPartRootLevel[p];
  int pd = uDepth - R;
  int stop = uPartStop[p];
  float N = exp2(float(pd));
  int n = 1 << pd;
  vec3 inv = vec3(abs(d.x) > 1e-12 ? 1.0 / d.x : 1e30, abs(d.y) > 1e-12 ? 1.0 / d.y : 1e30, abs(d.z) > 1e-12 ? 1.0 / d.z : 1e30);
  vec3 t0 = -o * inv, t1 = (vec3(N) - o) * inv;
  vec3 tn = min(t0, t1), tf = max(t0, t1);
  float tmin = max(max(tn.x, tn.y), tn.z);
  float tmax = min(min(tf.x, tf.y), tf.z);
  if (tmax <= max(tmin, 0.0)) return miss;
  int axis = -1;
  float t = 0.0;
  ivec3 ip;
  if (tmin > 0.0) {
    t = tmin;
    axis = tn.x >= tn.y && tn.x >= tn.z ? 0 : (tn.y >= tn.z ? 1 : 2);
    ip = clamp(ivec3(floor(o + d * t)), ivec3(0), ivec3(n - 1));
    if (axis == 0) ip.x = d.x > 0.0 ? 0 : n - 1;
    if (axis == 1) ip.y = d.y > 0.0 ? 0 : n - 1;
    if (axis == 2) ip.z = d.z > 0.0 ? 0 : n - 1;
  } else {
    ip = clamp(ivec3(floor(o)), ivec3(0), ivec3(n - 1));
  }
  int addr[22];
  uint idx[22];
  int level = 0;
  addr[0] = uPartRoot[p];
  idx[0] = uPartBase[p];
  for (int iter = 0; iter < 4096; iter++) {
    int e = 0;
    bool hit = false;
    for (int guard = 0; guard < 24; guard++) {
      if (level >= stop) { hit = true; break; }
      int fileLevel = R + level;
      if (fileLevel < uLeafLevel) {
        uint h = word(addr[level]);
        uint mask = h & 255u;
        int s = pd - level - 1;
        int c = ((ip.x >> s) & 1) | (((ip.y >> s) & 1) << 1) | (((ip.z >> s) & 1) << 2);
        if ((mask & (1u << uint(c))) == 0u) { e = s; break; }
        int k = int(popc(mask & ((1u << uint(c)) - 1u)));
        uint ptr = word(addr[level] + 1 + k);
        uint before = prefixAt(addr[level] + 1 + k);
        idx[level + 1] = uLod ? idx[level] + 1u + before : idx[level] + before;
        addr[level + 1] = uLevelBase[fileLevel + 1] + (fileLevel + 1 == uLeafLevel ? 2 * int(ptr) : int(ptr));
        level++;
      } else {
        uint lo = word(addr[level]);
        uint hi = word(addr[level] + 1);
        int c = ((ip.x >> 1) & 1) | (((ip.y >> 1) & 1) << 1) | (((ip.z >> 1) & 1) << 2);
        uint bits = cellOf(lo, hi, c);
        if (level == pd - 2) {
          if (bits == 0u) { e = 1; break; }
          uint ci = idx[level];
          if (uLod) {
            ci += 1u;
            for (int j = 0; j < c; j++) { uint b = cellOf(lo, hi, j); if (b != 0u) ci += 1u + popc(b); }
          } else {
            for (int j = 0; j < c; j++) ci += popc(cellOf(lo, hi, j));
          }
          idx[level + 1] = ci;
          addr[level + 1] = addr[level];
          level++;
        } else {
          int v = (ip.x & 1) | ((ip.y & 1) << 1) | ((ip.z & 1) << 2);
          if ((bits & (1u << uint(v))) == 0u) { e = 0; break; }
          uint below = popc(bits & ((1u << uint(v)) - 1u));
          idx[level + 1] = uLod ? idx[level] + 1u + below : idx[level] + below;
          addr[level + 1] = addr[level];
          level++;
        }
      }
    }
    if (hit) return Hit(t, axis, idx[level], true);
    // Step out of the empty cube of edge 2^e holding ip.
    int size = 1 << e;
    ivec3 corner = (ip >> e) << e;
    vec3 far = vec3(corner) + vec3(d.x > 0.0 ? float(size) : 0.0, d.y > 0.0 ? float(size) : 0.0, d.z > 0.0 ? float(size) : 0.0);
    vec3 te = (far - o) * inv;
    axis = te.x <= te.y && te.x <= te.z ? 0 : (te.y <= te.z ? 1 : 2);
    t = min(min(te.x, te.y), te.z);
    if (t >= tmax) return miss;
    ivec3 next = clamp(ivec3(floor(o + d * t)), corner, corner + ivec3(size - 1));
    if (axis == 0) next.x = d.x > 0.0 ? corner.x + size : corner.x - 1;
    if (axis == 1) next.y = d.y > 0.0 ? corner.y + size : corner.y - 1;
    if (axis == 2) next.z = d.z > 0.0 ? corner.z + size : corner.z - 1;
    if (any(lessThan(next, ivec3(0))) || any(greaterThanEqual(next, ivec3(n)))) return miss;
    while (level > 0 && any(notEqual(next >> (pd - level), ip >> (pd - level)))) level--;
    ip = next;
  }
  return miss;
}

float toLinear(float v) { return v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4); }
float toSrgb(float v) { v = clamp(v, 0.0, 1.0); return v <= 0.0031308 ? v * 12.92 : 1.055 * pow(v, 1.0 / 2.4) - 0.055; }

void main() {
  vec2 f = gl_FragCoord.xy;
  float x = (2.0 * f.x / uSize.x - 1.0) * uHalf.x;
  float y = (2.0 * f.y / uSize.y - 1.0) * uHalf.y;
  vec3 dir = uForward + x * uRight + y * uUp;
  Hit best = Hit(1e30, -1, 0u, false);
  int bestPart = -1;
  for (int p = 0; p < ${MAX_PARTS}; p++) {
    if (p >= uPartCount) break;
    if (uPartRoot[p] < 0) continue;
    float scale = exp2(float(uPartRootLevel[p]));
    Hit h = tracePart(p, uEye / scale, dir / scale);
    if (h.found && h.t < best.t) { best = h; bestPart = p; }
  }
  if (!best.found) {
    outColor = vec4(uBackground, 1.0);
    outIndex = uvec4(0u);
    return;
  }
  vec3 srgb = vec3(200.0 / 255.0);
  if (uHasColors) {
    ivec2 at = ivec2(int(best.index & 4095u), int(best.index >> 12));
    vec4 c = texelFetch(uColors, at, 0);
    if (c.a > 0.5) srgb = c.rgb;
  }
  outIndex = uvec4(best.index + 1u, uint(bestPart), 0u, 0u);
  if (uShading == 1) { outColor = vec4(srgb, 1.0); return; }
  vec3 nrm = best.axis >= 0 ? vec3(0.0) : -normalize(dir);
  if (best.axis == 0) nrm.x = dir.x > 0.0 ? -1.0 : 1.0;
  if (best.axis == 1) nrm.y = dir.y > 0.0 ? -1.0 : 1.0;
  if (best.axis == 2) nrm.z = dir.z > 0.0 ? -1.0 : 1.0;
  if (uShading == 2) {
    // The stored normal, turned towards the viewer (stored normals may
    // face either way), as svdag render lights it.
    vec4 t = texelFetch(uNormals, ivec2(int(best.index & 4095u), int(best.index >> 12)), 0);
    vec3 n = t.rgb * 2.0 - 1.0;
    if (t.a > 0.5 && dot(n, n) > 1e-6) {
      n = normalize(n);
      nrm = dot(n, dir) > 0.0 ? -n : n;
    }
  }
  float lambert = max(dot(nrm, uLight), 0.0);
  float k = 0.25 + 0.75 * lambert;
  vec3 lin = vec3(toLinear(srgb.r), toLinear(srgb.g), toLinear(srgb.b)) * k;
  outColor = vec4(toSrgb(lin.r), toSrgb(lin.g), toSrgb(lin.b), 1.0);
}
`;
