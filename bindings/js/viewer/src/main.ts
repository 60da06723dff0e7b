// The svdag web viewer: opens a .svdag by URL (HTTP Range requests) or by
// drag-and-drop, shows it coarse to fine as the levels arrive, then with
// its colours (for a chunked stream, only the chunks the view needs).

import { CodedStream, FetchRangeSource, RangeReader, RawStream, SvdagError } from "../../src/index.js";
import type { AttributeStream, ByteSource } from "../../src/index.js";
import { Camera, ISO_VIEW, setupCamera, Vec3, View } from "./camera.js";
import { Gpu, PartUniform } from "./gpu.js";
import { chunkColors, ColorMapping, colorMapping, levelPrefixes, rawColors, voxelBox } from "./scene.js";
import { describe } from "./info.js";

const $ = <T extends HTMLElement>(id: string): T => document.getElementById(id) as T;

/** A dropped file read slice by slice, like a URL. */
class BlobSource implements ByteSource {
  constructor(private readonly blob: Blob) {}
  async read(offset: number, length: number): Promise<Uint8Array> {
    return new Uint8Array(await this.blob.slice(offset, offset + length).arrayBuffer());
  }
}

interface ViewerEvent { kind: "open" | "level" | "geometry" | "coarse" | "colors" | "chunk" | "full" | "error"; level?: number; bytes: number; ms: number; message?: string }

/** What the page exposes for tests and scripts (window.svdagViewer). */
class Viewer {
  events: ViewerEvent[] = [];
  state: "idle" | "loading" | "ready" | "error" = "idle";
  error: string | null = null;
  private gpu: Gpu;
  private reader: RangeReader | null = null;
  private started = 0;
  /** The view a file opens with (the page's URL may change it). */
  readonly initialView: View = { ...ISO_VIEW };
  private view: View = { ...ISO_VIEW };
  private box: { min: Vec3; max: Vec3 } = { min: [0, 0, 0], max: [1, 1, 1] };
  private userMoved = false;
  private lod = -1; // -1: the finest available
  private shading = 0;
  private streamIndex = -1;
  private streamChannel = 0;
  private mapping: ColorMapping | null = null;
  private colorsLoaded = false;
  private levelBase: number[] = [];
  private rendering = false;
  private pendingChunks = new Set<number>();
  private generation = 0;
  private idleWaiters: (() => void)[] = [];
  frames = 0;
  /** Milliseconds of each frame (the draw, the read-back of the indices). */
  frameMs: number[] = [];
  /** With ?keepFirstFrame=1: the first coarse frame as a PNG data URL. */
  keepFirstFrame = false;
  firstFrame: string | null = null;

  constructor(readonly canvas: HTMLCanvasElement) {
    this.gpu = new Gpu(canvas);
    this.bindControls();
  }

  private elapsed(): number {
    return Math.round(performance.now() - this.started);
  }

  private record(e: Omit<ViewerEvent, "ms" | "bytes">): void {
    this.events.push({ ...e, bytes: this.reader ? this.reader.bytesLoaded : 0, ms: this.elapsed() });
  }

  // ---- loading ------------------------------------------------------------

  async openUrl(url: string): Promise<void> {
    await this.open(new FetchRangeSource(url), url);
  }

  async openFile(file: File): Promise<void> {
    await this.open(new BlobSource(file), file.name);
  }

  private async open(source: ByteSource, name: string): Promise<void> {
    const generation = ++this.generation;
    this.reset();
    this.state = "loading";
    this.started = performance.now();
    $("name").textContent = name;
    try {
      const r = await RangeReader.open(source);
      if (generation !== this.generation) return;
      this.reader = r;
      this.record({ kind: "open" });
      this.allocate();
      this.showInfo();
      // Fetching does not wait for drawing: each level is drawn when the
      // next animation frame comes, whatever has arrived by then.
      while (await r.nextLevel()) {
        if (generation !== this.generation) return;
        this.levelArrived();
        this.record({ kind: "level", level: r.reader.availableLevels });
        void this.render();
      }
      this.record({ kind: "geometry" });
      this.showInfo();
      await this.loadNormals();
      await this.chooseStream(this.defaultStream(), 0);
      this.state = "ready";
    } catch (e) {
      if (generation !== this.generation) return;
      this.fail(e);
    }
  }

