// MeshReel web player: plays a .3ba (legacy or v1) with WebGL2. decode-worker.js decodes the file off this
// thread; here the basis and coefficients are uploaded once as float textures and the vertex shader sums the
// components for the current frame (as the desktop's shaders/surface.vert does), so a frame change costs one
// uniform and a draw. Normals come from screen-space derivatives, as in the desktop's GPU playback: nothing
// per frame on the CPU, and exact for whatever the shader reconstructed.
//
// One module with no imports: `meshreel export --format html` inlines it into a page that opens from disk,
// where a module could not import a sibling file. docs/web.md lists the URL and hash parameters.

// ---- 4x4 column-major matrices, only what the orbit camera needs ----

function perspective(fovyRad, aspect, near, far) {
  const f = 1 / Math.tan(fovyRad / 2), nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}

function lookAt(eye, target, up) {
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => {
    const l = Math.hypot(a[0], a[1], a[2]) || 1;
    return [a[0] / l, a[1] / l, a[2] / l];
  };
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const z = norm(sub(eye, target)), x = norm(cross(up, z)), y = cross(z, x);
  return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
}

// ---- the orbit camera: yaw and pitch about a target, y up, looking down -z at yaw = pitch = 0 ----

class OrbitCamera {
  constructor() {
    this.target = [0, 0, 0];
    this.distance = 1;
    this.radius = 1;
    this.yaw = 0;
    this.pitch = 0;
    this.fovy = (35 * Math.PI) / 180;
  }
  frameAll(bounds) {
    const c = [0, 1, 2].map((i) => 0.5 * (bounds.min[i] + bounds.max[i]));
    const r = 0.5 * Math.hypot(bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1], bounds.max[2] - bounds.min[2]);
    this.target = c;
    this.radius = r > 0 && Number.isFinite(r) ? r : 1;
    this.distance = (1.1 * this.radius) / Math.sin(this.fovy / 2);
    this.yaw = 0;
    this.pitch = 0;
  }
  eye() {
    const cp = Math.cos(this.pitch);
    return [
      this.target[0] + this.distance * cp * Math.sin(this.yaw),
      this.target[1] + this.distance * Math.sin(this.pitch),
      this.target[2] + this.distance * cp * Math.cos(this.yaw),
    ];
  }
  orbit(dxPixels, dyPixels) {
    this.yaw -= dxPixels * 0.008;
    // Short of the poles, where the up vector would flip.
    this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + dyPixels * 0.008));
  }
  // Drags the target with the pointer: one pixel moves the plane through the target by one pixel.
  pan(dxPixels, dyPixels, viewportHeight) {
    const perPixel = (2 * this.distance * Math.tan(this.fovy / 2)) / Math.max(1, viewportHeight);
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw), cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const right = [cy, 0, -sy], up = [-sy * sp, cp, -cy * sp];
    for (let i = 0; i < 3; ++i) this.target[i] += perPixel * (-dxPixels * right[i] + dyPixels * up[i]);
  }
  zoom(factor) {
    this.distance = Math.max(this.radius * 0.05, Math.min(this.radius * 50, this.distance * factor));
  }
  matrices(aspect) {
    const near = Math.max(this.distance - 2 * this.radius, this.distance * 0.01);
    const far = this.distance + 4 * this.radius;
    return { modelView: lookAt(this.eye(), this.target, [0, 1, 0]), projection: perspective(this.fovy, aspect, near, far) };
  }
}

// ---- shaders ----

const kVertexShader = `#version 300 es
precision highp float;
precision highp int;
// GPU playback of the trajectory PCA: position = m[3f..3f+2] + sum_k C[k, v] * EVn[3f..3f+2, k].
// Coefficients: R32F texel v * n + k; basis: RGBA32F texel f * n + k (xyz); rows of u_width texels.
in int a_source;  // the mesh vertex this (seam-split) GPU vertex comes from
in vec2 a_uv;
uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform int u_width;
uniform int u_components;
uniform int u_frame;
uniform vec3 u_mean;
uniform highp sampler2D u_coefficients;
uniform highp sampler2D u_basis;
out vec3 v_position_view;
out vec2 v_uv;
out vec3 v_position_model;  // read back by transform feedback for #dump

ivec2 texel(int i) { return ivec2(i % u_width, i / u_width); }

void main() {
  vec3 position = u_mean;
  int c0 = a_source * u_components;
  int b0 = u_frame * u_components;
  for (int k = 0; k < u_components; ++k) {
    position += texelFetch(u_coefficients, texel(c0 + k), 0).r * texelFetch(u_basis, texel(b0 + k), 0).xyz;
  }
  v_position_model = position;
  vec4 p = u_model_view * vec4(position, 1.0);
  v_position_view = p.xyz;
  v_uv = a_uv;
  gl_Position = u_projection * p;
}`;

