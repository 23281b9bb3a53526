// @ts-check
/** WebGL2 context creation and program compilation with errors that say what failed. */

/** An error from WebGL (no context, a shader that does not compile, a lost context). */
export class GLError extends Error {
  /** @param {string} message */
  constructor(message) {
    super(message);
    this.name = "GLError";
  }
}

/**
 * @param {HTMLCanvasElement | OffscreenCanvas} canvas
 * @param {WebGLContextAttributes} [attrs]
 * @returns {WebGL2RenderingContext}
 */
export function createContext(canvas, attrs = {}) {
  const gl = /** @type {WebGL2RenderingContext | null} */ (
    canvas.getContext("webgl2", { antialias: false, premultipliedAlpha: false, preserveDrawingBuffer: true, ...attrs })
  );
  if (!gl) throw new GLError("this browser has no WebGL2: the live sphere needs it (try a current Chrome, Firefox or Safari)");
  return gl;
}

/**
 * @param {WebGL2RenderingContext} gl @param {number} type @param {string} source @param {string} what
 */
function compile(gl, type, source, what) {
  const sh = gl.createShader(type);
  if (!sh) throw new GLError(`cannot create the ${what} shader (context lost?)`);
  gl.shaderSource(sh, source);
  gl.compileShader(sh);
  if (!gl.getShaderParameter(sh, gl.COMPILE_STATUS)) {
    const log = gl.getShaderInfoLog(sh) || "(no log)";
    gl.deleteShader(sh);
    throw new GLError(`the ${what} shader does not compile: ${log.trim()}`);
  }
  return sh;
}

/**
 * Compile and link a program.
 * @param {WebGL2RenderingContext} gl @param {string} vertex @param {string} fragment
 * @returns {WebGLProgram}
 */
export function linkProgram(gl, vertex, fragment) {
  const vs = compile(gl, gl.VERTEX_SHADER, vertex, "vertex");
  const fs = compile(gl, gl.FRAGMENT_SHADER, fragment, "fragment");
  const prog = gl.createProgram();
  if (!prog) throw new GLError("cannot create a program (context lost?)");
  gl.attachShader(prog, vs);
  gl.attachShader(prog, fs);
  gl.linkProgram(prog);
  gl.deleteShader(vs);
  gl.deleteShader(fs);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
    const log = gl.getProgramInfoLog(prog) || "(no log)";
    gl.deleteProgram(prog);
    throw new GLError(`the program does not link: ${log.trim()}`);
  }
  return prog;
}

/** A vertex shader drawing one full-screen triangle (no buffers needed). */
export const FULLSCREEN_VS = `#version 300 es
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
`;

/**
 * Read the bound framebuffer as RGBA8, rows top to bottom (image order).
 * @param {WebGL2RenderingContext} gl @param {number} width @param {number} height
 * @returns {Uint8Array}
 */
export function readImage(gl, width, height) {
  const px = new Uint8Array(width * height * 4);
  gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const out = new Uint8Array(px.length);
  const row = width * 4;
  for (let i = 0; i < height; i++) out.set(px.subarray((height - 1 - i) * row, (height - i) * row), i * row);
  return out;
}

/** @param {WebGL2RenderingContext} gl @param {string} what */
export function checkError(gl, what) {
  const err = gl.getError();
  if (err !== gl.NO_ERROR) throw new GLError(`WebGL error 0x${err.toString(16)} during ${what}`);
}
