// WebGL2 state of the viewer: the DAG and the colours in integer and RGBA8
// textures, the ray-casting pass into an offscreen target with a second,
// integer attachment holding each pixel's attribute index (read back to
// find the colour chunks a view needs), blitted to the canvas.

import { Camera, lightDirection } from "./camera.js";
import { FRAGMENT_SHADER, MAX_PARTS, TEXTURE_WIDTH_LOG, VERTEX_SHADER } from "./shader.js";

const TW = 1 << TEXTURE_WIDTH_LOG;

export interface PartUniform {
  rootLevel: number;
  rootAddress: number; // -1: not drawn
  attributeBase: number;
  stop: number; // part level of the cubes drawn
}

export interface DrawState {
  camera: Camera;
  depth: number;
  leafLevel: number;
  levelBase: number[];
  parts: PartUniform[];
  lod: boolean;
  hasColors: boolean;
  shading: number;
  background: [number, number, number];
}

function compile(gl: WebGL2RenderingContext, type: number, source: string): WebGLShader {
  const s = gl.createShader(type)!;
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(s)}`);
  return s;
}

export class Gpu {
  readonly gl: WebGL2RenderingContext;
  private readonly program: WebGLProgram;
  private words: WebGLTexture | null = null;
  private prefix: WebGLTexture | null = null;
  private colors: WebGLTexture | null = null;
  private normals: WebGLTexture | null = null;
  private wordRows = 0;
  private colorRows = 0;
  private fbo: WebGLFramebuffer | null = null;
  private fboColor: WebGLTexture | null = null;
  private fboIndex: WebGLTexture | null = null;
  private width = 0;
  private height = 0;
  private readonly uniforms = new Map<string, WebGLUniformLocation | null>();
  readonly maxTextureSize: number;

  constructor(readonly canvas: HTMLCanvasElement) {
    const gl = canvas.getContext("webgl2", { preserveDrawingBuffer: true, antialias: false });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.maxTextureSize = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    const program = gl.createProgram()!;
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX_SHADER));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT_SHADER));
    gl.bindAttribLocation(program, 0, "aPosition");
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(`shader link: ${gl.getProgramInfoLog(program)}`);
    this.program = program;
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
  }

  private u(name: string): WebGLUniformLocation | null {
    if (!this.uniforms.has(name)) this.uniforms.set(name, this.gl.getUniformLocation(this.program, name));
    return this.uniforms.get(name)!;
  }

  private texture(internal: number, width: number, height: number): WebGLTexture {
    const gl = this.gl;
    const t = gl.createTexture()!;
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texStorage2D(gl.TEXTURE_2D, 1, internal, width, height);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    return t;
  }

  /** Room for `words` node and leaf words (and as many prefixes). */
  allocateGeometry(words: number): void {
    const gl = this.gl;
    const rows = Math.max(1, Math.ceil(words / TW));
    if (rows > this.maxTextureSize) throw new Error(`the DAG (${words} words) does not fit this GPU's textures (${TW} x ${this.maxTextureSize})`);
    if (this.words) gl.deleteTexture(this.words);
    if (this.prefix) gl.deleteTexture(this.prefix);
    this.words = this.texture(gl.R32UI, TW, rows);
    this.prefix = this.texture(gl.R32UI, TW, rows);
    this.wordRows = rows;
  }

  /** Colour and normal textures for `count` attributes (kept when they
   * already have that size). */
  ensureAttributes(count: number): void {
    const gl = this.gl;
    const rows = Math.max(1, Math.ceil(count / TW));
    if (rows > this.maxTextureSize) throw new Error(`${count} attributes do not fit this GPU's textures`);
    if (this.colors && rows === this.colorRows) return;
    if (this.colors) gl.deleteTexture(this.colors);
    if (this.normals) gl.deleteTexture(this.normals);
    this.colors = this.texture(gl.RGBA8, TW, rows);
    this.normals = this.texture(gl.RGBA8, TW, rows);
    this.colorRows = rows;
    this.clear(this.normals);
    this.clear(this.colors);
  }

  /** Every colour "not loaded" (alpha 0), as before a stream is chosen. */
  clearColors(): void {
    if (this.colors) this.clear(this.colors);
  }

  private clear(t: WebGLTexture): void {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, TW, this.colorRows, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(TW * this.colorRows * 4));
  }

  /** Writes u32 values at texel `start` onwards of a TW-wide texture. */
  private upload(t: WebGLTexture, start: number, data: Uint32Array | Uint8Array, channels: number, format: number, type: number): void {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    const count = data.length / channels;
    let at = 0;
    while (at < count) {
      const texel = start + at;
      const x = texel % TW, y = Math.floor(texel / TW);
      const left = count - at;
      let w: number, h: number;
      if (x !== 0 || left < TW) {
        w = Math.min(TW - x, left);
        h = 1;
      } else {
        w = TW;
        h = Math.floor(left / TW);
      }
      gl.texSubImage2D(gl.TEXTURE_2D, 0, x, y, w, h, format, type, data.subarray(at * channels, (at + w * h) * channels));
      at += w * h;
    }
  }

  uploadWords(start: number, data: Uint32Array): void {
    this.upload(this.words!, start, data, 1, this.gl.RED_INTEGER, this.gl.UNSIGNED_INT);
  }

  uploadPrefixes(start: number, data: Uint32Array): void {
    this.upload(this.prefix!, start, data, 1, this.gl.RED_INTEGER, this.gl.UNSIGNED_INT);
  }

  /** RGBA8 colours of attributes [first, first + rgba.length / 4). */
  uploadColors(first: number, rgba: Uint8Array): void {
    this.upload(this.colors!, first, rgba, 4, this.gl.RGBA, this.gl.UNSIGNED_BYTE);
  }

  /** RGBA8 normals ((n + 1) / 2) of attributes [first, first + rgba.length / 4). */
  uploadNormals(first: number, rgba: Uint8Array): void {
    this.upload(this.normals!, first, rgba, 4, this.gl.RGBA, this.gl.UNSIGNED_BYTE);
  }

  private resize(): void {
    const gl = this.gl;
    const w = this.canvas.width, h = this.canvas.height;
    if (w === this.width && h === this.height && this.fbo) return;
    this.width = w;
    this.height = h;
    if (this.fbo) gl.deleteFramebuffer(this.fbo);
    if (this.fboColor) gl.deleteTexture(this.fboColor);
    if (this.fboIndex) gl.deleteTexture(this.fboIndex);
    this.fboColor = this.texture(gl.RGBA8, w, h);
    this.fboIndex = this.texture(gl.RGBA32UI, w, h);
    this.fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, this.fboColor, 0);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT1, gl.TEXTURE_2D, this.fboIndex, 0);
    gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.COLOR_ATTACHMENT1]);
  }

  draw(s: DrawState): void {
    const gl = this.gl;
    this.resize();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.viewport(0, 0, this.width, this.height);
    gl.useProgram(this.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.words);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.prefix);
    gl.activeTexture(gl.TEXTURE2);
    if (!this.colors) this.ensureAttributes(1);
    gl.bindTexture(gl.TEXTURE_2D, this.colors);
    gl.activeTexture(gl.TEXTURE3);
    gl.bindTexture(gl.TEXTURE_2D, this.normals);
    gl.uniform1i(this.u("uNormals"), 3);
    gl.uniform1i(this.u("uWords"), 0);
    gl.uniform1i(this.u("uPrefix"), 1);
    gl.uniform1i(this.u("uColors"), 2);
    const base = new Int32Array(22);
    s.levelBase.forEach((b, i) => (base[i] = b));
    gl.uniform1iv(this.u("uLevelBase[0]"), base);
    gl.uniform1i(this.u("uLeafLevel"), s.leafLevel);
    gl.uniform1i(this.u("uDepth"), s.depth);
    const n = Math.min(s.parts.length, MAX_PARTS);
    gl.uniform1i(this.u("uPartCount"), n);
    const rootLevel = new Int32Array(MAX_PARTS), root = new Int32Array(MAX_PARTS), stop = new Int32Array(MAX_PARTS);
    const partBase = new Uint32Array(MAX_PARTS);
    for (let p = 0; p < n; p++) {
      rootLevel[p] = s.parts[p].rootLevel;
      root[p] = s.parts[p].rootAddress;
      stop[p] = s.parts[p].stop;
      partBase[p] = s.parts[p].attributeBase;
    }
    gl.uniform1iv(this.u("uPartRootLevel[0]"), rootLevel);
    gl.uniform1iv(this.u("uPartRoot[0]"), root);
    gl.uniform1iv(this.u("uPartStop[0]"), stop);
    gl.uniform1uiv(this.u("uPartBase[0]"), partBase);
    gl.uniform1i(this.u("uLod"), s.lod ? 1 : 0);
    gl.uniform1i(this.u("uHasColors"), s.hasColors ? 1 : 0);
    gl.uniform1i(this.u("uShading"), s.shading);
    const c = s.camera;
    gl.uniform3fv(this.u("uEye"), c.eye);
    gl.uniform3fv(this.u("uForward"), c.forward);
    gl.uniform3fv(this.u("uRight"), c.right);
    gl.uniform3fv(this.u("uUp"), c.up);
    gl.uniform3fv(this.u("uLight"), lightDirection(c));
    gl.uniform2f(this.u("uHalf"), c.halfWidth, c.halfHeight);
    gl.uniform2f(this.u("uSize"), this.width, this.height);
    gl.uniform3fv(this.u("uBackground"), s.background);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.fbo);
    gl.readBuffer(gl.COLOR_ATTACHMENT0);
    gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
    gl.blitFramebuffer(0, 0, this.width, this.height, 0, 0, this.width, this.height, gl.COLOR_BUFFER_BIT, gl.NEAREST);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  /** The distinct attribute indices hit by the last frame. */
  visibleIndices(): Set<number> {
    const gl = this.gl;
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.fbo);
    gl.readBuffer(gl.COLOR_ATTACHMENT1);
    const data = new Uint32Array(this.width * this.height * 4);
    gl.readPixels(0, 0, this.width, this.height, gl.RGBA_INTEGER, gl.UNSIGNED_INT, data);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    const out = new Set<number>();
    for (let i = 0; i < data.length; i += 4) if (data[i] !== 0) out.add(data[i] - 1);
    return out;
  }

  /** GPU memory of the textures, in bytes. */
  textureBytes(): number {
    return 8 * TW * this.wordRows + 8 * TW * this.colorRows;
  }
}