  private reset(): void {
    this.reader = null;
    this.view = { ...this.initialView };
    this.events = [];
    this.frames = 0;
    this.frameMs = [];
    this.firstFrame = null;
    this.error = null;
    this.userMoved = false;
    this.colorsLoaded = false;
    this.streamIndex = -1;
    this.streamChannel = 0;
    this.shading = 0;
    ($("shading") as HTMLSelectElement).value = "0";
    (($("shading") as HTMLSelectElement).querySelector("option[value='2']") as HTMLOptionElement).disabled = true;
    this.mapping = null;
    this.pendingChunks.clear();
    this.lod = -1;
    $("error").hidden = true;
    $("error").textContent = "";
    $("info").textContent = "";
    this.updateStatus();
  }

  private fail(e: unknown): void {
    this.state = "error";
    const message = e instanceof SvdagError ? `This file cannot be shown: ${e.message}` : `Error: ${(e as Error).message}`;
    this.error = message;
    this.record({ kind: "error", message });
    const box = $("error");
    box.textContent = message;
    box.hidden = false;
    this.updateStatus();
    this.resolveIdle();
  }

  private allocate(): void {
    const r = this.reader!;
    let words = 0;
    for (const e of r.directory) if (e.type === 0x0011) words += Math.ceil((e.decodedLength - 16) / 4) + 2;
    this.gpu.allocateGeometry(words);
  }

  private levelArrived(): void {
    const r = this.reader!.reader;
    const L = r.availableLevels - 1;
    const level = r.levels[L];
    const base = L === 0 ? 0 : this.levelBase[L - 1] + (r.levels[L - 1].leaf ? 2 : 1) * r.levels[L - 1].itemCount;
    this.levelBase[L] = base;
    // The base of the next level follows from this one's size: pointers of
    // the deepest level are followed to draw its children's cubes.
    this.levelBase[L + 1] = base + (level.leaf ? 2 : 1) * level.itemCount;
    this.gpu.uploadWords(base, level.leaf ? level.leaves : level.words);
    if (L > 0) this.gpu.uploadPrefixes(this.levelBase[L - 1], levelPrefixes(r, L - 1));
    if (!this.userMoved) this.box = voxelBox(r);
    this.updateStatus();
    this.updateLodChoices();
  }

  private defaultStream(): number {
    const r = this.reader!;
    const colorSpace = r.reader.metadataValue("svdag.color_space");
    for (const e of r.streamEntries()) {
      // Prefer colour semantics; a stream's semantic needs its header, so
      // take the first stream whose type is a colour codec, or the first raw one.
      if (e.type !== 0x0020) return e.param;
    }
    const first = r.streamEntries()[0];
    void colorSpace;
    return first ? first.param : -1;
  }

  /** The first normal attribute (a 3-channel normal stream, or channels
   * 3..5 of a generic 6-channel one), for lambert with stored normals. */
  private async loadNormals(): Promise<void> {
    const r = this.reader!;
    if (r.reader.info!.counterMode === 2) return;
    const colorSpace = r.reader.metadataValue("svdag.color_space");
    for (const e of r.streamEntries()) {
      if (e.type !== 0x0020) continue;
      const s = await r.openStream(e.param);
      const m = s.semantic === "normal" && s.channelCount === 3 ? colorMapping(s, colorSpace) : colorMapping(s, colorSpace, 3);
      if (!m || !(s instanceof RawStream)) continue;
      this.gpu.ensureAttributes(r.reader.info!.attributeCount);
      this.gpu.uploadNormals(0, rawColors(s, m, 0, s.elementCount));
      this.shading = 2;
      const option = $("shading").querySelector("option[value='2']") as HTMLOptionElement;
      option.disabled = false;
      ($("shading") as HTMLSelectElement).value = "2";
      this.showInfo();
      return;
    }
  }