const kFragmentShader = `#version 300 es
precision highp float;
in vec3 v_position_view;
in vec2 v_uv;
uniform int u_mode;  // 0 base colour, 1 texture, 2 flat colour (wireframe)
uniform vec3 u_base_color;
uniform vec4 u_flat_color;
uniform sampler2D u_texture;
out vec4 frag_color;

// The desktop's light rig (shaders/surface.frag): key above-left of the camera, a weaker fill, a sky/ground
// ambient and a soft highlight.
vec3 shade(vec3 albedo, vec3 n, vec3 view_dir) {
  vec3 key = normalize(vec3(-0.35, 0.45, 0.85));
  vec3 fill = normalize(vec3(0.6, -0.1, 0.8));
  float diffuse = 0.62 * max(dot(n, key), 0.0) + 0.22 * max(dot(n, fill), 0.0);
  vec3 ambient = mix(vec3(0.08, 0.08, 0.09), vec3(0.20, 0.21, 0.24), 0.5 + 0.5 * n.y);
  float spec = 0.10 * pow(max(dot(n, normalize(key + view_dir)), 0.0), 40.0);
  return albedo * (ambient + diffuse) + vec3(spec);
}

void main() {
  if (u_mode == 2) {
    frag_color = u_flat_color;
    return;
  }
  // OBJ and MeshReel put v = 0 at the bottom of the image; the texture holds the top row first.
  vec3 albedo = u_mode == 1 ? texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb : u_base_color;
  vec3 view_dir = normalize(-v_position_view);
  // The face's normal from the slope of the reconstructed position: no per-vertex normals to update.
  vec3 n = normalize(cross(dFdx(v_position_view), dFdy(v_position_view)));
  // Two-sided: scans are open surfaces and their inside shows.
  if (dot(n, view_dir) < 0.0) n = -n;
  frag_color = vec4(shade(albedo, n, view_dir), 1.0);
}`;

// ---- the renderer: everything WebGL ----

class Renderer {
  constructor(canvas) {
    const gl = canvas.getContext('webgl2', { antialias: true });
    if (!gl) throw new Error('this browser has no WebGL2 (try a current Chrome, Firefox or Safari, or enable hardware acceleration)');
    this.gl = gl;
    this.canvas = canvas;
    this.program = this.link();
    this.u = {};
    for (const name of ['u_model_view', 'u_projection', 'u_width', 'u_components', 'u_frame', 'u_mean', 'u_coefficients', 'u_basis', 'u_mode', 'u_base_color', 'u_flat_color', 'u_texture']) {
      this.u[name] = gl.getUniformLocation(this.program, name);
    }
    this.anim = null;
  }

  link() {
    const gl = this.gl;
    const compile = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error('shader: ' + gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, compile(gl.VERTEX_SHADER, kVertexShader));
    gl.attachShader(p, compile(gl.FRAGMENT_SHADER, kFragmentShader));
    gl.bindAttribLocation(p, 0, 'a_source');
    gl.bindAttribLocation(p, 1, 'a_uv');
    gl.transformFeedbackVaryings(p, ['v_position_model'], gl.SEPARATE_ATTRIBS);
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error('shader link: ' + gl.getProgramInfoLog(p));
    return p;
  }

