// @ts-check
/**
 * NBRDF weights in the browser: parse the binary format (`training/formats/browser_bin.py`) or
 * a `.nbrdf.json` document (`training/formats/nbrdf_json.py`), and pack them into the std140
 * `NBRDFWeights` uniform block of `training/glsl/nbrdf_mlp.glsl` exactly like
 * `training/glsl.py` `pack_ubo`: hidden widths padded with zeros to multiples of 4, each
 * (4 x 4) block a column-major mat4 with column c, row r = W[4 o + r][4 i + c].
 */

/**
 * @typedef {object} Layer
 * @property {number} nIn
 * @property {number} nOut
 * @property {Float32Array} W  row-major (nOut x nIn): y = W x + b
 * @property {Float32Array} b  (nOut)
 */
/**
 * @typedef {object} Nbrdf
 * @property {string} name
 * @property {boolean} anisotropic  input "hd6-aniso" (h keeps phi_h) instead of "hd6"
 * @property {Layer[]} layers       input to output; ReLU between, expm1_relu at the end
 */

export const MAGIC = "NBRF";
const MAX_LAYERS = 16;

/** An error naming what is wrong with a weights file. */
export class WeightsFormatError extends Error {
  /** @param {string} where @param {string} problem */
  constructor(where, problem) {
    super(`${where}: ${problem}`);
    this.name = "WeightsFormatError";
  }
}

/**
 * Check layer shapes chain 6 -> ... -> 3 and values are finite.
 * @param {Layer[]} layers @param {string} where
 */
function validate(layers, where) {
  if (layers.length < 1) throw new WeightsFormatError(where, "no layers");
  if (layers[0].nIn !== 6) throw new WeightsFormatError(where, `input width ${layers[0].nIn}, expected 6`);
  const last = layers[layers.length - 1];
  if (last.nOut !== 3) throw new WeightsFormatError(where, `output width ${last.nOut}, expected 3 (RGB)`);
  for (let j = 1; j < layers.length; j++) {
    if (layers[j].nIn !== layers[j - 1].nOut) {
      throw new WeightsFormatError(where, `layer ${j} takes ${layers[j].nIn} inputs but layer ${j - 1} gives ${layers[j - 1].nOut}`);
    }
  }
  layers.forEach((l, j) => {
    for (const arr of [l.W, l.b]) {
      for (let k = 0; k < arr.length; k++) {
        if (!Number.isFinite(arr[k])) throw new WeightsFormatError(where, `layer ${j} has a non-finite value`);
      }
    }
  });
}

/**
 * Parse a `.nbrdf.bin` (little-endian; magic "NBRF", version 1).
 * @param {ArrayBuffer} buffer @param {string} [name] @param {string} [where]
 * @returns {Nbrdf}
 */
export function parseBin(buffer, name = "", where = "<bin>") {
  const bad = (/** @type {string} */ p) => new WeightsFormatError(where, p);
  if (buffer.byteLength < 16) throw bad(`only ${buffer.byteLength} bytes, shorter than the 16-byte header`);
  const view = new DataView(buffer);
  const magic = String.fromCharCode(...new Uint8Array(buffer, 0, 4));
  if (magic !== MAGIC) throw bad(`bad magic ${JSON.stringify(magic)}, expected "NBRF"`);
  const version = view.getUint32(4, true);
  const flags = view.getUint32(8, true);
  const nLayers = view.getUint32(12, true);
  if (version !== 1) throw bad(`unsupported version ${version} (this reader knows 1)`);
  if (flags & ~1) throw bad(`unknown flag bits 0x${flags.toString(16)}`);
  if (nLayers < 1 || nLayers > MAX_LAYERS) throw bad(`${nLayers} layers, expected 1 to ${MAX_LAYERS}`);
  if (buffer.byteLength < 16 + 8 * nLayers) throw bad("truncated layer table");
  /** @type {Array<[number, number]>} */
  const shapes = [];
  let nValues = 0;
  for (let j = 0; j < nLayers; j++) {
    const nIn = view.getUint32(16 + 8 * j, true);
    const nOut = view.getUint32(20 + 8 * j, true);
    if (!(nIn > 0 && nIn <= 4096 && nOut > 0 && nOut <= 4096)) throw bad(`layer shapes out of range: ${nIn} x ${nOut}`);
    shapes.push([nIn, nOut]);
    nValues += nIn * nOut + nOut;
  }
  const start = 16 + 8 * nLayers;
  const expected = start + 4 * nValues;
  if (buffer.byteLength !== expected) {
    throw bad(`${buffer.byteLength} bytes, expected ${expected} (${buffer.byteLength < expected ? "truncated" : "trailing bytes"})`);
  }
  let pos = start;
  const layers = shapes.map(([nIn, nOut]) => {
    const W = new Float32Array(nIn * nOut);
    for (let k = 0; k < W.length; k++, pos += 4) W[k] = view.getFloat32(pos, true);
    const b = new Float32Array(nOut);
    for (let k = 0; k < nOut; k++, pos += 4) b[k] = view.getFloat32(pos, true);
    return { nIn, nOut, W, b };
  });
  validate(layers, where);
  return { name, anisotropic: Boolean(flags & 1), layers };
}