  private async chooseStream(index: number, channel = 0): Promise<void> {
    this.streamIndex = index;
    this.streamChannel = channel;
    this.colorsLoaded = false;
    this.mapping = null;
    const r = this.reader!;
    const info = r.reader.info!;
    if (index < 0 || info.counterMode === 2) {
      this.colorsLoaded = true;
      await this.render();
      return;
    }
    const stream = await r.openStream(index);
    const mapping = colorMapping(stream, r.reader.metadataValue("svdag.color_space"), channel);
    this.mapping = mapping;
    this.gpu.ensureAttributes(info.attributeCount);
    this.gpu.clearColors();
    this.showInfo();
    if (!mapping) {
      this.colorsLoaded = true;
      await this.render();
      return;
    }
    if (stream instanceof RawStream) {
      this.gpu.uploadColors(0, rawColors(stream, mapping, 0, stream.elementCount));
      this.colorsLoaded = true;
    } else if (stream instanceof CodedStream && stream.chunkCount === 0) {
      await r.loadChunk(stream, 0);
      this.gpu.uploadColors(0, chunkColors(stream, 0, mapping));
      this.colorsLoaded = true;
    }
    this.record({ kind: "colors" });
    await this.render();
  }

  private currentStream(): AttributeStream | undefined {
    return this.streamIndex >= 0 ? this.reader?.reader.stream(this.streamIndex) : undefined;
  }

  // ---- drawing ------------------------------------------------------------

  /** The grid level of the cubes drawn (the file depth: voxels). */
  stopLevel(): number {
    const r = this.reader!.reader;
    const info = r.info!;
    const k = r.availableLevels;
    const finest = k >= info.levelCount ? info.depth : k;
    return this.lod < 0 ? finest : Math.min(this.lod, finest);
  }

  private camera(): Camera {
    return setupCamera(this.view, this.box.min, this.box.max, this.canvas.width, this.canvas.height);
  }

  private partUniforms(stop: number): PartUniform[] {
    const r = this.reader!.reader;
    const k = r.availableLevels;
    return r.parts!.map((p) => ({
      rootLevel: p.rootLevel,
      rootAddress: p.empty || p.rootLevel >= k ? -1 : this.levelBase[p.rootLevel] + (r.levels[p.rootLevel].leaf ? 2 * p.root : p.root),
      attributeBase: p.attributeBase,
      stop: Math.min(stop - p.rootLevel >= 0 ? stop : 0, p.depth),
    }));
  }

  private scheduled: Promise<void> | null = null;

  /** Draws the current state at the next animation frame (one draw however
   * often it is asked for in between); then fetches the colour chunks the
   * frame needs. */
  render(): Promise<void> {
    if (!this.scheduled) {
      this.scheduled = new Promise((resolve) => {
        requestAnimationFrame(() => {
          this.scheduled = null;
          try {
            this.drawNow();
          } catch (e) {
            this.fail(e);
          }
          resolve();
        });
      });
    }
    return this.scheduled;
  }

  private drawNow(): void {
    if (!this.reader || !this.reader.reader.info || !this.reader.reader.parts || this.reader.reader.availableLevels === 0) return;
    if (this.rendering) return;
    this.rendering = true;
    const t0 = performance.now();
    try {
      const r = this.reader.reader;
      const info = r.info!;
      const stop = this.stopLevel();
      this.gpu.draw({
        camera: this.camera(), depth: info.depth, leafLevel: info.depth - 2, levelBase: this.levelBase,
        parts: this.partUniforms(stop), lod: info.attributeMode === 1, hasColors: this.mapping !== null,
        shading: this.shading, background: [48 / 255, 52 / 255, 60 / 255],
      });
      this.gpu.gl.finish(); // so that frame times and "full detail" mean a finished image
      this.frames++;
      if (this.frames === 1) {
        this.record({ kind: "coarse", level: stop });
        if (this.keepFirstFrame) this.firstFrame = this.canvas.toDataURL("image/png");
      }
      this.updateStatus();
      this.requestVisibleChunks();
      this.frameMs.push(performance.now() - t0);
    } finally {
      this.rendering = false;
    }
  }