  // `d`: what decode-worker.js posts. Everything the animation needs goes to the GPU here, once.
  upload(d) {
    const gl = this.gl;
    const max = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    if (d.layout.coeffRows > max || d.layout.basisRows > max) {
      throw new Error(`the animation needs ${Math.max(d.layout.coeffRows, d.layout.basisRows)} texture rows, this GPU allows ${max}`);
    }
    const floatTexture = (unit, format, type, data, rows) => {
      const t = gl.createTexture();
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, t);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      gl.texImage2D(gl.TEXTURE_2D, 0, format, d.layout.width, rows, 0, type, gl.FLOAT, data);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      return t;
    };
    const coeffs = floatTexture(1, gl.R32F, gl.RED, d.layout.coeffs, d.layout.coeffRows);
    const basis = floatTexture(2, gl.RGBA32F, gl.RGBA, d.layout.basis, d.layout.basisRows);
    let image = null;
    if (d.texture) {
      image = gl.createTexture();
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, image);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, d.texture);
      gl.generateMipmap(gl.TEXTURE_2D);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
      d.texture.close();
    }
    const buffer = (target, data) => {
      const b = gl.createBuffer();
      gl.bindBuffer(target, b);
      gl.bufferData(target, data, gl.STATIC_DRAW);
      return b;
    };
    const sourceBuf = buffer(gl.ARRAY_BUFFER, d.source);
    const uvBuf = d.uv ? buffer(gl.ARRAY_BUFFER, d.uv) : null;
    const vao = (elements) => {
      const v = gl.createVertexArray();
      gl.bindVertexArray(v);
      gl.bindBuffer(gl.ARRAY_BUFFER, sourceBuf);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribIPointer(0, 1, gl.INT, 0, 0);
      if (uvBuf) {
        gl.bindBuffer(gl.ARRAY_BUFFER, uvBuf);
        gl.enableVertexAttribArray(1);
        gl.vertexAttribPointer(1, 2, gl.FLOAT, false, 0, 0);
      }
      buffer(gl.ELEMENT_ARRAY_BUFFER, elements);
      gl.bindVertexArray(null);
      return v;
    };
    this.anim = {
      frames: d.frames, vertices: d.vertices, components: d.components, mean: d.mean, width: d.layout.width,
      coeffs, basis, image, triangles: vao(d.indices), triangleCount: d.indices.length, lines: vao(d.lines), lineCount: d.lines.length,
    };
  }

  setFrameUniforms(frame) {
    const gl = this.gl, a = this.anim;
    gl.useProgram(this.program);
    gl.uniform1i(this.u.u_width, a.width);
    gl.uniform1i(this.u.u_components, a.components);
    gl.uniform1i(this.u.u_frame, frame);
    gl.uniform3f(this.u.u_mean, a.mean[3 * frame], a.mean[3 * frame + 1], a.mean[3 * frame + 2]);
    gl.uniform1i(this.u.u_coefficients, 1);
    gl.uniform1i(this.u.u_basis, 2);
    gl.uniform1i(this.u.u_texture, 0);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, a.coeffs);
    gl.activeTexture(gl.TEXTURE2);
    gl.bindTexture(gl.TEXTURE_2D, a.basis);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, a.image);
  }

  draw(frame, camera, options) {
    const gl = this.gl, a = this.anim;
    const w = this.canvas.width, h = this.canvas.height;
    gl.viewport(0, 0, w, h);
    gl.clearColor(0.13, 0.14, 0.16, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    if (!a) return;
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LEQUAL);
    this.setFrameUniforms(frame);
    const m = camera.matrices(w / Math.max(1, h));
    gl.uniformMatrix4fv(this.u.u_model_view, false, m.modelView);
    gl.uniformMatrix4fv(this.u.u_projection, false, m.projection);
    gl.uniform1i(this.u.u_mode, options.texture && a.image ? 1 : 0);
    gl.uniform3f(this.u.u_base_color, 0.78, 0.72, 0.68);
    // Lines drawn over the surface must win the depth test against the triangles they bound.
    gl.enable(gl.POLYGON_OFFSET_FILL);
    gl.polygonOffset(1, 1);
    gl.bindVertexArray(a.triangles);
    gl.drawElements(gl.TRIANGLES, a.triangleCount, gl.UNSIGNED_INT, 0);
    gl.disable(gl.POLYGON_OFFSET_FILL);
    if (options.wireframe) {
      gl.uniform1i(this.u.u_mode, 2);
      gl.uniform4f(this.u.u_flat_color, 0.05, 0.05, 0.06, 1);
      gl.bindVertexArray(a.lines);
      gl.drawElements(gl.LINES, a.lineCount, gl.UNSIGNED_INT, 0);
    }
    gl.bindVertexArray(null);
  }

  // Frame `frame`'s positions as the vertex shader computes them, one per mesh vertex (not per seam-split
  // vertex), read back with transform feedback: the dump checks the shader, not a copy of its arithmetic.
  positions(frame) {
    const gl = this.gl, a = this.anim;
    const V = a.vertices;
    const ids = new Int32Array(V);
    for (let v = 0; v < V; ++v) ids[v] = v;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const idBuf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, idBuf);
    gl.bufferData(gl.ARRAY_BUFFER, ids, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribIPointer(0, 1, gl.INT, 0, 0);
    gl.disableVertexAttribArray(1);
    const out = gl.createBuffer();
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
    gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, 12 * V, gl.STREAM_READ);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, null);
    this.setFrameUniforms(frame);
    const tf = gl.createTransformFeedback();
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, tf);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, out);
    gl.enable(gl.RASTERIZER_DISCARD);
    gl.beginTransformFeedback(gl.POINTS);
    gl.drawArrays(gl.POINTS, 0, V);
    gl.endTransformFeedback();
    gl.disable(gl.RASTERIZER_DISCARD);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, null);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
    const result = new Float32Array(3 * V);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
    gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, result);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, null);
    gl.bindVertexArray(null);
    gl.deleteTransformFeedback(tf);
    gl.deleteBuffer(out);
    gl.deleteBuffer(idBuf);
    gl.deleteVertexArray(vao);
    return result;
  }
}