/**
 * A `.nbrdf.json` version-1 document (parsed JSON) -> Nbrdf.
 * @param {any} doc @param {string} [where]
 * @returns {Nbrdf}
 */
export function fromDocument(doc, where = "<document>") {
  const bad = (/** @type {string} */ p) => new WeightsFormatError(where, p);
  if (!doc || typeof doc !== "object") throw bad("top level must be a JSON object");
  if (doc.format !== "nbrdf" || doc.version !== 1) throw bad("not a version-1 nbrdf document");
  if (doc.input !== "hd6" && doc.input !== "hd6-aniso") throw bad(`unknown input ${JSON.stringify(doc.input)}`);
  if (doc.output !== "expm1_relu") throw bad(`unknown output ${JSON.stringify(doc.output)}`);
  if (!Array.isArray(doc.layers)) throw bad('"layers" must be a list');
  const layers = doc.layers.map((/** @type {any} */ l, /** @type {number} */ j) => {
    if (!l || !Array.isArray(l.weight) || !Array.isArray(l.bias)) throw bad(`layer ${j} needs "weight" and "bias"`);
    const nOut = l.weight.length;
    const nIn = nOut ? l.weight[0].length : 0;
    if (l.bias.length !== nOut) throw bad(`layer ${j}: ${l.bias.length} biases for ${nOut} outputs`);
    const W = new Float32Array(nIn * nOut);
    l.weight.forEach((/** @type {number[]} */ row, /** @type {number} */ r) => {
      if (!Array.isArray(row) || row.length !== nIn) throw bad(`layer ${j}: weight is not rectangular`);
      row.forEach((v, c) => { W[r * nIn + c] = v; });
    });
    return { nIn, nOut, W, b: Float32Array.from(l.bias) };
  });
  validate(layers, where);
  return { name: String(doc.name ?? ""), anisotropic: doc.input === "hd6-aniso", layers };
}

/**
 * Nbrdf -> `.nbrdf.bin` bytes (same layout as `browser_bin.to_bytes`).
 * @param {Nbrdf} nb @returns {ArrayBuffer}
 */
export function toBin(nb) {
  const nValues = nb.layers.reduce((s, l) => s + l.W.length + l.b.length, 0);
  const start = 16 + 8 * nb.layers.length;
  const buf = new ArrayBuffer(start + 4 * nValues);
  const view = new DataView(buf);
  for (let k = 0; k < 4; k++) view.setUint8(k, MAGIC.charCodeAt(k));
  view.setUint32(4, 1, true);
  view.setUint32(8, nb.anisotropic ? 1 : 0, true);
  view.setUint32(12, nb.layers.length, true);
  let pos = 16;
  for (const l of nb.layers) {
    view.setUint32(pos, l.nIn, true);
    view.setUint32(pos + 4, l.nOut, true);
    pos += 8;
  }
  for (const l of nb.layers) {
    for (const arr of [l.W, l.b]) for (let k = 0; k < arr.length; k++, pos += 4) view.setFloat32(pos, arr[k], true);
  }
  return buf;
}

