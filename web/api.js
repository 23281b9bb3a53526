// @ts-check
/** The server's HTTP API, with errors that carry the server's message. */
import { parseBin, fromDocument } from "./gl/pack.js";

/** @typedef {import("./gl/pack.js").Nbrdf} Nbrdf */
/**
 * @typedef {object} MaterialInfo
 * @property {string} name
 * @property {string} database       merl | rgl | nielsen | user
 * @property {boolean} has_weights
 * @property {boolean} saved
 * @property {number[] | null} latent
 * @property {number[] | null} tsne
 * @property {number[] | null} pca
 * @property {string | null} split   train | test | extra
 * @property {number[] | null} albedo linear RGB
 * @property {string} thumbnail_url
 */

/** An HTTP error with the server's `detail`. */
export class ApiError extends Error {
  /** @param {string} what @param {number} status @param {string} detail */
  constructor(what, status, detail) {
    super(`${what}: ${detail} (HTTP ${status})`);
    this.name = "ApiError";
    this.status = status;
    this.detail = detail;
  }
}

/** @param {Response} r @param {string} what */
async function check(r, what) {
  if (r.ok) return r;
  let detail = r.statusText;
  try {
    const body = await r.json();
    detail = typeof body.detail === "string" ? body.detail : JSON.stringify(body.detail ?? body);
  } catch {
    /* not JSON */
  }
  throw new ApiError(what, r.status, detail);
}

/** @param {string} url @param {RequestInit} [init] */
async function request(url, init) {
  const what = `${init?.method ?? "GET"} ${url.split("?")[0]}`;
  let r;
  try {
    r = await fetch(url, init);
  } catch (e) {
    throw new ApiError(what, 0, `server unreachable (${e instanceof Error ? e.message : e})`);
  }
  return check(r, what);
}

/** @param {string} url @param {any} body */
async function postJSON(url, body) {
  const r = await request(url, { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) });
  return r.json();
}

export async function health() {
  return (await request("/api/health")).json();
}

/** @returns {Promise<MaterialInfo[]>} */
export async function materials() {
  return (await (await request("/api/materials")).json()).materials;
}

/** @type {Map<string, Promise<Nbrdf>>} */
const weightsCache = new Map();

/** Weights of a catalog material from the binary format (cached). @param {string} name @returns {Promise<Nbrdf>} */
export function weights(name) {
  let p = weightsCache.get(name);
  if (!p) {
    const url = `/api/materials/${encodeURIComponent(name)}/weights?format=bin`;
    p = request(url).then(async (r) => parseBin(await r.arrayBuffer(), name, url));
    p.catch(() => weightsCache.delete(name));
    weightsCache.set(name, p);
  }
  return p;
}

/** Forget cached weights (e.g. after saving over a name). @param {string} name */
export function forget(name) {
  weightsCache.delete(name);
}

/** @param {string} name @param {"json" | "bin" | "npy" | "h5" | "binary"} format */
export function weightsUrl(name, format) {
  return `/api/materials/${encodeURIComponent(name)}/weights?format=${format}`;
}

/** The material as GLSL (weights baked in): the page's snippet for webgl2. @param {string} name @param {"webgl2" | "gl330"} target */
export function glslUrl(name, target) {
  return `/api/materials/${encodeURIComponent(name)}/glsl?target=${target}`;
}

/** @param {string} name @param {"ggx" | "phong"} model */
export function importanceUrl(name, model) {
  return `/api/materials/${encodeURIComponent(name)}/importance-sampling?model=${model}`;
}

/** @param {string} name @param {"ggx" | "phong"} model */
export async function importance(name, model) {
  return (await request(importanceUrl(name, model))).json();
}

/**
 * @param {{material?: string, analytic?: string, size: number, lightTheta: number, lightPhi: number, exposure: number}} p
 */
export function renderUrl(p) {
  const q = new URLSearchParams();
  if (p.material) q.set("material", p.material);
  if (p.analytic) q.set("analytic", p.analytic);
  q.set("size", String(p.size));
  q.set("light_theta", String(p.lightTheta));
  q.set("light_phi", String(p.lightPhi));
  q.set("exposure", String(p.exposure));
  return `/api/render?${q}`;
}

/** @param {string} url @returns {Promise<ImageBitmap>} */
export async function image(url) {
  const r = await request(url);
  return createImageBitmap(await r.blob());
}

/**
 * Latent (or weight) interpolation on the server.
 * @param {string | number[]} a @param {string | number[]} b @param {number | number[]} t
 * @param {"latent" | "weights"} [space]
 * @returns {Promise<{t: number[], latents: number[][] | null, nbrdf: Nbrdf[], flags: any[] | null}>}
 */
export async function interpolate(a, b, t, space = "latent") {
  const out = await postJSON("/api/interpolate", { a, b, t, space });
  return { ...out, nbrdf: out.nbrdf.map((/** @type {any} */ d) => fromDocument(d, "/api/interpolate")) };
}

/** @param {"tsne" | "pca"} method @returns {Promise<Array<{name: string, x: number, y: number, approximate: boolean}>>} */
export async function embedding(method) {
  return (await (await request(`/api/embedding?method=${method}`)).json()).points;
}

/** Save a user material. @param {string} name @param {{latent?: number[], weights?: any}} what */
export async function save(name, what) {
  return postJSON("/api/library", { name, ...what });
}

/** One material's entry (its latent, split, ...). @param {string} name @returns {Promise<MaterialInfo>} */
export async function material(name) {
  return (await request(`/api/materials/${encodeURIComponent(name)}`)).json();
}

/**
 * @typedef {object} LatentAxis
 * @property {string} name          pc1..pc8 | glossiness | brightness | metallic
 * @property {number[]} vector      unit vector in the latent space
 * @property {number} scale         one standard deviation of the training latents along it
 * @property {number} [variance_fraction] principal axes: eigenvalue / trace
 */

/** @type {Promise<{principal: LatentAxis[], attributes: LatentAxis[]}> | null} */
let axesCache = null;

/** Principal axes and attribute directions of the latent space (fetched once). */
export function latentAxes() {
  if (!axesCache) {
    axesCache = request("/api/latent-axes").then((r) => r.json());
    axesCache.catch(() => { axesCache = null; });
  }
  return axesCache;
}

/** Decode a latent on the server. @param {number[]} latent @returns {Promise<{nbrdf: Nbrdf, flags: Record<string, unknown>}>} */
export async function decode(latent) {
  const out = await postJSON("/api/decode", { latent });
  return { nbrdf: fromDocument(out.nbrdf, "/api/decode"), flags: out.flags };
}

/**
 * New materials sampled from the training latents' Gaussian (around `near`'s latent, by `spread`).
 * @param {{n: number, seed: number, near?: string, spread?: number}} p
 * @returns {Promise<{distribution: string, materials: Array<{latent: number[], nbrdf: Nbrdf, flags: Record<string, unknown>}>}>}
 */
export async function generate(p) {
  const out = await postJSON("/api/generate", p);
  return { ...out, materials: out.materials.map((/** @type {any} */ m) => ({ ...m, nbrdf: fromDocument(m.nbrdf, "/api/generate") })) };
}
