// Recolouring on the GPU (WebGL2). A time step's opacity maps live in one
// texture array, layer g * V + v for curve group g of view v (V views in
// all, numbered across the rings), and its depth layers in another, layer
// c * V + v for curve c. The fragment shader is written for the set's curve
// count and does, per pixel of the canvas:
//   - find the view pixel under it (zoom scales the image about its centre,
//     roll turns it: both exactly what the farm's camera does, see
//     farm/render/camera.h);
//   - for each of up to four views (the nearest, or its neighbours blended),
//     read the N opacities I_i (and the depths) and recolour:
//       weighted (thesis 6.4.4): C = sum_i I_i (alpha_i / alpha_T) C_i,
//         alpha_T = sum_i alpha_i, black when alpha_T = 0;
//       depth order (docs/explorer.md): the curves sorted by the depth at
//         which each reaches half its opacity, nearest first, and composited
//         front to back with "over", curve i as a layer of colour C_i and
//         opacity O_i = 1 - (1 - I_i)^alpha_i;
//   - add the views' colours by their weights.
// farm/samples/recolor.cpp is the same arithmetic in C++ (farm-recolor).

const MAX_BLEND = 4;

function vertexSource() {
  return `#version 300 es
void main() {
  // One triangle that covers the canvas.
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}`;
}

