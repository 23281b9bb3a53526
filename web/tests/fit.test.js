// @ts-check
// The in-browser GGX fit (web/ui/fit.js): the JS GGX equals training.analytic.ggx_fr, and the
// fit recovers the parameters of a GGX material.
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync, existsSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { fileURLToPath } from "node:url";
import path from "node:path";
import { ggxFr, fitGGX } from "../ui/fit.js";

const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../..");
const PY = path.join(REPO, ".venv/bin/python");
const cases = JSON.parse(readFileSync(path.join(REPO, "training/golden_vectors.json"), "utf8")).cases;

test("fitGGX recovers a GGX material", () => {
  const truth = { alpha: 0.2, kd: [0.3, 0.2, 0.1], ks: [0.04, 0.5, 0.9] };
  const fit = fitGGX((wi, wo) => ggxFr(wi, wo, truth.alpha, truth.kd, truth.ks));
  assert.ok(Math.abs(Math.log(fit.alpha / truth.alpha)) < 0.06, `alpha ${fit.alpha}`);
  fit.kd.forEach((v, c) => assert.ok(Math.abs(v - truth.kd[c]) < 0.02, `kd[${c}] ${v}`));
  fit.ks.forEach((v, c) => assert.ok(Math.abs(v - truth.ks[c]) < 0.05, `ks[${c}] ${v}`));
  assert.match(fit.spec, /^ggx:alpha=[\d.e-]+,kd=[\d.e/-]+,ks=[\d.e/-]+$/);
});

test("a Lambertian fits with ks = 0 and kd = albedo", () => {
  const fit = fitGGX(() => [0.5 / Math.PI, 0.25 / Math.PI, 0.1 / Math.PI]);
  [0.5, 0.25, 0.1].forEach((a, c) => assert.ok(Math.abs(fit.kd[c] - a) < 0.03, `kd ${fit.kd}`));
  fit.ks.forEach((v) => assert.ok(v < 0.05, `ks ${fit.ks}`));
});

test("ggxFr equals training.analytic.ggx_fr", { skip: !existsSync(PY) && "no .venv" }, () => {
  const pick = cases.filter((/** @type {any} */ c) => c.upper_hemisphere).slice(0, 60);
  const script = [
    "import json, sys, numpy as np",
    "from training.analytic import ggx_fr",
    "c = json.load(sys.stdin)",
    "wi, wo = np.array([x['wi'] for x in c]), np.array([x['wo'] for x in c])",
    "print(json.dumps(ggx_fr(wi, wo, 0.15, np.array([0.3, 0.2, 0.1]), np.array([0.04, 0.5, 0.9])).tolist()))",
  ].join("\n");
  const want = JSON.parse(execFileSync(PY, ["-c", script], { cwd: REPO, input: JSON.stringify(pick), encoding: "utf8" }));
  pick.forEach((/** @type {any} */ c, /** @type {number} */ k) => {
    const got = ggxFr(c.wi, c.wo, 0.15, [0.3, 0.2, 0.1], [0.04, 0.5, 0.9]);
    got.forEach((v, j) => assert.ok(Math.abs(v - want[k][j]) <= 1e-9 + 1e-9 * Math.abs(want[k][j]), `case ${k}: ${v} vs ${want[k][j]}`));
  });
});
