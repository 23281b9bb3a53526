// @ts-check
// The JS forward pass (web/gl/mlp_ref.js) and weight packing (web/gl/pack.js) against the
// golden vectors (training/golden_vectors.json) and, where the Python venv is present, against
// training.formats.browser_bin and training.glsl.pack_ubo byte for byte.
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync, existsSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { fileURLToPath } from "node:url";
import path from "node:path";
import { fromDocument, parseBin, toBin, packUbo, lerpWeights, WeightsFormatError } from "../gl/pack.js";
import { networkInput, raw, fr, frHalfDiff } from "../gl/mlp_ref.js";

const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../..");
const golden = JSON.parse(readFileSync(path.join(REPO, "training/golden_vectors.json"), "utf8"));
const PY = path.join(REPO, ".venv/bin/python");

/** @param {number} got @param {number} want @param {string} what */
function close(got, want, what, rtol = 1e-5, atol = 1e-6) {
  assert.ok(Math.abs(got - want) <= atol + rtol * Math.abs(want), `${what}: got ${got}, want ${want}`);
}

test("network input matches the golden vectors", () => {
  for (const [k, c] of golden.cases.entries()) {
    const x = networkInput(c.wi, c.wo, false);
    x.forEach((v, j) => close(v, c.input[j], `case ${k} (${c.kind}) input[${j}]`, 1e-9, 1e-9));
  }
});

test("raw output and f_r match the golden vectors (from the JSON document)", () => {
  const nb = fromDocument(golden.nbrdf);
  for (const [k, c] of golden.cases.entries()) {
    raw(nb, c.input).forEach((v, j) => close(v, c.raw[j], `case ${k} raw[${j}]`));
    fr(nb, c.wi, c.wo).forEach((v, j) => close(v, c.fr[j], `case ${k} (${c.kind}) fr[${j}]`));
  }
});

test("the binary format round-trips and gives the same f_r", () => {
  const nb = fromDocument(golden.nbrdf);
  const bin = toBin(nb);
  assert.equal(bin.byteLength, 2740);
  const back = parseBin(bin, "golden");
  for (const c of golden.cases.slice(0, 50)) {
    fr(back, c.wi, c.wo).forEach((v, j) => close(v, c.fr[j], "fr from bin"));
  }
});

test("malformed binaries are rejected with a reason", () => {
  const bin = toBin(fromDocument(golden.nbrdf));
  assert.throws(() => parseBin(bin.slice(0, 10)), /shorter than the 16-byte header/);
  assert.throws(() => parseBin(bin.slice(0, 2000)), /truncated/);
  const wrong = bin.slice(0);
  new Uint8Array(wrong)[0] = 0x58;
  assert.throws(() => parseBin(wrong), /bad magic/);
  const nan = bin.slice(0);
  new DataView(nan).setFloat32(40, NaN, true);
  assert.throws(() => parseBin(nan), WeightsFormatError);
  const ver = bin.slice(0);
  new DataView(ver).setUint32(4, 7, true);
  assert.throws(() => parseBin(ver), /unsupported version 7/);
});

test("std140 packing has the documented size and layout", () => {
  const nb = fromDocument(golden.nbrdf);
  const ubo = packUbo(nb);
  // W1 12 mat4, B1 6 vec4, W2 36 mat4, B2 6 vec4, W3 6 mat4, B3 1 vec4
  assert.equal(ubo.length, 16 * 12 + 4 * 6 + 16 * 36 + 4 * 6 + 16 * 6 + 4);
  // W1[o * 2 + i] column c row r = W1[4o + r][4i + c]: o = 1, i = 0, c = 2, r = 3 -> W[7][2]
  const l0 = nb.layers[0];
  assert.equal(ubo[(1 * 2 + 0) * 16 + 2 * 4 + 3], l0.W[7 * 6 + 2]);
  // padded input column 6 (block i = 1, c = 2) is zero
  assert.equal(ubo[(0 * 2 + 1) * 16 + 2 * 4 + 0], 0);
});

test("lerpWeights gives the endpoints at t = 0 and 1", () => {
  const a = fromDocument(golden.nbrdf);
  const b = { ...a, layers: a.layers.map((l) => ({ ...l, W: l.W.map((v) => -v), b: l.b.map((v) => v + 1) })) };
  const c = golden.cases[5];
  assert.deepEqual(fr(lerpWeights(a, b, 0), c.wi, c.wo), fr(a, c.wi, c.wo));
  assert.deepEqual(fr(lerpWeights(a, b, 1), c.wi, c.wo), fr(b, c.wi, c.wo));
});

test("frHalfDiff is f_r at the directions of those angles", () => {
  const nb = fromDocument(golden.nbrdf);
  // theta_h = 0: wi = d, wo = mirror of d about n
  const td = 0.5, pd = 0.3;
  const wi = /** @type {[number, number, number]} */ ([Math.sin(td) * Math.cos(pd), Math.sin(td) * Math.sin(pd), Math.cos(td)]);
  const wo = /** @type {[number, number, number]} */ ([-wi[0], -wi[1], wi[2]]);
  frHalfDiff(nb, 0, td, pd).forEach((v, j) => close(v, fr(nb, wi, wo)[j], "frHalfDiff"));
});

test("bytes equal the Python implementations (browser_bin.to_bytes, glsl.pack_ubo)", { skip: !existsSync(PY) && "no .venv" }, () => {
  const script = [
    "import sys",
    "from training import golden, glsl",
    "from training.formats import nbrdf_json, browser_bin",
    "w = nbrdf_json.from_document(golden.load()['nbrdf'])",
    "sys.stdout.write(browser_bin.to_bytes(w).hex() + '\\n' + glsl.pack_ubo(w).hex())",
  ].join("\n");
  const [binHex, uboHex] = execFileSync(PY, ["-c", script], { cwd: REPO, encoding: "utf8" }).split("\n");
  const nb = fromDocument(golden.nbrdf);
  assert.equal(Buffer.from(toBin(nb)).toString("hex"), binHex);
  const ubo = packUbo(nb);
  assert.equal(Buffer.from(ubo.buffer, ubo.byteOffset, ubo.byteLength).toString("hex"), uboHex);
});