// ---- where the file comes from ----

function base64Element(id) {
  const el = document.getElementById(id);
  return el ? { name: el.dataset.name || id, base64: el.textContent.replace(/\s+/g, '') } : null;
}

function createWorker() {
  // The self-contained export carries the worker (and its decoders) inline, base64 so that no byte of it
  // can end the <script> element it sits in.
  const inline = base64Element('meshreel-worker-src');
  if (inline) {
    const bin = atob(inline.base64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
    return new Worker(URL.createObjectURL(new Blob([bytes], { type: 'text/javascript' })));
  }
  return new Worker(new URL('decode-worker.js', import.meta.url));
}

function fromDisk() {
  return location.protocol === 'file:';
}

const kDiskHint = ' This page was opened from disk, where browsers refuse to load other files: serve the folder ' +
  '(python3 -m http.server, then http://localhost:8000/), drop the .3ba onto a served page, or export one ' +
  'self-contained page with meshreel export ANIM.3ba --format html --out take.html.';

async function fetchBytes(url) {
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    throw new Error(`${url}: cannot be fetched (${e.message}).` + (fromDisk() ? kDiskHint : ''));
  }
  if (!response.ok) throw new Error(`${url}: the server answered ${response.status} ${response.statusText}`);
  return response.arrayBuffer();
}

