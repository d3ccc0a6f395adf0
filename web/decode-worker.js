// MeshReel web player: decodes a .3ba (the thesis's legacy layout or MeshReel's v1, docs/formats.md) off the
// page's thread, splits vertices along UV seams and lays the basis and coefficients out as the GPU textures
// player.js uploads once. The v1 reader follows src/core/compression/codec_v1.cpp decision for decision (the
// range coder, the predictors and the hostile-file limits), so a file decodes here exactly as `meshreel
// decompress` decodes it.
//
// A classic worker, not a module: `meshreel export --format html` runs it from a Blob URL inside a page opened
// from disk, where a module worker could not import anything; there the two vendored decoders are prepended
// to this source, and importScripts is skipped.
'use strict';

if (typeof self.MeshoptDecoder === 'undefined' || typeof self.fzstd === 'undefined') {
  importScripts('vendor/meshoptimizer/meshopt_decoder.js', 'vendor/fzstd/fzstd.js');
}

// Texel rows of the coefficient and basis textures: WebGL2 guarantees 2048 as a texture side.
const kTextureWidth = 2048;

class DecodeError extends Error {}

function fail(name, at, what) {
  throw new DecodeError(`${name}: byte ${at}: ${what}`);
}

// ---- v1 container ----

const kMagic = [0x89, 0x33, 0x42, 0x41, 0x0d, 0x0a, 0x1a, 0x0a];
const kMaxFrames = 1 << 20, kMaxVertices = 1 << 25, kMaxComponents = 4096, kMaxTriangles = 1 << 26;
const kMaxQuant = 1 << 28;

function isV1(b) {
  if (b.length < 8) return false;
  for (let i = 0; i < 8; ++i) if (b[i] !== kMagic[i]) return false;
  return true;
}

const crcTable = (() => {
  const t = new Uint32Array(256);
  for (let i = 0; i < 256; ++i) {
    let c = i;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[i] = c >>> 0;
  }
  return t;
})();

