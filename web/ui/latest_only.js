/**
 * One request at a time, the latest wins: while a job runs, newer jobs replace the one waiting,
 * so a slider dragged faster than the server answers sends at most one request behind the
 * current one and never shows an older answer after a newer one.
 * @template J
 */
export class LatestOnly {
  /** @param {(job: J) => Promise<void>} run */
  constructor(run) {
    this.run = run;
    /** @type {J | null} the latest job waiting */
    this.next = null;
    this.busy = false;
  }

  /** Queue ``job`` (replacing any waiting one); starts the loop when idle. @param {J} job */
  push(job) {
    this.next = job;
    if (!this.busy) this._drain();
  }

  /** Drop the waiting job (a newer answer came from elsewhere). */
  drop() {
    this.next = null;
  }

  async _drain() {
    this.busy = true;
    try {
      for (let job = this.next; job; job = this.next) {
        this.next = null;
        await this.run(job);
      }
    } finally {
      this.busy = false;
    }
  }
}