function hashParams() {
  const p = new URLSearchParams(location.hash.replace(/^#/, ''));
  const int = (k) => (p.has(k) && /^-?\d+$/.test(p.get(k)) ? parseInt(p.get(k), 10) : null);
  const flag = (k) => (p.has(k) ? p.get(k) !== '0' && p.get(k) !== 'false' : null);
  return { frame: int('frame'), dump: int('dump'), texture: flag('texture'), wireframe: flag('wireframe') };
}

// ---- the page ----

class Player {
  constructor() {
    this.el = (id) => document.getElementById(id);
    this.canvas = this.el('meshreel-canvas');
    this.camera = new OrbitCamera();
    this.renderer = null;
    this.info = null;  // what the worker posted, minus the big arrays
    this.bounds = null;  // of the whole take (decode-worker.js animationBounds)
    this.frame = 0;
    this.time = 0;  // seconds into the take, while playing
    this.playing = false;
    this.speed = 1;
    this.loop = true;
    this.options = { texture: true, wireframe: false };
    this.dirty = true;
    this.lastTick = null;
    this.pointers = new Map();
    window.meshreel = { state: 'loading', timings: {}, player: this };
    this.setState('loading');
  }

  setState(state) {
    document.documentElement.dataset.meshreelState = state;
    window.meshreel.state = state;
  }

  showError(message) {
    const box = this.el('meshreel-error');
    box.textContent = 'Cannot play: ' + message;
    box.hidden = false;
    this.el('meshreel-drop').hidden = true;
    this.setState('error');
  }

  status(text) {
    this.el('meshreel-status').textContent = text;
  }

  start() {
    this.bindUi();
    try {
      this.renderer = new Renderer(this.canvas);
    } catch (e) {
      this.showError(e.message);
      return;
    }
    window.addEventListener('hashchange', () => this.applyHash());
    const query = new URLSearchParams(location.search);
    const meta = (name) => document.querySelector(`meta[name="${name}"]`)?.content || null;
    const inline = base64Element('meshreel-file');
    const src = query.get('src') || meta('meshreel-src');
    const texture = base64Element('meshreel-texture');
    const textureUrl = query.get('texture') || meta('meshreel-texture');
    if (inline) {
      this.load({ name: inline.name, base64: inline.base64, textureBase64: texture ? texture.base64 : null });
    } else if (src) {
      this.loadUrl(src, textureUrl);
    } else {
      this.el('meshreel-drop').hidden = false;
      this.status('Drop a .3ba file here, or open this page with ?src=ANIM.3ba');
      this.setState('idle');
    }
    requestAnimationFrame((t) => this.tick(t));
  }

  async loadUrl(src, textureUrl) {
    try {
      this.status(`Loading ${src} ...`);
      const bytes = await fetchBytes(src);
      const textureBytes = textureUrl ? await fetchBytes(textureUrl) : null;
      this.load({ name: src.split('/').pop(), bytes, textureBytes }, [bytes].concat(textureBytes ? [textureBytes] : []));
    } catch (e) {
      this.showError(e.message);
    }
  }

  load(message, transfer = []) {
    this.setState('loading');
    this.el('meshreel-error').hidden = true;
    this.status(`Decoding ${message.name} ...`);
    let worker;
    try {
      worker = createWorker();
    } catch (e) {
      this.showError(`the decoder cannot start (${e.message}).` + (fromDisk() ? kDiskHint : ''));
      return;
    }
    const started = performance.now();
    worker.onerror = (e) => {
      this.showError(`the decoder failed to load (${e.message || 'script error'}).` + (fromDisk() ? kDiskHint : ''));
      worker.terminate();
    };
    worker.onmessage = (e) => {
      worker.terminate();
      const d = e.data;
      if (!d.ok) {
        this.showError(d.message);
        return;
      }
      const received = performance.now();
      try {
        this.renderer.upload(d);
      } catch (err) {
        this.showError(`${d.name}: ${err.message}`);
        return;
      }
      window.meshreel.timings = Object.assign({ workerRoundTripMs: received - started, uploadMs: performance.now() - received }, d.timings);
      this.info = { name: d.name, format: d.format, frames: d.frames, vertices: d.vertices, components: d.components,
        triangles: d.triangles, fps: d.fps, fileBytes: d.fileBytes, splitVertices: d.source.length, hasTexture: !!d.texture };
      window.meshreel.info = this.info;
      this.cpuDump = d.dump ? { frame: d.dumpFrame, positions: d.dump } : null;
      this.bounds = d.bounds;
      this.camera.frameAll(d.bounds);
      this.el('meshreel-scrub').max = String(d.frames - 1);
      this.el('meshreel-texture-toggle').disabled = !d.texture;
      this.showInfo(d.textureWarning);
      this.el('meshreel-drop').hidden = true;
      this.setState('ready');
      this.applyHash();
      this.dirty = true;
    };
    worker.postMessage(Object.assign({ dumpFrame: hashParams().dump }, message), transfer);
  }

  showInfo(warning) {
    const i = this.info, t = window.meshreel.timings;
    const kb = (i.fileBytes / 1024).toFixed(i.fileBytes < 10240 ? 1 : 0);
    this.status(`${i.name}: ${i.format === 'v1' ? '.3ba v1' : 'legacy .3ba'}, ${i.frames} frames at ${i.fps} fps, ` +
      `${i.vertices} vertices (${i.splitVertices} after the seam split), ${i.triangles} triangles, ${i.components} components, ` +
      `${kb} KiB; decoded in ${t.decodeMs.toFixed(0)} ms` + (warning ? `; ${warning}` : ''));
  }

  applyHash() {
    if (!this.info) return;
    const h = hashParams();
    if (h.texture !== null) this.options.texture = h.texture;
    if (h.wireframe !== null) this.options.wireframe = h.wireframe;
    const at = h.dump !== null ? h.dump : h.frame;
    if (at !== null) {
      this.playing = false;
      this.setFrame(at);
    }
    if (h.dump !== null) this.writeDump(this.frame);
    this.syncUi();
  }

  writeDump(frame) {
    const pre = this.el('meshreel-dump');
    const gpu = this.renderer.positions(frame);
    // The worker's CPU reconstruction beside it (of the frame asked for at load): a shader that drifted from
    // the decoder would show here.
    if (this.cpuDump && this.cpuDump.frame === frame) {
      let maxDiff = 0;
      for (let i = 0; i < gpu.length; ++i) maxDiff = Math.max(maxDiff, Math.abs(gpu[i] - this.cpuDump.positions[i]));
      pre.dataset.cpuMaxDiff = String(maxDiff);
    } else {
      delete pre.dataset.cpuMaxDiff;
    }
    pre.dataset.frame = String(frame);
    pre.dataset.source = 'gpu';
    pre.textContent = JSON.stringify(Array.from(gpu));
  }

  setFrame(f) {
    const F = this.info.frames;
    this.frame = Math.max(0, Math.min(F - 1, f | 0));
    this.time = this.frame / this.info.fps;
    this.dirty = true;
  }

  syncUi() {
    if (!this.info) return;
    this.el('meshreel-play').textContent = this.playing ? 'Pause' : 'Play';
    this.el('meshreel-scrub').value = String(this.frame);
    this.el('meshreel-counter').textContent = `${this.frame} / ${this.info.frames - 1}`;
    this.el('meshreel-texture-toggle').checked = this.options.texture && this.info.hasTexture;
    this.el('meshreel-wireframe-toggle').checked = this.options.wireframe;
    this.el('meshreel-loop').checked = this.loop;
  }

  togglePlay() {
    if (!this.info) return;
    if (!this.playing && !this.loop && this.frame >= this.info.frames - 1) this.setFrame(0);
    this.playing = !this.playing;
    this.lastTick = null;
    this.syncUi();
  }

  tick(now) {
    if (this.playing && this.info) {
      if (this.lastTick !== null) {
        this.time += ((now - this.lastTick) / 1000) * this.speed;
        let f = Math.floor(this.time * this.info.fps);
        if (f >= this.info.frames) {
          if (this.loop) {
            this.time %= this.info.frames / this.info.fps;
            f = Math.floor(this.time * this.info.fps) % this.info.frames;
          } else {
            f = this.info.frames - 1;
            this.playing = false;
          }
        }
        if (f !== this.frame) {
          this.frame = f;
          this.dirty = true;
        }
        this.syncUi();
      }
      this.lastTick = now;
    }
    this.resize();
    if (this.dirty && this.renderer) {
      this.renderer.draw(this.frame, this.camera, this.options);
      this.dirty = false;
      if (this.info) {
        // Milliseconds since the page's navigation started: what a viewer waits for the first picture.
        if (window.meshreel.timings.firstFrameMs === undefined) window.meshreel.timings.firstFrameMs = performance.now();
        document.documentElement.dataset.meshreelDrawnFrame = String(this.frame);
      }
    }
    requestAnimationFrame((t) => this.tick(t));
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr)), h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
      this.dirty = true;
    }
  }

  bindUi() {
    const el = this.el;
    el('meshreel-play').addEventListener('click', () => this.togglePlay());
    el('meshreel-scrub').addEventListener('input', (e) => {
      if (!this.info) return;
      this.playing = false;
      this.setFrame(parseInt(e.target.value, 10));
      this.syncUi();
    });
    el('meshreel-speed').addEventListener('change', (e) => {
      this.speed = parseFloat(e.target.value) || 1;
    });
    el('meshreel-loop').addEventListener('change', (e) => {
      this.loop = e.target.checked;
    });
    el('meshreel-texture-toggle').addEventListener('change', (e) => {
      this.options.texture = e.target.checked;
      this.dirty = true;
    });
    el('meshreel-wireframe-toggle').addEventListener('change', (e) => {
      this.options.wireframe = e.target.checked;
      this.dirty = true;
    });
    el('meshreel-frame-all').addEventListener('click', () => this.frameAll());
    window.addEventListener('keydown', (e) => {
      if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
      if (!this.info) return;
      const keys = {
        ' ': () => this.togglePlay(),
        ArrowRight: () => this.step(1),
        ArrowLeft: () => this.step(-1),
        f: () => this.frameAll(),
        t: () => el('meshreel-texture-toggle').click(),
        w: () => el('meshreel-wireframe-toggle').click(),
      };
      if (keys[e.key]) {
        keys[e.key]();
        e.preventDefault();
      }
    });
    this.bindPointer();
    this.bindDrop();
  }

  step(d) {
    this.playing = false;
    this.setFrame(this.frame + d);
    this.syncUi();
  }

  frameAll() {
    if (!this.bounds) return;
    this.camera.frameAll(this.bounds);
    this.dirty = true;
  }

  // Mouse and touch through pointer events: one pointer orbits (pans with the right or middle button or
  // shift), two pinch to zoom and drag to pan; the wheel zooms.
  bindPointer() {
    const c = this.canvas;
    c.addEventListener('contextmenu', (e) => e.preventDefault());
    c.addEventListener('pointerdown', (e) => {
      c.setPointerCapture(e.pointerId);
      this.pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 1 || e.button === 2 || e.shiftKey });
    });
    const end = (e) => this.pointers.delete(e.pointerId);
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener('pointermove', (e) => {
      const p = this.pointers.get(e.pointerId);
      if (!p || !this.info) return;
      if (this.pointers.size === 1) {
        const dx = e.clientX - p.x, dy = e.clientY - p.y;
        if (p.pan) this.camera.pan(dx, dy, c.clientHeight);
        else this.camera.orbit(dx, dy);
      } else if (this.pointers.size === 2) {
        const other = [...this.pointers.entries()].find(([id]) => id !== e.pointerId)[1];
        const before = Math.hypot(p.x - other.x, p.y - other.y), after = Math.hypot(e.clientX - other.x, e.clientY - other.y);
        if (before > 0 && after > 0) this.camera.zoom(before / after);
        // Half the moving finger's motion: the midpoint's.
        this.camera.pan((e.clientX - p.x) / 2, (e.clientY - p.y) / 2, c.clientHeight);
      }
      p.x = e.clientX;
      p.y = e.clientY;
      this.dirty = true;
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      if (!this.info) return;
      this.camera.zoom(Math.exp(e.deltaY * 0.0015));
      this.dirty = true;
    }, { passive: false });
    c.addEventListener('dblclick', () => this.frameAll());
  }

  bindDrop() {
    const body = document.body;
    body.addEventListener('dragover', (e) => {
      e.preventDefault();
      body.classList.add('meshreel-dragging');
    });
    body.addEventListener('dragleave', () => body.classList.remove('meshreel-dragging'));
    body.addEventListener('drop', async (e) => {
      e.preventDefault();
      body.classList.remove('meshreel-dragging');
      const files = [...e.dataTransfer.files];
      const anim = files.find((f) => !/\.(png|jpe?g)$/i.test(f.name));
      const image = files.find((f) => /\.(png|jpe?g)$/i.test(f.name));
      if (!anim) {
        this.showError('drop a .3ba file (and, for a legacy file, its PNG or JPEG texture with it)');
        return;
      }
      const bytes = await anim.arrayBuffer();
      const textureBytes = image ? await image.arrayBuffer() : null;
      this.load({ name: anim.name, bytes, textureBytes }, [bytes].concat(textureBytes ? [textureBytes] : []));
    });
  }
}

new Player().start();