  private requestVisibleChunks(): void {
    const stream = this.currentStream();
    if (!(stream instanceof CodedStream) || stream.chunkCount === 0 || !this.mapping || !this.reader!.reader.geometryComplete) {
      this.checkFull();
      return;
    }
    const needed = new Set<number>();
    for (const i of this.gpu.visibleIndices()) {
      if (i >= stream.elementCount) continue;
      const k = stream.chunkOf(i);
      if (!stream.isLoaded(k) && !this.pendingChunks.has(k)) needed.add(k);
    }
    const mapping = this.mapping;
    const generation = this.generation;
    for (const k of needed) {
      this.pendingChunks.add(k);
      this.reader!.loadChunk(stream, k).then(() => {
        if (generation !== this.generation) return;
        this.pendingChunks.delete(k);
        this.gpu.uploadColors(stream.chunks[k].firstElement, chunkColors(stream, k, mapping));
        this.record({ kind: "chunk", level: k });
        if (this.pendingChunks.size === 0) void this.render();
      }, (e) => this.fail(e));
    }
    if (needed.size === 0) {
      this.colorsLoaded = true;
      this.checkFull();
    }
  }

  private checkFull(): void {
    const r = this.reader!.reader;
    const full = r.geometryComplete && this.colorsLoaded && this.pendingChunks.size === 0 && this.state !== "error";
    if (full && this.streamIndex !== -2 && !this.events.some((e) => e.kind === "full") && (this.streamIndex >= 0 || this.colorsLoaded)) {
      if (this.lod < 0) this.record({ kind: "full" });
    }
    if (full) this.resolveIdle();
  }

  private resolveIdle(): void {
    const waiters = this.idleWaiters;
    this.idleWaiters = [];
    for (const w of waiters) w();
  }

  /** Resolves when the view is drawn with everything it needs loaded. */
  whenIdle(): Promise<void> {
    return new Promise((resolve) => {
      this.idleWaiters.push(resolve);
      void this.render();
    });
  }

  // ---- controls -----------------------------------------------------------

  setLod(level: number): Promise<void> {
    this.lod = level;
    ($("lod") as HTMLSelectElement).value = String(level);
    return this.whenIdle();
  }

  setShading(mode: number): Promise<void> {
    this.shading = mode;
    ($("shading") as HTMLSelectElement).value = String(mode);
    return this.whenIdle();
  }

  setView(azimuth: number, elevation: number, zoom = 1): Promise<void> {
    this.view = { ...this.view, azimuth, elevation, zoom };
    return this.whenIdle();
  }

