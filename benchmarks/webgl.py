"""Benchmark (a command, not a test) of the browser's WebGL2 sphere in headless Chromium
(SwiftShader, forced by the test suite's flags; ``--gpu``: the machine's GPU through ANGLE's
default backend, for the 60 fps at 512x512 goal) against a real ``nbrdf serve``:

- per shader variant generated from the shared GLSL (loop, unrolled, texture, baked): the
  first draw after compiling (compile + JIT) and the steady frame time at 256 and 512 pixels;
- a slider step in the interpolation view (input event -> new image on the canvas), direct
  weight interpolation (in the browser) and, where the server has the bundle, latent space
  (the slider's positions decoded ahead by batched POST /api/interpolate, then upload + draw;
  and with a round trip per step, as before they arrive); also the same work called directly
  (weights -> upload -> half-resolution draw -> GPU done), without the browser's frame loop;
- a light-drag step in the material view (baked weights), and a draw plus the next animation
  frame (the browser presenting it) against two idle animation frames.

Writes ``benchmarks/results/web_webgl.json`` and ``web_webgl.png``. Usage::

    .venv/bin/python -m benchmarks webgl [--repeats 20] [--data-dir data] [--gpu]

``fps_512_baked`` in the JSON is 1000 / the baked 512 px frame's median, with ``on_a_gpu``
from the renderer string.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks import REPO, RESULTS

sys.path.insert(0, str(REPO / "tests" / "web"))  # the browser-test helpers
from conftest import CHROMIUM, CHROMIUM_ARGS  # noqa: E402
from pixels import ENV_JS, decode  # noqa: E402

FRAMES_JS = """async ([name, size, variant, repeats]) => {
  const S = await import('/gl/sphere.js'); const api = await import('/api.js');
  const c = document.createElement('canvas'); c.width = c.height = size;
  const r = new S.SphereRenderer(c, await S.fetchMlpSource(), {variant});
  r.setMaterial(await api.weights(name));
  let t0 = performance.now();
  r.drawDirectional({lightTheta: 45, lightPhi: 0, exposure: 1}); r.finish();
  const first = performance.now() - t0;
  const times = [];
  for (let k = 0; k < repeats; k++) {
    t0 = performance.now();
    r.drawDirectional({lightTheta: 30 + k, lightPhi: 0, exposure: 1}); r.finish();
    times.push(performance.now() - t0);
  }
  const renderer = S.rendererName(r.gl);
  r.gl.getExtension('WEBGL_lose_context')?.loseContext();
  return {first, times, renderer};
}"""

STEP_JS = """async ([input, canvas, value, attrs]) => {
  const s = document.querySelector(input), c = document.querySelector(canvas);
  const before = attrs.map((a) => c.getAttribute(a));
  const t0 = performance.now();
  const times = attrs.map(() => NaN);
  const done = new Promise((res) => {
    const o = new MutationObserver(() => {
      attrs.forEach((a, k) => {
        const changed = c.getAttribute(a) !== before[k];
        if (Number.isNaN(times[k]) && changed) times[k] = performance.now() - t0;
      });
      if (times.every((x) => !Number.isNaN(x))) { o.disconnect(); res(); }
    });
    o.observe(c, {attributes: true, attributeFilter: attrs});
  });
  s.value = String(value);
  s.dispatchEvent(new Event('input'));
  await done;
  return times;
}"""


PRESENT_JS = """async (n) => {
  const v = window.nbrdf.material.sphere, out = [];
  const frame = () => new Promise((r) => requestAnimationFrame(() => r()));
  for (let k = 0; k < n; k++) {
    const t0 = performance.now();
    await new Promise((r) => requestAnimationFrame(() => { v.drawNow(); r(); }));
    await frame();
    out.push(performance.now() - t0);
  }
  return out;
}"""


WORK_JS = """async ([a, b, space, values]) => {
  const api = await import('/api.js'); const P = await import('/gl/pack.js');
  const ip = window.nbrdf.interp;
  const view = space === 'latent' ? ip.latentView : ip.weightView;
  const [wa, wb] = [await api.weights(a), await api.weights(b)];
  const out = [];
  for (const t of values) {
    const t0 = performance.now();
    const nb = space === 'latent' ? (await api.interpolate(a, b, t, 'latent')).nbrdf[0]
                                  : P.lerpWeights(wa, wb, t);
    view.setMaterial(nb, 'bench@' + t, {preview: true});
    view.drawNow();
    out.push(performance.now() - t0);
  }
  return out;
}"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(data_dir: Path, log: Path) -> tuple[subprocess.Popen, str]:
    import httpx

    port = _free_port()
    env = {
        **os.environ,
        "NBRDF_DATA_DIR": str(data_dir),
        "NBRDF_DB_PATH": str(log.with_suffix(".db")),
    }
    nbrdf = Path(sys.executable).with_name("nbrdf")
    proc = subprocess.Popen(
        [str(nbrdf), "serve", "--port", str(port), "--log-level", "warning"],
        cwd=REPO, env=env, stdout=open(log, "wb"), stderr=subprocess.STDOUT,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    for _ in range(600):
        try:
            if httpx.get(url + "/api/health", timeout=2).status_code == 200:
                return proc, url
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    raise SystemExit(f"server did not start: {log.read_text()}")


def _summary(times: list[float]) -> dict:
    s = sorted(times)
    return {
        "median_ms": statistics.median(s),
        "p90_ms": s[int(0.9 * (len(s) - 1))],
        "min_ms": s[0],
        "n": len(s),
    }


def _steps(page, input_sel: str, canvas_sel: str, values, attrs=("data-rendered",)):
    """Per value: milliseconds from the input event to each attribute's change."""
    return [page.evaluate(STEP_JS, [input_sel, canvas_sel, v, list(attrs)]) for v in values]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=20, help="frames per variant and size")
    ap.add_argument("--data-dir", type=Path, default=REPO / "data", help="fetched data dir")
    ap.add_argument("--material", default="gold-metallic-paint")
    ap.add_argument("--out", type=Path, default=RESULTS / "web_webgl.json")
    ap.add_argument(
        "--gpu",
        action="store_true",
        help="let Chromium use the machine's GPU (ANGLE's default backend) instead of forcing "
        "SwiftShader: the 60 fps at 512x512 check; the JSON's renderer says what ran",
    )
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright
    from tqdm import tqdm

    RESULTS.mkdir(parents=True, exist_ok=True)
    log = Path("/tmp") / f"bench_webgl_{os.getpid()}.log"
    proc, url = _serve(args.data_dir, log)
    out: dict = {"command": "python -m benchmarks webgl " + " ".join(argv or sys.argv[1:])}
    out["machine"] = {"cpus": os.cpu_count(), "platform": platform.platform()}
    try:
        with sync_playwright() as p:
            flags = CHROMIUM_ARGS
            if args.gpu:
                flags = [f for f in CHROMIUM_ARGS if "swiftshader" not in f]
                flags += ["--ignore-gpu-blocklist", "--enable-gpu-rasterization"]
            browser = p.chromium.launch(executable_path=CHROMIUM, args=flags)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(url + "/harness.html")
            frames = {}
            jobs = [(v, s) for s in (256, 512) for v in ("loop", "unrolled", "texture", "baked")]
            for variant, size in tqdm(jobs, desc="frames"):
                r = page.evaluate(FRAMES_JS, [args.material, size, variant, args.repeats])
                out["renderer"] = r["renderer"]
                frames[f"{variant}@{size}"] = {"first_draw_ms": r["first"], **_summary(r["times"])}
            out["frames"] = frames
            baked512 = frames["baked@512"]["median_ms"]
            out["fps_512_baked"] = {
                "fps": 1000.0 / baked512 if baked512 > 0 else None,
                "goal": "60 fps at 512x512 on a GPU",
                "on_a_gpu": "swiftshader" not in out["renderer"].lower(),
            }
            a, b = "blue-acrylic", args.material
            page.goto(f"{url}/?a={a}&b={b}&t=0", wait_until="commit")
            page.wait_for_function("document.body.dataset.ready === '1'")
            page.wait_for_timeout(500)
            values = [round(0.05 * k, 2) for k in range(1, 21)]
            both = ("data-preview", "data-rendered")
            if not page.is_checked("#interp-show-weights"):
                page.check("#interp-show-weights")
            steps = _steps(page, "#interp-t", "#interp-weights", values, both)
            out["slider_step_weights"] = {
                "preview (half resolution)": _summary([x[0] for x in steps]),
                "full resolution, baked (after 150 ms still)": _summary([x[1] for x in steps]),
            }
            health = page.evaluate("fetch('/api/health').then(r => r.json())")
            if health.get("loaded", {}).get("bundle"):
                page.uncheck("#interp-show-weights")  # the latent view alone, as by default
                page.wait_for_function("window.nbrdf.interp.grid.size === 101")
                steps = _steps(page, "#interp-t", "#interp-latent", values, both)
                out["slider_step_latent"] = {
                    "preview (half resolution)": _summary([x[0] for x in steps]),
                    "full resolution, baked (after 150 ms still)": _summary([x[1] for x in steps]),
                }
                # the same steps before the slider's positions are decoded ahead (a deep link's
                # t, a third material): one POST /api/interpolate round trip per step
                page.evaluate("window.nbrdf.interp.grid.clear()")
                steps = _steps(page, "#interp-t", "#interp-latent", values[::-1], both)
                out["slider_step_latent"]["preview, a server round trip per step"] = _summary(
                    [x[0] for x in steps]
                )
            else:
                out["slider_step_latent"] = "not measured: the server has no autoencoder bundle"
            spaces = (
                ["weights", "latent"] if health.get("loaded", {}).get("bundle") else ["weights"]
            )
            for space in spaces:
                work = page.evaluate(WORK_JS, [a, b, space, values])
                out[f"slider_step_{space}"]["work only (no compositor)"] = _summary(work)
            out["environment"] = _environment(page, url)
            page.goto(f"{url}/?material={b}", wait_until="commit")
            page.wait_for_function(
                "(document.querySelector('#sphere').dataset.variant || '') === 'baked'"
            )
            light = _steps(page, "#light-theta", "#sphere", [20 + 2 * k for k in range(20)])
            out["light_step_baked"] = _summary([x[0] for x in light])
            idle = page.evaluate(
                "async (n) => { const o = [];"
                " for (let k = 0; k < n; k++) { const t = performance.now();"
                " await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));"
                " o.push(performance.now() - t); } return o; }",
                args.repeats,
            )
            out["two_animation_frames_idle"] = _summary(idle)
            out["draw_and_present_baked"] = _summary(page.evaluate(PRESENT_JS, args.repeats))
            browser.close()
    finally:
        proc.terminate()
        proc.wait(15)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    _chart(out, args.out.with_suffix(".png"))
    print(json.dumps(out, indent=1))
    return 0