/** @param {Nbrdf} nb @returns {[number, number]} the vec4 block counts (NBRDF_NB1, NBRDF_NB2) */
export function blockCounts(nb) {
  if (nb.layers.length !== 3) throw new Error(`the GLSL forward pass needs exactly two hidden layers, got ${nb.layers.length - 1}`);
  return [Math.ceil(nb.layers[0].nOut / 4), Math.ceil(nb.layers[1].nOut / 4)];
}

/**
 * Append the (nOutBlocks * nInBlocks) column-major mat4 blocks of one layer.
 * @param {number[]} out @param {Layer} l @param {number} nOutBlocks @param {number} nInBlocks
 */
function pushBlocks(out, l, nOutBlocks, nInBlocks) {
  for (let o = 0; o < nOutBlocks; o++) {
    for (let i = 0; i < nInBlocks; i++) {
      for (let c = 0; c < 4; c++) {
        for (let r = 0; r < 4; r++) {
          const row = 4 * o + r, col = 4 * i + c;
          out.push(row < l.nOut && col < l.nIn ? l.W[row * l.nIn + col] : 0);
        }
      }
    }
  }
}

/** @param {number[]} out @param {Float32Array} b @param {number} nBlocks */
function pushBias(out, b, nBlocks) {
  for (let k = 0; k < 4 * nBlocks; k++) out.push(k < b.length ? b[k] : 0);
}

/**
 * Nbrdf (6 -> h1 -> h2 -> 3) -> the std140 NBRDFWeights block, as float32 values
 * (W1, B1, W2, B2, W3, B3; byte-identical to `training.glsl.pack_ubo`).
 * @param {Nbrdf} nb @returns {Float32Array}
 */
export function packUbo(nb) {
  const [nb1, nb2] = blockCounts(nb);
  /** @type {number[]} */
  const out = [];
  pushBlocks(out, nb.layers[0], nb1, 2);
  pushBias(out, nb.layers[0].b, nb1);
  pushBlocks(out, nb.layers[1], nb2, nb1);
  pushBias(out, nb.layers[1].b, nb2);
  pushBlocks(out, nb.layers[2], 1, nb2);
  pushBias(out, nb.layers[2].b, 1);
  return Float32Array.from(out);
}

/**
 * Direct weight interpolation (1 - t) a + t b; shapes must match.
 * @param {Nbrdf} a @param {Nbrdf} b @param {number} t @returns {Nbrdf}
 */
export function lerpWeights(a, b, t) {
  if (a.layers.length !== b.layers.length || a.layers.some((l, j) => l.nIn !== b.layers[j].nIn || l.nOut !== b.layers[j].nOut)) {
    throw new Error("cannot interpolate weights of networks with different shapes");
  }
  const mix = (/** @type {Float32Array} */ x, /** @type {Float32Array} */ y) => x.map((v, k) => (1 - t) * v + t * y[k]);
  return {
    name: `${a.name}~${b.name}@${t}`,
    anisotropic: a.anisotropic,
    layers: a.layers.map((l, j) => ({ nIn: l.nIn, nOut: l.nOut, W: mix(l.W, b.layers[j].W), b: mix(l.b, b.layers[j].b) })),
  };
}

/**
 * Nbrdf -> a `.nbrdf.json` version-1 document (for POST /api/library and downloads).
 * @param {Nbrdf} nb @param {string} [source] @returns {object}
 */
export function toDocument(nb, source = "nbrdf-explorer web") {
  return {
    format: "nbrdf",
    version: 1,
    name: nb.name,
    source,
    input: nb.anisotropic ? "hd6-aniso" : "hd6",
    hidden: nb.layers.slice(0, -1).map((l) => l.nOut),
    output: "expm1_relu",
    layers: nb.layers.map((l) => ({
      weight: Array.from({ length: l.nOut }, (_, r) => Array.from(l.W.subarray(r * l.nIn, (r + 1) * l.nIn))),
      bias: Array.from(l.b),
    })),
  };
}