  private bindControls(): void {
    const canvas = this.canvas;
    let dragging: { x: number; y: number } | null = null;
    canvas.addEventListener("pointerdown", (e) => { dragging = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener("pointerup", () => { dragging = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!dragging) return;
      this.userMoved = true;
      this.view.azimuth -= (e.clientX - dragging.x) * 0.4;
      this.view.elevation = Math.max(-89.9, Math.min(89.9, this.view.elevation + (e.clientY - dragging.y) * 0.4));
      dragging = { x: e.clientX, y: e.clientY };
      void this.render();
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.userMoved = true;
      this.view.zoom *= Math.exp(-e.deltaY * 0.001);
      void this.render();
    }, { passive: false });
    $("lod").addEventListener("change", (e) => void this.setLod(Number((e.target as HTMLSelectElement).value)));
    $("shading").addEventListener("change", (e) => void this.setShading(Number((e.target as HTMLSelectElement).value)));
    $("stream").addEventListener("change", (e) => {
      const [index, channel] = (e.target as HTMLSelectElement).value.split(":").map(Number);
      this.chooseStream(index, channel).catch((err) => this.fail(err));
    });
    $("open").addEventListener("click", () => {
      const url = ($("url") as HTMLInputElement).value.trim();
      if (url) void this.openUrl(url);
    });
    $("file").addEventListener("change", (e) => {
      const f = (e.target as HTMLInputElement).files?.[0];
      if (f) void this.openFile(f);
    });
    document.addEventListener("dragover", (e) => { e.preventDefault(); document.body.classList.add("dropping"); });
    document.addEventListener("dragleave", () => document.body.classList.remove("dropping"));
    document.addEventListener("drop", (e) => {
      e.preventDefault();
      document.body.classList.remove("dropping");
      const f = e.dataTransfer?.files?.[0];
      if (f) void this.openFile(f);
    });
  }

  private updateLodChoices(): void {
    const r = this.reader!.reader;
    const select = $("lod") as HTMLSelectElement;
    const depth = r.info!.depth;
    if (select.options.length !== depth + 2) {
      select.innerHTML = "";
      select.add(new Option("finest available", "-1"));
      for (let l = 0; l <= depth; l++) select.add(new Option(`level ${l} (${2 ** l}^3)`, String(l)));
    }
    select.value = String(this.lod);
  }

  private updateStatus(): void {
    const status = $("status");
    if (!this.reader) { status.textContent = this.state === "error" ? "failed" : "no file"; return; }
    const p = this.reader.progress();
    const kib = (n: number): string => (n / 1024).toFixed(1);
    const chunks = (() => {
      const s = this.currentStream();
      if (!(s instanceof CodedStream) || s.chunkCount === 0) return "";
      let loaded = 0;
      for (let k = 0; k < s.chunkCount; k++) if (s.isLoaded(k)) loaded++;
      return `, colour chunks ${loaded}/${s.chunkCount}`;
    })();
    const level = this.reader.reader.info ? `level ${this.reader.reader.info ? this.stopLevel() : 0} of ${this.reader.reader.info.depth}` : "header";
    status.textContent = `${level} (${p.levels}/${p.levelCount} level sections), ${kib(p.bytes)} of ${kib(p.fileSize)} KiB loaded${chunks}`;
    status.dataset.levels = String(p.levels);
    status.dataset.bytes = String(p.bytes);
  }

  private showInfo(): void {
    const r = this.reader!;
    $("info").textContent = describe(r);
    const select = $("stream") as HTMLSelectElement;
    select.innerHTML = "";
    for (const e of r.streamEntries()) {
      const s = r.reader.stream(e.param);
      const label = s ? `${e.param}: ${s.codec}, ${s.semantic}, ${s.channelCount} x ${s.channelType}` : `${e.param}: 0x${e.type.toString(16)}`;
      select.add(new Option(label, `${e.param}:0`));
      if (s && s.semantic === "generic" && s.channelCount === 6) select.add(new Option(`${e.param}: its normal (channels 3-5)`, `${e.param}:3`));
    }
    if (this.streamIndex >= 0) select.value = `${this.streamIndex}:${this.streamChannel}`;
    if ((r.reader.parts?.length ?? 0) > 16) $("info").textContent += "\n(the viewer draws the first 16 parts)";
  }
}

const viewer = new Viewer($("canvas") as HTMLCanvasElement);
(window as unknown as { svdagViewer: Viewer }).svdagViewer = viewer;
const params = new URLSearchParams(location.search);
const size = Number(params.get("size") ?? 0);
if (size > 0) {
  viewer.canvas.width = size;
  viewer.canvas.height = size;
}
// The initial view: ?azimuth=&elevation=&zoom= (degrees, magnification).
for (const key of ["azimuth", "elevation", "zoom"] as const) {
  const v = params.get(key);
  if (v !== null && Number.isFinite(Number(v))) viewer.initialView[key] = Number(v);
}
viewer.keepFirstFrame = params.get("keepFirstFrame") === "1";
const url = params.get("url");
if (url) {
  ($("url") as HTMLInputElement).value = url;
  void viewer.openUrl(url);
}