function fragmentSource(curves, views) {
  const N = curves, G = Math.ceil(curves / 3), V = views;
  const reads = [];
  for (let g = 0; g < G; ++g) {
    reads.push(`  s = texture(uMaps, vec3(uv, float(${g * V} + view)));`);
    for (let c = 0; c < 3 && 3 * g + c < N; ++c) reads.push(`  I[${3 * g + c}] = s.${'rgb'[c]};`);
  }
  return `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2DArray;
precision highp usampler2DArray;
const int N = ${N};
const int V = ${V};
uniform sampler2DArray uMaps;
uniform usampler2DArray uDepth;
uniform vec2 uCanvas;
uniform vec2 uImage;
uniform float uScale;
uniform vec2 uRot;
uniform int uCount;
uniform int uViews[${MAX_BLEND}];
uniform float uWeights[${MAX_BLEND}];
uniform vec3 uColor[N];
uniform float uAlpha[N];
uniform bool uDepthOrder;
out vec4 outColor;

void intensities(vec2 uv, int view, out float I[N]) {
  vec4 s;
${reads.join('\n')}
}

void depths(ivec2 px, int view, out float D[N]) {
  for (int c = 0; c < N; ++c) {
    uint code = texelFetch(uDepth, ivec3(px, c * V + view), 0).r;
    D[c] = code == 0u ? -1.0 : float(code - 1u) / 65534.0;
  }
}

vec3 weighted(float I[N]) {
  float total = 0.0;
  for (int i = 0; i < N; ++i) total += max(uAlpha[i], 0.0);
  if (!(total > 0.0)) return vec3(0.0);
  vec3 c = vec3(0.0);
  for (int i = 0; i < N; ++i) c += clamp(I[i], 0.0, 1.0) * (max(uAlpha[i], 0.0) / total) * uColor[i];
  return clamp(c, 0.0, 1.0);
}

vec3 depthOrdered(float I[N], float D[N]) {
  int order[N];
  float key[N];
  for (int i = 0; i < N; ++i) {
    key[i] = D[i] < 0.0 ? 2.0 : D[i];  // no crossing: behind every crossing, in curve order
    order[i] = i;
  }
  for (int i = 1; i < N; ++i) {  // insertion sort: stable, as std::stable_sort
    int o = order[i];
    float k = key[o];
    int j = i - 1;
    while (j >= 0 && key[order[j]] > k) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = o;
  }
  vec3 c = vec3(0.0);
  float T = 1.0;
  for (int k = 0; k < N; ++k) {
    int i = order[k];
    float a = max(uAlpha[i], 0.0), Ii = clamp(I[i], 0.0, 1.0);
    float O = a > 0.0 ? (Ii >= 1.0 ? 1.0 : 1.0 - pow(1.0 - Ii, a)) : 0.0;
    c += T * O * uColor[i];
    T *= 1.0 - O;
  }
  return clamp(c, 0.0, 1.0);
}

void main() {
  vec2 q = gl_FragCoord.xy - 0.5 * uCanvas;
  vec2 r = vec2(uRot.x * q.x - uRot.y * q.y, uRot.y * q.x + uRot.x * q.y);
  vec2 p = vec2(r.x / uScale + 0.5 * uImage.x, 0.5 * uImage.y - r.y / uScale);
  if (p.x < 0.0 || p.y < 0.0 || p.x >= uImage.x || p.y >= uImage.y) {
    outColor = vec4(0.0, 0.0, 0.0, 1.0);
    return;
  }
  vec2 uv = p / uImage;
  ivec2 px = ivec2(p);
  vec3 c = vec3(0.0);
  for (int k = 0; k < ${MAX_BLEND}; ++k) {
    if (k >= uCount) break;
    float I[N];
    intensities(uv, uViews[k], I);
    vec3 ck;
    if (uDepthOrder) {
      float D[N];
      depths(px, uViews[k], D);
      ck = depthOrdered(I, D);
    } else {
      ck = weighted(I);
    }
    c += uWeights[k] * ck;
  }
  outColor = vec4(c, 1.0);
}`;
}

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(s)}`);
  return s;
}

function hexToRgb(hex) {
  const v = parseInt(hex.slice(1), 16);
  return [((v >> 16) & 255) / 255, ((v >> 8) & 255) / 255, (v & 255) / 255];
}

export class Renderer {
  constructor(canvas, manifest, { gpuBudgetBytes = 512 * 1024 * 1024 } = {}) {
    const gl = canvas.getContext('webgl2', { preserveDrawingBuffer: true, antialias: false, alpha: false, premultipliedAlpha: false });
    if (!gl) throw new Error('this browser gives no WebGL2 context; the explorer needs WebGL2');
    this.gl = gl;
    this.canvas = canvas;
    this.manifest = manifest;
    const V = manifest.views.length;
    const maxLayers = gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS);
    const layers = Math.max(manifest.groups, manifest.depth ? manifest.curves : 0) * V;
    if (layers > maxLayers)
      throw new Error(`this set needs ${layers} texture layers per time step; this GPU allows ${maxLayers}`);
    const maxSize = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    if (manifest.width > maxSize || manifest.height > maxSize)
      throw new Error(`views of ${manifest.width}x${manifest.height} exceed this GPU's ${maxSize} texture size`);
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, vertexSource()));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, fragmentSource(manifest.curves, V)));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(`shader link: ${gl.getProgramInfoLog(program)}`);
    this.program = program;
    this.u = {};
    for (const name of ['uMaps', 'uDepth', 'uCanvas', 'uImage', 'uScale', 'uRot', 'uCount', 'uViews', 'uWeights',
                        'uColor', 'uAlpha', 'uDepthOrder'])
      this.u[name] = gl.getUniformLocation(program, name);
    this.vao = gl.createVertexArray();
    this.steps = new Map();  // slot -> {maps, depth, used}
    this.bytesPerStep = manifest.width * manifest.height * V * (4 * manifest.groups + (manifest.depth ? 2 * manifest.curves : 0));
    this.maxSteps = Math.max(2, Math.floor(gpuBudgetBytes / Math.max(1, this.bytesPerStep)));
    this.clock = 0;
    // A 1-layer integer texture for sets without depth layers (the sampler must be bound).
    this.noDepth = this.makeArray(gl.R16UI, 1, 1, 1, gl.NEAREST);
  }

  makeArray(format, width, height, layers, filter) {
    const gl = this.gl;
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, format, width, height, layers);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    return t;
  }

  has(slot) {
    return this.steps.has(slot);
  }

  // Uploads a decoded time step (StripLoader.decode): each view of each
  // strip into its layer, as a sub-rectangle of the strip.
  upload(slot, decoded) {
    const gl = this.gl, m = this.manifest, V = m.views.length;
    while (this.steps.size >= this.maxSteps) this.evictOldest();
    const maps = this.makeArray(gl.RGBA8, m.width, m.height, m.groups * V, gl.LINEAR);
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    for (const r of decoded) {
      r.groups.forEach((bitmap, g) => {
        const needW = Math.max(...r.ring.rects.map((rc) => rc.x + rc.width));
        const needH = Math.max(...r.ring.rects.map((rc) => rc.y + rc.height));
        if (bitmap.width < needW || bitmap.height < needH)
          throw new Error(`a strip of ring ${r.ring.index} is ${bitmap.width}x${bitmap.height}, its views need ${needW}x${needH}`);
        r.ring.rects.forEach((rc, v) => {
          gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, rc.x);
          gl.pixelStorei(gl.UNPACK_SKIP_ROWS, rc.y);
          gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, g * V + r.ring.first + v, m.width, m.height, 1, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
        });
        bitmap.close();
      });
    }
    let depth = null;
    if (m.depth) {
      depth = this.makeArray(gl.R16UI, m.width, m.height, m.curves * V, gl.NEAREST);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 2);
      for (const r of decoded) {
        r.depth.forEach((img, c) => {
          gl.pixelStorei(gl.UNPACK_ROW_LENGTH, img.width);
          r.ring.rects.forEach((rc, v) => {
            gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, rc.x);
            gl.pixelStorei(gl.UNPACK_SKIP_ROWS, rc.y);
            gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, c * V + r.ring.first + v, m.width, m.height, 1,
                             gl.RED_INTEGER, gl.UNSIGNED_SHORT, img.data);
          });
        });
      }
      gl.pixelStorei(gl.UNPACK_ROW_LENGTH, 0);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
    }
    gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, 0);
    gl.pixelStorei(gl.UNPACK_SKIP_ROWS, 0);
    const error = gl.getError();
    if (error !== gl.NO_ERROR) {
      gl.deleteTexture(maps);
      if (depth) gl.deleteTexture(depth);
      throw new Error(`WebGL error ${error} while uploading time step ${m.timesteps[slot]}`);
    }
    this.steps.set(slot, { maps, depth, used: ++this.clock });
  }

  evictOldest() {
    let oldest = null;
    for (const [slot, s] of this.steps) if (!oldest || s.used < this.steps.get(oldest).used) oldest = slot;
    if (oldest === null) return;
    const s = this.steps.get(oldest);
    this.gl.deleteTexture(s.maps);
    if (s.depth) this.gl.deleteTexture(s.depth);
    this.steps.delete(oldest);
  }

  // Fits the drawing buffer to the canvas's size on screen.
  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
  }

  // views: [{index (global view number), weight}]; ranges: [{color '#rrggbb', alpha}] per curve.
  draw({ slot, views, ranges, depthOrder, zoom, roll }) {
    const gl = this.gl, m = this.manifest;
    this.resize();
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    const step = this.steps.get(slot);
    if (!step) {
      gl.clearColor(0, 0, 0, 1);
      gl.clear(gl.COLOR_BUFFER_BIT);
      return false;
    }
    step.used = ++this.clock;
    gl.useProgram(this.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, step.maps);
    gl.uniform1i(this.u.uMaps, 0);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, step.depth || this.noDepth);
    gl.uniform1i(this.u.uDepth, 1);
    gl.uniform2f(this.u.uCanvas, this.canvas.width, this.canvas.height);
    gl.uniform2f(this.u.uImage, m.width, m.height);
    gl.uniform1f(this.u.uScale, Math.min(this.canvas.width / m.width, this.canvas.height / m.height) * zoom);
    const a = (-roll * Math.PI) / 180;
    gl.uniform2f(this.u.uRot, Math.cos(a), Math.sin(a));
    const ids = new Int32Array(MAX_BLEND), weights = new Float32Array(MAX_BLEND);
    views.slice(0, MAX_BLEND).forEach((v, k) => {
      ids[k] = v.index;
      weights[k] = v.weight;
    });
    gl.uniform1i(this.u.uCount, Math.min(views.length, MAX_BLEND));
    gl.uniform1iv(this.u.uViews, ids);
    gl.uniform1fv(this.u.uWeights, weights);
    gl.uniform3fv(this.u.uColor, new Float32Array(ranges.flatMap((r) => hexToRgb(r.color))));
    gl.uniform1fv(this.u.uAlpha, new Float32Array(ranges.map((r) => r.alpha)));
    gl.uniform1i(this.u.uDepthOrder, depthOrder && !!step.depth ? 1 : 0);
    gl.bindVertexArray(this.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    return true;
  }
}