def _environment(page, url: str, name: str = "blue-acrylic", size: int = 64) -> dict | str:
    """RMSE (8-bit levels) at 16..256 samples per pixel, importance vs cosine sampling, against
    a 2048-sample importance-sampled reference; and the time per 16-sample pass."""
    import httpx
    import numpy as np

    r = httpx.get(f"{url}/api/materials/{name}/importance-sampling?model=ggx")
    if r.status_code != 200:
        return f"not measured: no importance-sampling parameters ({r.status_code})"
    p = r.json()["parameters"]
    smp = {"alpha": p["alpha"], "weight": p["weight"]}

    def env(frames, sampling, seed=0):
        t0 = time.perf_counter()
        _, b64 = page.evaluate(ENV_JS, [name, size, frames, sampling, seed])
        return decode(b64, size).astype(np.float64), (time.perf_counter() - t0) / frames

    ref, _ = env(128, smp)
    out = {"material": name, "size": size, "parameters": smp, "rmse": {}}
    for frames in (1, 4, 16):
        row = {}
        for label, s in (("importance", smp), ("cosine", None)):
            img, per_pass = env(frames, s, 10_000)
            row[label] = float(np.sqrt(((img - ref) ** 2).mean()))
            row[f"{label}_ms_per_16_samples"] = per_pass * 1000
        out["rmse"][f"{16 * frames} spp"] = row
    return out


def _chart(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    names = list(out["frames"])
    med = [out["frames"][n]["median_ms"] for n in names]
    ax.bar(names, med, color=["#3e63dd" if "256" in n else "#30a46c" for n in names])
    ax.axhline(20, color="#e5484d", ls="--", label="goal: 256x256 in 20 ms")
    ax.set_yscale("log")
    ax.set_ylabel("median frame time (ms, log)")
    ax.set_title(f"WebGL2 sphere, {out.get('renderer', '')[:60]}", fontsize=9)
    ax.tick_params(axis="x", rotation=45)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
