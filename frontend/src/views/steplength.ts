// Step length calibration (section 3.1.2): Weinberg's k fitted on a walk of known length,
// start to end, by the server (the same fit as `pdr calibrate --distance`), with the
// settings the walk is analysed with; the k can be kept in a settings profile.
import type { StepLengthFit } from "../api/client";
import { type Context, defaultRecording } from "../context";
import { button, describe, h, labelled, markField, notify, options } from "../ui/dom";
import { profileNameProblem } from "../ui/text";
import { checkNumber, type NumberRange } from "../ui/number";
import { withValue } from "../state/settings";
import { profileOptions } from "./common";

/** The distance field's range: what the server takes (m). */
const DISTANCE: NumberRange = { min: 0, minExclusive: true, max: 1e5, maxExclusive: false, unit: "m" };

/** The typed distance walked (m), or why it is not one. */
export function checkDistance(text: string): { ok: true; metres: number } | { ok: false; error: string } {
  const checked = checkNumber(text, DISTANCE);
  if (checked.ok) return { ok: true, metres: checked.value };
  return { ok: false, error: checked.error.startsWith("enter") ? "Enter the distance walked in metres." : `The distance ${checked.error}.` };
}

export class StepLengthPanel {
  readonly element: HTMLElement;
  private walk = h("select", {});
  private distance = h("input", { type: "text", inputMode: "decimal", value: "40" });
  private distanceNote = h("p", { className: "error small", id: "k-distance-note" });
  private base = h("select", {});
  private result = h("output", { "aria-label": "Fitted k" });
  private profileName = h("input", { type: "text", maxlength: 80 });
  /** The last fit, with the profile its walk was analysed with ("": the default preset). */
  private fitted: { fit: StepLengthFit; base: string } | null = null;
  /** Counts fits asked for: an answer to an older one is dropped. */
  private asked = 0;

  constructor(private readonly ctx: Context) {
    this.distance.setAttribute("aria-describedby", this.distanceNote.id);
    const fillWalks = (): void => options(this.walk, ctx.recordings.map((r) => ({ value: r.id, label: r.name })));
    const fillBases = (): void => profileOptions(this.base, ctx, "(default preset)", { prefix: "profile: " });
    ctx.on("recordings", fillWalks);
    ctx.on("profiles", fillBases);
    fillWalks();
    fillBases();
    this.walk.addEventListener("change", () => this.followWalk());
    this.base.addEventListener("change", () => {
      this.nameAfterBase();
      this.forget();
    });
    this.distance.addEventListener("input", () => this.forget());
    this.element = h(
      "section",
      { className: "panel", "aria-label": "Step length calibration" },
      h("h2", {}, "Step length (Weinberg's k)"),
      h("p", { className: "muted small" }, "A walk of known length, start to end: k makes its steps add up to the distance (thesis section 3.1.2)."),
      labelled("Walk", this.walk),
      labelled("Distance walked (m)", this.distance),
      this.distanceNote,
      labelled("Analysed with", this.base),
      button("Fit k", () => void this.fit()),
      h("p", {}, this.result),
      labelled("Profile to keep k in", this.profileName),
      button("Save k to profile", () => void this.save()),
    );
  }

  /** A walk with a walker's profile is analysed with it, and its k kept there. */
  show(): void {
    if (this.fitted || this.result.textContent) return;
    this.walk.value = defaultRecording(this.ctx.recordings)?.id ?? this.walk.value;
    this.followWalk();
  }

  private followWalk(): void {
    this.base.value = this.ctx.walkerProfile(this.walk.value) ?? "";
    this.nameAfterBase();
    this.forget();
  }

  /** Another walk, distance or base: the fit shown is not of them (and a late answer is
   * dropped). */
  private forget(): void {
    this.asked += 1;
    this.fitted = null;
    this.result.textContent = "";
  }

  private nameAfterBase(): void {
    this.profileName.value = this.ctx.profiles.find((p) => p.id === this.base.value)?.name ?? "step-length";
  }

  private async fit(): Promise<void> {
    const distance = checkDistance(this.distance.value);
    markField(this.distance, this.distanceNote, distance.ok ? null : distance.error);
    if (!distance.ok) return;
    this.forget();
    const ask = this.asked;
    const base = this.base.value;
    this.result.textContent = "Fitting…";
    try {
      const fit = await this.ctx.client.stepLengthFit(this.walk.value, { distance_m: distance.metres, ...(base ? { profile: base } : {}) });
      if (ask !== this.asked) return;
      this.fitted = { fit, base };
      this.result.textContent = fit.report;
    } catch (e) {
      if (ask === this.asked) this.result.textContent = `Not fitted: ${describe(e)}`;
    }
  }

  private async save(): Promise<void> {
    if (!this.fitted) return notify("Fit k on a walk first.", "error");
    const { fit: fitted, base } = this.fitted;
    const name = this.profileName.value.trim();
    const badName = profileNameProblem(name);
    if (badName) return notify(badName, "error");
    // a profile of that name keeps its other settings and takes the new k; a new one is the
    // profile the walk was analysed with (its mounting and step detection gave the k) and k
    const existing = this.ctx.profileNamed(name);
    const from = existing ?? this.ctx.profiles.find((p) => p.id === base);
    if (existing && !window.confirm(`Change k of the saved profile ${name} to ${fitted.k.toFixed(4)}? Its other settings stay as they are; give another name to keep it as it is.`)) return;
    try {
      const settings = withValue(from?.settings ?? { preset: "default" }, "step_length.k", fitted.k);
      const row = await this.ctx.client.saveProfile(name, settings, existing?.id);
      await this.ctx.refreshProfiles();
      notify(existing ? `Updated k of profile ${row.name} to ${fitted.k.toFixed(4)}` : `Saved profile ${row.name} with k = ${fitted.k.toFixed(4)}`);
    } catch (e) {
      notify(`The profile was not saved: ${describe(e)}`, "error");
    }
  }
}
