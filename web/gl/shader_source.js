// @ts-check
/**
 * The browser's GLSL sources, all made from the ONE shared forward pass
 * `training/glsl/nbrdf_mlp.glsl` (served at /glsl/nbrdf_mlp.glsl) by documented text
 * transformations; nothing here re-implements the MLP:
 *
 * - `header()`: the WebGL2 prelude (`#version 300 es`, precisions, NBRDF_NB1 / NBRDF_NB2),
 *   the same as `training.glsl.header("webgl2")`.
 * - `unrollLoops(src, defines)`: every `for (int v = A; v < B; v++) BODY` whose bounds are
 *   integer literals or names in `defines` is replaced by its B - A copies of BODY, each in its
 *   own braces with `v` replaced by the literal `(k)`; repeated until no such loop is left
 *   (nested loops unroll outer first). Same arithmetic in the same order: only the indices
 *   become constants, which SwiftShader compiles to straight-line code.
 * - `textureWeights(src, defines)`: replaces the block by reads from an RGBA32F texture holding
 *   the same packed values (one texel per vec4); `W1[k]` becomes `W1_(k)`, a function
 *   assembling the mat4 from 4 texels. No recompile when the weights change.
 * - `bakeWeights(src, ubo, defines)`: replaces the `uniform NBRDFWeights { ... };` block by
 *   `const` arrays with the same names, types and sizes, filled in std140 order from the packed
 *   block (`pack.js` `packUbo`). Values are printed with 9 significant digits, which round-trips
 *   float32 exactly. One program per material (recompile on change).
 */

/** @typedef {Record<string, number>} Defines */

/** @param {number} nb1 @param {number} nb2 @returns {string} */
export function header(nb1 = 6, nb2 = 6) {
  return `#version 300 es\nprecision highp float;\nprecision highp int;\n#define NBRDF_NB1 ${nb1}\n#define NBRDF_NB2 ${nb2}\n`;
}

/**
 * Evaluate an integer expression of literals, `defines` names, `+`, `-`, `*` and parentheses.
 * @param {string} expr @param {Defines} defines @returns {number}
 */
export function evalIntExpr(expr, defines) {
  const text = expr.replace(/[A-Za-z_]\w*/g, (name) => {
    if (!(name in defines)) throw new Error(`unknown name ${name} in ${JSON.stringify(expr)}`);
    return String(defines[name]);
  });
  if (!/^[\d\s+\-*()]+$/.test(text)) throw new Error(`not an integer expression: ${JSON.stringify(expr)}`);
  return Function(`"use strict"; return (${text});`)();
}

/**
 * Index of the character after the statement or braced block starting at `start`.
 * @param {string} src @param {number} start
 */
function endOfBody(src, start) {
  let i = start;
  while (/\s/.test(src[i])) i++;
  if (src[i] !== "{") {
    const semi = src.indexOf(";", i);
    if (semi < 0) throw new Error("loop body without ';'");
    return semi + 1;
  }
  let depth = 0;
  for (; i < src.length; i++) {
    if (src[i] === "{") depth++;
    else if (src[i] === "}" && --depth === 0) return i + 1;
  }
  throw new Error("unbalanced braces in loop body");
}

const FOR_RE = /for\s*\(\s*int\s+(\w+)\s*=\s*(\w+)\s*;\s*(\w+)\s*<\s*(\w+)\s*;\s*(\w+)\s*\+\+\s*\)/g;

/**
 * Unroll constant-bound for loops (see the module comment).
 * @param {string} src @param {Defines} defines @returns {string}
 */
export function unrollLoops(src, defines) {
  for (let guard = 0; guard < 1000; guard++) {
    FOR_RE.lastIndex = 0;
    /** @type {RegExpExecArray | null} */
    let m = null, found = null;
    while ((m = FOR_RE.exec(src))) {
      if (m[3] === m[1] && m[5] === m[1]) { found = m; break; }
    }
    if (!found) return src;
    const [text, v, lo, , hi] = found;
    const a = evalIntExpr(lo, defines), b = evalIntExpr(hi, defines);
    const bodyStart = found.index + text.length;
    const bodyEnd = endOfBody(src, bodyStart);
    const body = src.slice(bodyStart, bodyEnd).trim();
    const inner = body.startsWith("{") ? body.slice(1, -1) : body;
    const re = new RegExp(`\\b${v}\\b`, "g");
    const copies = [];
    for (let k = a; k < b; k++) copies.push(`{${inner.replace(re, `(${k})`)}}`);
    src = src.slice(0, found.index) + copies.join(" ") + src.slice(bodyEnd);
  }
  throw new Error("too many loops to unroll");
}