function crc32(b) {
  let c = 0xffffffff;
  for (let i = 0; i < b.length; ++i) c = crcTable[(c ^ b[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// The zstd frame's declared content size (RFC 8878, 3.1.1.1), as ZSTD_getFrameContentSize reads it; -1 when
// the frame is malformed or does not declare it. fzstd sizes its output from this field, so it is checked
// against the section's raw size before fzstd runs.
function zstdContentSize(b) {
  if (b.length < 5 || b[0] !== 0x28 || b[1] !== 0xb5 || b[2] !== 0x2f || b[3] !== 0xfd) return -1;
  const fhd = b[4];
  if (fhd & 0x08) return -1;  // reserved bit
  const single = (fhd >> 5) & 1, fcsFlag = fhd >> 6;
  const didBytes = [0, 1, 2, 4][fhd & 3];
  const fcsBytes = [single ? 1 : 0, 2, 4, 8][fcsFlag];
  if (fcsBytes === 0) return -1;
  let p = 5 + (single ? 0 : 1) + didBytes;
  if (b.length < p + fcsBytes) return -1;
  let v = 0;
  for (let i = fcsBytes - 1; i >= 0; --i) v = v * 256 + b[p + i];
  return fcsBytes === 2 ? v + 256 : v;
}

// ---- the adaptive binary range coder and integer model (src/core/compression/entropy.h) ----

class RangeDecoder {
  constructor(bytes) {
    this.b = bytes;
    this.p = 0;
    this.range = 0xffffffff;
    this.code = 0;
    this.overrun = 0;
    for (let i = 0; i < 5; ++i) this.code = ((this.code << 8) | this.next()) >>> 0;
  }
  next() {
    if (this.p < this.b.length) return this.b[this.p++];
    ++this.overrun;
    return 0;
  }
  // `probs[i]`: an 11-bit probability of a 0, adapted with shift 5.
  decode(probs, i) {
    const p = probs[i];
    const bound = (this.range >>> 11) * p;
    let bit;
    if (this.code < bound) {
      this.range = bound;
      probs[i] = p + ((2048 - p) >> 5);
      bit = 0;
    } else {
      this.code -= bound;
      this.range -= bound;
      probs[i] = p - (p >> 5);
      bit = 1;
    }
    while (this.range < 0x1000000) {
      this.range = this.range * 256;
      this.code = ((this.code << 8) | this.next()) >>> 0;
    }
    return bit;
  }
}

const kContexts = 5, kMaxBits = 30;

// zero and sign per context, the unary length per context, the mantissa bits per length.
class IntModel {
  constructor() {
    this.zero = new Uint16Array(kContexts).fill(1024);
    this.sign = new Uint16Array(kContexts).fill(1024);
    this.unary = new Uint16Array(kContexts * (kMaxBits + 1)).fill(1024);
    this.mant = new Uint16Array((kMaxBits + 1) * (kMaxBits + 1)).fill(1024);
  }
}

function decodeInt(dec, m, ctx) {
  if (!dec.decode(m.zero, ctx)) return 0;
  const neg = dec.decode(m.sign, ctx);
  let e = 1;
  const u0 = ctx * (kMaxBits + 1);
  while (e < kMaxBits && dec.decode(m.unary, u0 + e - 1)) ++e;
  let a = 1;
  const m0 = e * (kMaxBits + 1);
  for (let b = e - 2; b >= 0; --b) a = a * 2 + dec.decode(m.mant, m0 + b);
  return neg ? -a : a;
}

function activityContext(absSum, count) {
  if (count === 0 || absSum === 0) return 0;
  if (absSum <= count) return 1;
  if (absSum <= 3 * count) return 2;
  if (absSum <= 8 * count) return 3;
  return 4;
}

// std::llround for the quotients the predictor forms (small integers over small counts): half away from 0.
function llround(x) {
  return x < 0 ? -Math.floor(-x + 0.5) : Math.floor(x + 0.5);
}

// ---- coefficient prediction order: breadth-first over the triangle adjacency, seeds in index order ----

function makeOrder(F, V) {
  const deg = new Int32Array(V + 1);
  for (let i = 0; i < F.length; i += 3) {
    for (let c = 0; c < 3; ++c) {
      ++deg[F[i + c]];
      ++deg[F[i + ((c + 1) % 3)]];
    }
  }
  const start = new Int32Array(V + 1);
  for (let v = 0; v < V; ++v) start[v + 1] = start[v] + deg[v];
  const fill = start.slice(0, V);
  const adj = new Int32Array(start[V]);
  for (let i = 0; i < F.length; i += 3) {
    for (let c = 0; c < 3; ++c) {
      const a = F[i + c], b = F[i + ((c + 1) % 3)];
      adj[fill[a]++] = b;
      adj[fill[b]++] = a;
    }
  }
  // Sorted and unique per vertex, as the encoder's adjacency lists are: the BFS visits them in that order.
  const ustart = new Int32Array(V + 1);
  let w = 0;
  for (let v = 0; v < V; ++v) {
    // Insertion sort in place: the lists are a dozen long, and a subarray per vertex costs more than this.
    const b = start[v], e = start[v + 1];
    for (let j = b + 1; j < e; ++j) {
      const x = adj[j];
      let i = j - 1;
      while (i >= b && adj[i] > x) {
        adj[i + 1] = adj[i];
        --i;
      }
      adj[i + 1] = x;
    }
    ustart[v] = w;
    for (let j = b; j < e; ++j) {
      if (j === b || adj[j] !== adj[j - 1]) adj[w++] = adj[j];
    }
  }
  ustart[V] = w;
  const order = new Int32Array(V);
  const pos = new Int32Array(V).fill(-1);
  let n = 0;
  for (let seed = 0; seed < V; ++seed) {
    if (pos[seed] >= 0) continue;
    let head = n;
    pos[seed] = n;
    order[n++] = seed;
    while (head < n) {
      const v = order[head++];
      for (let j = ustart[v]; j < ustart[v + 1]; ++j) {
        const u = adj[j];
        if (pos[u] < 0) {
          pos[u] = n;
          order[n++] = u;
        }
      }
    }
  }
  // For each position, the neighbours coded before it (CSR), and the vertex coded just before.
  const estart = new Int32Array(V + 1);
  let count = 0;
  for (let i = 0; i < V; ++i) {
    const v = order[i];
    for (let j = ustart[v]; j < ustart[v + 1]; ++j) if (pos[adj[j]] < i) ++count;
  }
  const earlier = new Int32Array(count);
  count = 0;
  for (let i = 0; i < V; ++i) {
    estart[i] = count;
    const v = order[i];
    for (let j = ustart[v]; j < ustart[v + 1]; ++j) if (pos[adj[j]] < i) earlier[count++] = adj[j];
  }
  estart[V] = count;
  return { order, estart, earlier };
}

function decodeCoefficients(bytes, o, n, V, Q) {
  const dec = new RangeDecoder(bytes);
  const models = [];
  for (let k = 0; k < Math.min(Math.max(n, 1), 64); ++k) models.push(new IntModel());
  const R = new Int32Array(V);
  const { order, estart, earlier } = o;
  for (let k = 0; k < n; ++k) {
    const m = models[Math.min(k, models.length - 1)];
    const q = Q.subarray(k * V, (k + 1) * V);
    for (let i = 0; i < V; ++i) {
      const v = order[i];
      let pred = 0, ctx = 0;
      const b = estart[i], e = estart[i + 1];
      if (e > b) {
        let sum = 0, absSum = 0;
        for (let j = b; j < e; ++j) {
          const u = earlier[j];
          sum += q[u];
          absSum += Math.abs(R[u]);
        }
        pred = llround(sum / (e - b));
        ctx = activityContext(absSum, e - b);
      } else if (i > 0) {
        const u = order[i - 1];
        pred = q[u];
        ctx = activityContext(Math.abs(R[u]), 1);
      }
      const r = decodeInt(dec, m, ctx);
      const x = pred + r;
      if (x < -kMaxQuant || x > kMaxQuant) return false;
      R[v] = r;
      q[v] = x;
    }
    if (dec.overrun > 8) return false;
  }
  return dec.overrun <= 8;
}

// B is 3F x n row-major.
function decodeBasis(bytes, F, n, B) {
  const dec = new RangeDecoder(bytes);
  const models = [];
  for (let k = 0; k < 16; ++k) models.push(new IntModel());
  const orderBit = new Uint16Array([1024]);
  for (let k = 0; k < n; ++k) {
    const second = dec.decode(orderBit, 0);
    const m = models[Math.min(Math.floor(k / 4), 15)];
    for (let c = 0; c < 3; ++c) {
      let prevR = 0;
      for (let f = 0; f < F; ++f) {
        let pred = 0;
        if (f >= 2 && second) pred = 2 * B[(3 * (f - 1) + c) * n + k] - B[(3 * (f - 2) + c) * n + k];
        else if (f >= 1) pred = B[(3 * (f - 1) + c) * n + k];
        const r = decodeInt(dec, m, activityContext(Math.abs(prevR), 1));
        const x = pred + r;
        if (x < -kMaxQuant || x > kMaxQuant) return false;
        B[(3 * f + c) * n + k] = x;
        prevR = r;
      }
    }
    if (dec.overrun > 8) return false;
  }
  return dec.overrun <= 8;
}

// Per corner of the decoded triangles: the vertex's first UV, a new UV (index relative to the next unseen
// one, value predicted from the triangle's earlier corners) or another known UV; unused UVs at the end.
function decodeUvs(bytes, Fd, V, U, uvBits, FUV, q) {
  const dec = new RangeDecoder(bytes);
  const isFirst = new Uint16Array([1024, 1024]), isNew = new Uint16Array([1024, 1024]);
  const mIndex = new IntModel(), mU = new IntModel(), mV = new IntModel(), mOther = new IntModel();
  const levels = 2 ** uvBits - 1;
  const firstUv = new Int32Array(V).fill(-1);
  const known = new Uint8Array(U);
  let nextNew = 0, lastU = 0, lastV = 0;
  const ok = (x) => x >= 0 && x <= levels;
  const T = Fd.length / 3;
  for (let t = 0; t < T; ++t) {
    for (let c = 0; c < 3; ++c) {
      const v = Fd[3 * t + c];
      const seen = firstUv[v] >= 0 ? 1 : 0;
      let uv;
      if (seen && dec.decode(isFirst, seen)) {
        uv = firstUv[v];
      } else {
        if (!seen && dec.decode(isFirst, seen)) return false;
        if (dec.decode(isNew, seen)) {
          const idx = nextNew + decodeInt(dec, mIndex, 0);
          if (idx < 0 || idx >= U || known[idx]) return false;
          uv = idx;
          let pu = lastU, pv = lastV;
          if (c > 0) {
            pu = 0;
            pv = 0;
            for (let k = 0; k < c; ++k) {
              pu += q[2 * FUV[3 * t + k]];
              pv += q[2 * FUV[3 * t + k] + 1];
            }
            pu = Math.floor((pu + (c >> 1)) / c);
            pv = Math.floor((pv + (c >> 1)) / c);
          }
          const du = decodeInt(dec, mU, 0), dv = decodeInt(dec, mV, 0);
          if (!ok(pu + du) || !ok(pv + dv)) return false;
          q[2 * uv] = pu + du;
          q[2 * uv + 1] = pv + dv;
          known[uv] = 1;
          lastU = q[2 * uv];
          lastV = q[2 * uv + 1];
          nextNew = Math.max(nextNew, idx + 1);
        } else {
          const r = decodeInt(dec, mOther, 0);
          const prev = c > 0 ? FUV[3 * t + c - 1] : t > 0 ? FUV[3 * t - 1] : 0;
          const idx = prev + r;
          if (idx < 0 || idx >= U || !known[idx]) return false;
          uv = idx;
        }
      }
      FUV[3 * t + c] = uv;
      if (!seen) firstUv[v] = uv;
    }
    if (dec.overrun > 8) return false;
  }
  for (let i = 0; i < U; ++i) {
    if (known[i]) continue;
    const du = decodeInt(dec, mU, 1), dv = decodeInt(dec, mV, 1);
    if (!ok(lastU + du) || !ok(lastV + dv)) return false;
    lastU += du;
    lastV += dv;
    q[2 * i] = lastU;
    q[2 * i + 1] = lastV;
    if (dec.overrun > 8) return false;
  }
  return dec.overrun <= 8;
}

function decodeV1(b, name) {
  const dv = new DataView(b.buffer, b.byteOffset, b.byteLength);
  if (b.length < 12) fail(name, 8, 'truncated before the version');
  const version = dv.getUint32(8, true);
  if (version !== 1) fail(name, 8, `version ${version} is not supported (this reader knows 1)`);
  const secs = new Map();
  let pos = 12, ended = false, h = null;
  while (!ended) {
    if (b.length - pos < 28) fail(name, pos, 'truncated section header');
    const tag = String.fromCharCode(b[pos], b[pos + 1], b[pos + 2], b[pos + 3]);
    const flags = dv.getUint32(pos + 4, true);
    const raw = Number(dv.getBigUint64(pos + 8, true)), stored = Number(dv.getBigUint64(pos + 16, true));
    const crc = dv.getUint32(pos + 24, true);
    const at = pos;
    pos += 28;
    if (stored > b.length - pos) {
      fail(name, at, `section '${tag}' says ${stored} bytes but ${b.length - pos} remain (truncated?)`);
    }
    const storedBytes = b.subarray(pos, pos + stored);
    if (crc32(storedBytes) !== crc) fail(name, at, `section '${tag}' fails its checksum (corrupt file)`);
    if (flags > 1) fail(name, at, `section '${tag}' has unknown flags ${flags}`);
    if (secs.has(tag)) fail(name, at, `section '${tag}' appears twice`);
    if (secs.size === 0 && tag !== 'HEAD') fail(name, at, `the first section is '${tag}', not HEAD`);
    let data;
    if (flags === 1) {
      if (zstdContentSize(storedBytes) !== raw) fail(name, at, `section '${tag}' is not a zstd frame of the declared size`);
      if (raw > 1024 * stored + (1 << 20) || raw > 2 ** 32) fail(name, at, `section '${tag}' claims an implausible inflated size ${raw}`);
      try {
        data = self.fzstd.decompress(storedBytes);
      } catch (e) {
        data = null;
      }
      if (!data || data.length !== raw) fail(name, at, `section '${tag}' does not decompress`);
    } else {
      if (raw !== stored) fail(name, at, `section '${tag}' has different raw and stored sizes but is not compressed`);
      data = storedBytes;
    }
    pos += stored;
    if (tag === 'HEAD') {
      if (data.length !== 36) fail(name, at, `header section has ${data.length} bytes, expected 36`);
      const d = new DataView(data.buffer, data.byteOffset, 36);
      h = {
        frames: d.getUint32(0, true), vertices: d.getUint32(4, true), components: d.getUint32(8, true),
        triangles: d.getUint32(12, true), uvs: d.getUint32(16, true), fps: d.getFloat64(20, true),
        unit: data[28], uvBits: data[29], hasTexture: data[30], step: d.getFloat32(32, true),
      };
      if (h.frames === 0 || h.frames > kMaxFrames) fail(name, at, `frame count ${h.frames} out of range`);
      if (h.vertices === 0 || h.vertices > kMaxVertices) fail(name, at, `vertex count ${h.vertices} out of range`);
      if (h.components > Math.min(kMaxComponents, 3 * h.frames, h.vertices)) fail(name, at, `component count ${h.components} out of range`);
      if (h.triangles > kMaxTriangles) fail(name, at, `triangle count ${h.triangles} out of range`);
      if (h.uvs > 3 * h.triangles) fail(name, at, 'more texture coordinates than triangle corners');
      if (h.unit !== 0) fail(name, at, `unknown unit code ${h.unit}`);
      if (h.uvs > 0 && (h.uvBits < 8 || h.uvBits > 16)) fail(name, at, `UV bit depth ${h.uvBits} out of range`);
      if (!(Number.isFinite(h.fps) && h.fps > 0 && h.fps <= 10000)) fail(name, at, 'frame rate out of range');
      if (!(Number.isFinite(h.step) && h.step > 0)) fail(name, at, 'coefficient step is not a positive number');
    }
    if (tag === 'END ') ended = true;
    secs.set(tag, { at, data });
  }
  if (pos !== b.length) fail(name, pos, `${b.length - pos} bytes after the END section`);
  for (const need of ['MEAN', 'BSTP', 'BASI', 'COEF', 'TRIS']) {
    if (!secs.has(need)) fail(name, pos, `missing section '${need}'`);
  }
  const F = h.frames, V = h.vertices, n = h.components, T = h.triangles, U = h.uvs;
  const meanSec = secs.get('MEAN');
  if (meanSec.data.length !== 12 * F) fail(name, meanSec.at, `mean trajectory has ${meanSec.data.length} bytes, expected ${12 * F}`);
  const mean = new Float32Array(meanSec.data.slice().buffer);
  if (!mean.every(Number.isFinite)) fail(name, meanSec.at, 'mean trajectory has NaN or infinity');
  const bstp = secs.get('BSTP');
  if (bstp.data.length !== 4 * n) fail(name, bstp.at, `basis steps have ${bstp.data.length} bytes, expected ${4 * n}`);
  const bstep = new Float32Array(bstp.data.slice().buffer);
  if (!bstep.every((s) => Number.isFinite(s) && s > 0)) fail(name, bstp.at, 'a basis step is not a positive number');
  // Every coded value costs at least ~0.02 bits in the range coder: more values than that is a lie.
  const basi = secs.get('BASI'), coef = secs.get('COEF');
  if (3 * F * n > 400 * basi.data.length + 4096) fail(name, basi.at, `basis of ${3 * F} x ${n} cannot fit in ${basi.data.length} bytes`);
  if (n * V > 400 * coef.data.length + 4096) fail(name, coef.at, `coefficients of ${n} x ${V} cannot fit in ${coef.data.length} bytes`);
  const tris = secs.get('TRIS');
  if (T > 2 * tris.data.length + 16) fail(name, tris.at, `${T} triangles cannot fit in ${tris.data.length} bytes`);
  const idx = new Uint32Array(3 * T);
  if (T > 0) {
    try {
      self.MeshoptDecoder.decodeIndexBuffer(new Uint8Array(idx.buffer), 3 * T, 4, tris.data);
    } catch (e) {
      fail(name, tris.at, 'triangle indices do not decode');
    }
  }
  for (let i = 0; i < idx.length; ++i) {
    if (idx[i] >= V) fail(name, tris.at, `triangle ${Math.floor(i / 3)} refers to vertex ${idx[i]} of ${V}`);
  }
  let FUV = null, UV = null;
  if (U > 0) {
    if (!secs.has('UVS ')) fail(name, pos, 'texture coordinates announced but their section is missing');
    const uvs = secs.get('UVS ');
    if (uvs.data.length < 16) fail(name, uvs.at, 'UV section too short');
    if (3 * T + 2 * U > 400 * uvs.data.length + 4096) fail(name, uvs.at, 'texture coordinates cannot fit the section');
    const range = new Float32Array(uvs.data.slice(0, 16).buffer);
    FUV = new Uint32Array(3 * T);
    const q = new Int32Array(2 * U);
    if (!decodeUvs(uvs.data.subarray(16), idx, V, U, h.uvBits, FUV, q)) fail(name, uvs.at, 'texture coordinate stream is corrupt');
    const levels = 2 ** h.uvBits - 1;
    // As the C++ reader computes it: (max - min) in float, the rest in double, then rounded to float.
    const du = Math.fround(range[1] - range[0]), dvv = Math.fround(range[3] - range[2]);
    UV = new Float32Array(2 * U);
    for (let i = 0; i < U; ++i) {
      UV[2 * i] = range[0] + du * (q[2 * i] / levels);
      UV[2 * i + 1] = range[2] + dvv * (q[2 * i + 1] / levels);
    }
    if (!UV.every(Number.isFinite)) fail(name, uvs.at, 'texture coordinates are not finite');
  }
  let texture = null;
  if (h.hasTexture) {
    if (!secs.has('TEXR')) fail(name, pos, 'texture announced but missing');
    texture = secs.get('TEXR').data;
  }
  const B = new Int32Array(3 * F * n);
  if (!decodeBasis(basi.data, F, n, B)) fail(name, basi.at, 'basis stream is corrupt');
  const Q = new Int32Array(n * V);
  if (!decodeCoefficients(coef.data, makeOrder(idx, V), n, V, Q)) fail(name, coef.at, 'coefficient stream is corrupt');
  // Dequantised in float as the C++ reader does: the integer rounded to float, then one float product.
  const basis = new Float32Array(3 * F * n);
  for (let r = 0; r < 3 * F; ++r) {
    for (let k = 0; k < n; ++k) basis[r * n + k] = Math.fround(B[r * n + k]) * bstep[k];
  }
  const coeffs = new Float32Array(n * V);
  for (let i = 0; i < Q.length; ++i) coeffs[i] = Math.fround(Q[i]) * h.step;
  return { format: 'v1', frames: F, vertices: V, components: n, fps: h.fps, mean, basis, coeffs, F: idx, FUV, UV, texture };
}

// ---- the thesis's legacy layout: int32/float32 little-endian, no header (legacy_3ba.cpp) ----

function decodeLegacy(b, name) {
  const dv = new DataView(b.buffer, b.byteOffset, b.byteLength);
  let pos = 0;
  const left = () => b.length - pos;
  const bad = (what) => fail(name, pos, what);
  const i32 = (what) => {
    if (left() < 4) bad(what);
    const v = dv.getInt32(pos, true);
    pos += 4;
    return v;
  };
  const floats = (count) => {
    const out = new Float32Array(b.slice(pos, pos + 4 * count).buffer);
    pos += 4 * count;
    return out;
  };
  const L = i32('file too short for the mean trajectory length');
  if (L <= 0 || L % 3 !== 0) bad(`mean trajectory length ${L} is not a positive multiple of 3`);
  if (L * 4 > left()) bad(`mean trajectory of ${L} floats does not fit the ${left()} bytes left`);
  const mean = floats(L);
  let rows = i32('truncated before the basis size'), cols = i32('truncated before the basis size');
  if (rows !== L) bad(`basis has ${rows} rows, the mean trajectory ${L}`);
  if (cols < 0 || cols > L) bad(`basis has ${cols} columns (at most ${L})`);
  if (rows * cols * 4 > left()) bad(`basis of ${rows} x ${cols} floats does not fit the ${left()} bytes left`);
  const basis = floats(rows * cols);
  const n = cols;
  rows = i32('truncated before the coefficient size');
  cols = i32('truncated before the coefficient size');
  if (rows !== n) bad(`coefficients have ${rows} rows, the basis ${n} columns`);
  if (cols <= 0) bad(`coefficients have ${cols} columns (vertices)`);
  if (rows * cols * 4 > left()) bad(`coefficients of ${rows} x ${cols} floats do not fit the ${left()} bytes left`);
  const coeffs = floats(rows * cols);
  if (!mean.every(Number.isFinite) || !basis.every(Number.isFinite) || !coeffs.every(Number.isFinite)) {
    throw new DecodeError(`${name}: the matrices contain NaN or infinity`);
  }
  const V = cols;
  const T = i32('truncated before the triangle count');
  if (T < 0 || T * 24 > left()) bad(`${T} triangles do not fit the ${left()} bytes left`);
  const cornerPos = pos;
  const corners = new Int32Array(b.slice(pos, pos + 24 * T).buffer);
  pos += 24 * T;
  const U = i32('truncated before the texture-coordinate count');
  if (U < 0 || U * 8 !== left()) bad(`${U} texture coordinates (${Math.max(U, 0) * 8} bytes) but ${left()} bytes are left`);
  const F = new Uint32Array(3 * T);
  const FUV = U > 0 ? new Uint32Array(3 * T) : null;
  for (let i = 0; i < 3 * T; ++i) {
    const v = corners[2 * i], t = corners[2 * i + 1];
    const at = `${name}: byte ${cornerPos + 8 * i}: triangle ${Math.floor(i / 3)}`;
    if (v < 0 || v >= V) throw new DecodeError(`${at} refers to vertex ${v} of ${V}`);
    if (U > 0 && (t < 0 || t >= U)) throw new DecodeError(`${at} refers to texture coordinate ${t} of ${U}`);
    F[i] = v;
    if (FUV) FUV[i] = t;
  }
  const UV = U > 0 ? floats(2 * U) : null;
  return { format: 'legacy', frames: L / 3, vertices: V, components: n, fps: 30, mean, basis, coeffs, F, FUV, UV, texture: null };
}

function decode3ba(bytes, name) {
  return isV1(bytes) ? decodeV1(bytes, name) : decodeLegacy(bytes, name);
}

// ---- what the page needs besides the decoded file ----

// The desktop's reconstruct_vertex order of operations (mean, then the components in order, in float), so
// this CPU path and the GPU's agree to rounding.
function reconstructFrame(a, f, out) {
  const { vertices: V, components: n, mean, basis, coeffs } = a;
  for (let v = 0; v < V; ++v) {
    let x = mean[3 * f], y = mean[3 * f + 1], z = mean[3 * f + 2];
    for (let k = 0; k < n; ++k) {
      const c = coeffs[k * V + v];
      x = Math.fround(x + Math.fround(c * basis[(3 * f) * n + k]));
      y = Math.fround(y + Math.fround(c * basis[(3 * f + 1) * n + k]));
      z = Math.fround(z + Math.fround(c * basis[(3 * f + 2) * n + k]));
    }
    out[3 * v] = x;
    out[3 * v + 1] = y;
    out[3 * v + 2] = z;
  }
  return out;
}

// One GPU vertex per distinct (vertex, texture coordinate) pair: photogrammetry textures are cut along seams
// the geometry does not have. `source` maps each GPU vertex back to its mesh vertex for the shader.
function splitSeams(a) {
  const T = a.F.length / 3;
  if (!a.FUV) {
    const source = new Int32Array(a.vertices);
    for (let v = 0; v < a.vertices; ++v) source[v] = v;
    return { source, uv: null, indices: a.F };
  }
  const U = a.UV.length / 2;
  const firstUv = new Int32Array(a.vertices).fill(-1), firstSplit = new Int32Array(a.vertices);
  const more = new Map();  // v * U + uv -> split vertex, for the rarer second, third ... UV of a vertex
  const source = [], uv = [];
  const indices = new Uint32Array(3 * T);
  for (let i = 0; i < 3 * T; ++i) {
    const v = a.F[i], t = a.FUV[i];
    let s;
    if (firstUv[v] < 0) {
      firstUv[v] = t;
      s = firstSplit[v] = source.length;
      source.push(v);
      uv.push(a.UV[2 * t], a.UV[2 * t + 1]);
    } else if (firstUv[v] === t) {
      s = firstSplit[v];
    } else {
      const key = v * U + t;
      s = more.get(key);
      if (s === undefined) {
        s = source.length;
        more.set(key, s);
        source.push(v);
        uv.push(a.UV[2 * t], a.UV[2 * t + 1]);
      }
    }
    indices[i] = s;
  }
  return { source: Int32Array.from(source), uv: Float32Array.from(uv), indices };
}

// Wireframe: each mesh edge once (by mesh vertex, so a seam does not draw twice), as a pair of split vertices.
// Bucketed by the edge's smaller mesh vertex, then deduplicated within each short bucket: no hash set.
function edges(indices, source, V) {
  const corners = indices.length;
  const count = new Int32Array(V + 1);
  for (let i = 0; i < corners; ++i) {
    const c = i % 3, j = c === 2 ? i - 2 : i + 1;
    ++count[Math.min(source[indices[i]], source[indices[j]]) + 1];
  }
  for (let v = 0; v < V; ++v) count[v + 1] += count[v];
  const fill = count.slice(0, V), other = new Int32Array(corners), corner = new Int32Array(corners);
  for (let i = 0; i < corners; ++i) {
    const j = i % 3 === 2 ? i - 2 : i + 1;
    const a = source[indices[i]], b = source[indices[j]];
    const k = fill[Math.min(a, b)]++;
    other[k] = Math.max(a, b);
    corner[k] = i;
  }
  const out = new Uint32Array(2 * corners);
  let n = 0;
  for (let v = 0; v < V; ++v) {
    for (let k = count[v]; k < count[v + 1]; ++k) {
      let dup = false;
      for (let m = count[v]; m < k && !dup; ++m) dup = other[m] === other[k];
      if (dup) continue;
      const i = corner[k];
      out[n++] = indices[i];
      out[n++] = indices[i % 3 === 2 ? i - 2 : i + 1];
    }
  }
  return out.slice(0, n);
}

// Frame-all frames the whole take, not the current frame: the camera must not jump when playback starts.
// Up to 8 evenly spaced frames bound it well at a fraction of a full decode; in double, from the vertex-major
// layout (a bound needs no float-exact sums).
function animationBounds(a, layout) {
  const { vertices: V, components: n, frames: F, mean } = a;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const C = layout.coeffs, B = layout.basis;
  const samples = Math.min(F, 8);
  const b = new Float64Array(3 * n);
  for (let s = 0; s < samples; ++s) {
    const f = samples > 1 ? Math.round((s * (F - 1)) / (samples - 1)) : 0;
    for (let k = 0; k < n; ++k) for (let c = 0; c < 3; ++c) b[3 * k + c] = B[(f * n + k) * 4 + c];
    for (let v = 0; v < V; ++v) {
      let x = mean[3 * f], y = mean[3 * f + 1], z = mean[3 * f + 2];
      for (let k = 0, i = v * n; k < n; ++k, ++i) {
        const w = C[i];
        x += w * b[3 * k];
        y += w * b[3 * k + 1];
        z += w * b[3 * k + 2];
      }
      if (x < lo[0]) lo[0] = x;
      if (x > hi[0]) hi[0] = x;
      if (y < lo[1]) lo[1] = y;
      if (y > hi[1]) hi[1] = y;
      if (z < lo[2]) lo[2] = z;
      if (z > hi[2]) hi[2] = z;
    }
  }
  return { min: lo, max: hi };
}

// The shader's inputs, laid out once: coefficients vertex-major (texel v * n + k: one vertex reads n
// neighbouring texels), the basis as RGBA texels f * n + k (xyz of component k at frame f).
function gpuLayout(a) {
  const { vertices: V, components: n, frames: F } = a;
  const rows = (count) => Math.max(1, Math.ceil(count / kTextureWidth));
  const coeffs = new Float32Array(rows(V * n) * kTextureWidth);
  for (let k = 0; k < n; ++k) {
    for (let v = 0; v < V; ++v) coeffs[v * n + k] = a.coeffs[k * V + v];
  }
  const basis = new Float32Array(rows(F * n) * kTextureWidth * 4);
  for (let f = 0; f < F; ++f) {
    for (let k = 0; k < n; ++k) {
      for (let c = 0; c < 3; ++c) basis[(f * n + k) * 4 + c] = a.basis[(3 * f + c) * n + k];
    }
  }
  return { width: kTextureWidth, coeffs, coeffRows: rows(V * n), basis, basisRows: rows(F * n) };
}

function imageType(b) {
  if (b.length > 8 && b[0] === 0x89 && b[1] === 0x50 && b[2] === 0x4e && b[3] === 0x47) return 'image/png';
  if (b.length > 3 && b[0] === 0xff && b[1] === 0xd8 && b[2] === 0xff) return 'image/jpeg';
  return null;
}

async function decodeTexture(bytes) {
  const type = imageType(bytes);
  if (!type) return { image: null, warning: 'the embedded texture is neither PNG nor JPEG' };
  try {
    // Colours as stored: the shader shows the texture, not a colour-managed rendition of it.
    const image = await createImageBitmap(new Blob([bytes], { type }), { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
    return { image, warning: null };
  } catch (e) {
    return { image: null, warning: 'the texture does not decode as an image' };
  }
}

function base64Bytes(s) {
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out;
}

async function handle(msg) {
  await self.MeshoptDecoder.ready;
  const t0 = performance.now();
  const bytes = msg.base64 !== undefined ? base64Bytes(msg.base64) : new Uint8Array(msg.bytes);
  const t1 = performance.now();
  const a = decode3ba(bytes, msg.name);
  const t2 = performance.now();
  const split = splitSeams(a);
  const lines = edges(split.indices, split.source, a.vertices);
  const layout = gpuLayout(a);
  const bounds = animationBounds(a, layout);
  let dump = null, dumpFrame = null;
  if (msg.dumpFrame !== null && msg.dumpFrame !== undefined) {
    dumpFrame = Math.min(Math.max(0, msg.dumpFrame | 0), a.frames - 1);
    dump = reconstructFrame(a, dumpFrame, new Float32Array(3 * a.vertices));
  }
  let textureBytes = msg.textureBase64 ? base64Bytes(msg.textureBase64) : msg.textureBytes ? new Uint8Array(msg.textureBytes) : a.texture;
  const tex = textureBytes ? await decodeTexture(textureBytes) : { image: null, warning: null };
  const t3 = performance.now();
  const result = {
    ok: true,
    name: msg.name,
    format: a.format,
    fileBytes: bytes.length,
    frames: a.frames,
    vertices: a.vertices,
    components: a.components,
    triangles: a.F.length / 3,
    fps: a.fps,
    mean: a.mean,
    layout,
    source: split.source,
    uv: split.uv,
    indices: split.indices,
    lines,
    bounds,
    dump,
    dumpFrame,
    texture: tex.image,
    textureWarning: tex.warning,
    timings: { base64Ms: t1 - t0, decodeMs: t2 - t1, prepareMs: t3 - t2 },
  };
  const transfer = [a.mean.buffer, layout.coeffs.buffer, layout.basis.buffer, split.source.buffer, split.indices.buffer, lines.buffer];
  if (split.uv) transfer.push(split.uv.buffer);
  if (dump) transfer.push(dump.buffer);
  if (tex.image) transfer.push(tex.image);
  return { result, transfer: [...new Set(transfer)] };
}

self.onmessage = async (e) => {
  try {
    const { result, transfer } = await handle(e.data);
    self.postMessage(result, transfer);
  } catch (err) {
    // A decoder's own exception (a RangeError from a lying size, say) still names the file.
    const message = err instanceof DecodeError ? err.message : `${e.data.name}: cannot be decoded (${err && err.message ? err.message : err})`;
    self.postMessage({ ok: false, message });
  }
};
