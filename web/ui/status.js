// @ts-check
/** Errors and loading states shown in the page (not only in the console). */

const box = () => /** @type {HTMLElement} */ (document.getElementById("errors"));

/** @param {unknown} e */
export function message(e) {
  return e instanceof Error ? e.message : String(e);
}

/**
 * Show an error in the page's alert area (deduplicated; each can be dismissed).
 * @param {unknown} e @param {string} [context]
 */
export function showError(e, context = "") {
  const text = context ? `${context}: ${message(e)}` : message(e);
  const el = box();
  if (!el) return;
  for (const li of el.querySelectorAll("li")) if (li.dataset.text === text) return;
  const li = document.createElement("li");
  li.dataset.text = text;
  li.textContent = text;
  const x = document.createElement("button");
  x.type = "button";
  x.textContent = "×";
  x.setAttribute("aria-label", "dismiss");
  x.addEventListener("click", () => li.remove());
  li.append(" ", x);
  el.append(li);
  el.hidden = false;
}

/** Show a non-fatal message inside an element (e.g. a panel whose endpoint is unavailable). */
export function note(/** @type {HTMLElement} */ el, /** @type {string} */ text, kind = "info") {
  el.textContent = text;
  el.className = `note ${kind}`;
  el.hidden = !text;
}

/**
 * Mark `el` busy while `promise` runs.
 * @template T @param {HTMLElement} el @param {Promise<T>} promise @returns {Promise<T>}
 */
export async function busy(el, promise) {
  el.setAttribute("aria-busy", "true");
  el.classList.add("loading");
  try {
    return await promise;
  } finally {
    el.removeAttribute("aria-busy");
    el.classList.remove("loading");
  }
}