const BLOCK_RE = /layout\s*\(\s*std140\s*\)\s*uniform\s+NBRDFWeights\s*\{([^}]*)\}\s*;/;

/** @param {number} v */
function lit(v) {
  const s = Number(v).toPrecision(9);
  return s.includes(".") || s.includes("e") ? s : `${s}.0`;
}

/**
 * Replace the NBRDFWeights uniform block by const arrays holding `ubo` (see the module comment).
 * @param {string} src @param {Float32Array} ubo @param {Defines} defines @returns {string}
 */
export function bakeWeights(src, ubo, defines) {
  const block = BLOCK_RE.exec(src);
  if (!block) throw new Error("the shader has no NBRDFWeights uniform block to bake");
  let pos = 0;
  const decls = block[1].split(";").map((s) => s.trim()).filter(Boolean).map((decl) => {
    const m = /^(mat4|vec4)\s+(\w+)\s*(?:\[([^\]]+)\])?$/.exec(decl);
    if (!m) throw new Error(`cannot bake the uniform declaration ${JSON.stringify(decl)}`);
    const [, type, name, size] = m;
    const width = type === "mat4" ? 16 : 4;
    const count = size === undefined ? 1 : evalIntExpr(size, defines);
    const values = [];
    for (let k = 0; k < count; k++, pos += width) {
      if (pos + width > ubo.length) throw new Error(`weights too short for ${name}`);
      values.push(`${type}(${Array.from(ubo.subarray(pos, pos + width), lit).join(",")})`);
    }
    return size === undefined
      ? `const ${type} ${name} = ${values[0]};`
      : `const ${type} ${name}[${count}] = ${type}[${count}](${values.join(",\n  ")});`;
  });
  if (pos !== ubo.length) throw new Error(`weights have ${ubo.length} floats, the block ${pos}`);
  return src.replace(BLOCK_RE, decls.join("\n"));
}

/**
 * Replace the NBRDFWeights uniform block by reads from an RGBA32F texture (one texel per vec4,
 * std140 order, row 0): `W1[k]` becomes `W1_(k)`.
 * @param {string} src @param {Defines} defines @returns {string}
 */
export function textureWeights(src, defines) {
  const block = BLOCK_RE.exec(src);
  if (!block) throw new Error("the shader has no NBRDFWeights uniform block");
  let pos = 0;
  const fns = ["uniform highp sampler2D nbrdf_weights;", "vec4 nbrdf_w(int k) { return texelFetch(nbrdf_weights, ivec2(k, 0), 0); }"];
  const names = [];
  for (const decl of block[1].split(";").map((s) => s.trim()).filter(Boolean)) {
    const m = /^(mat4|vec4)\s+(\w+)\s*(?:\[([^\]]+)\])?$/.exec(decl);
    if (!m) throw new Error(`cannot convert ${decl}`);
    const [, type, name, size] = m;
    const width = type === "mat4" ? 4 : 1;
    const count = size === undefined ? 1 : evalIntExpr(size, defines);
    const base = pos;
    pos += width * count;
    if (size === undefined) { fns.push(`#define ${name} nbrdf_w(${base})`); continue; }
    names.push(name);
    fns.push(type === "mat4"
      ? `mat4 ${name}_(int k) { int b = ${base} + 4 * k; return mat4(nbrdf_w(b), nbrdf_w(b + 1), nbrdf_w(b + 2), nbrdf_w(b + 3)); }`
      : `vec4 ${name}_(int k) { return nbrdf_w(${base} + k); }`);
  }
  let out = src.replace(BLOCK_RE, fns.join("\n"));
  for (const n of names) out = out.replace(new RegExp(`\\b${n}\\[([^\\]]+)\\]`, "g"), `${n}_($1)`);
  return out;
}

/**
 * The forward pass for one variant: "loop" (the shared file as is, weights in the UBO),
 * "unrolled" (UBO, loops unrolled), "texture" (unrolled, weights in a float texture),
 * "baked" (unrolled, weights as constants).
 * @param {string} mlp @param {"loop" | "unrolled" | "texture" | "baked"} variant @param {Defines} defines
 * @param {Float32Array} [ubo] required for "baked"
 */
export function mlpVariant(mlp, variant, defines, ubo) {
  if (variant === "loop") return mlp;
  const unrolled = unrollLoops(mlp, defines);
  if (variant === "unrolled") return unrolled;
  if (variant === "texture") return textureWeights(unrolled, defines);
  if (!ubo) throw new Error("baked variant needs the packed weights");
  return bakeWeights(unrolled, ubo, defines);
}
