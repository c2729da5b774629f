// The dashboard: a header with the views and the operator token, and one view at a time
// (chosen by the URL hash: #/monitor, #/replay, #/tuning, #/maps, #/calibration, #/results).
import "./styles.css";
import { Client, sessionToken } from "./api/client";
import { Context } from "./context";
import { type Address, formatAddress, parseAddress } from "./state/address";
import { button, describe, h, notify } from "./ui/dom";
import { CalibrationView } from "./views/calibration";
import { MapsView } from "./views/maps";
import { MonitorView } from "./views/monitor";
import { ReplayView } from "./views/replay";
import { ResultsView } from "./views/results";
import { TuningView } from "./views/tuning";

interface View {
  readonly element: HTMLElement;
  show(): void;
  hide(): void;
}

const ROUTES = [
  ["monitor", "Monitor"],
  ["replay", "Replay"],
  ["tuning", "Tuning"],
  ["maps", "Maps"],
  ["calibration", "Calibration"],
  ["results", "Results"],
] as const;
type Route = (typeof ROUTES)[number][0];

function tokenFromHash(): string | null {
  const m = /[#&]token=([^&]+)/.exec(window.location.hash);
  return m ? decodeURIComponent(m[1]!) : null;
}

function main(): void {
  const token = sessionToken();
  const fromHash = tokenFromHash();
  if (fromHash) {
    token.set(fromHash);
    history.replaceState(null, "", window.location.pathname + "#/replay");
  }
  const client = new Client("", token);
  const ctx = new Context(client);
  const views: Record<Route, View> = {
    monitor: new MonitorView(ctx),
    replay: new ReplayView(ctx),
    tuning: new TuningView(ctx),
    maps: new MapsView(ctx),
    calibration: new CalibrationView(ctx),
    results: new ResultsView(ctx),
  };
  const links = ROUTES.map(([id, label]) => h("a", { href: `#/${id}`, "data-route": id }, label));
  const tokenInput = h("input", { type: "password", id: "operator-token", autocomplete: "off", placeholder: "needed for changes", value: token.get() });
  const tokenState = h("span", { className: "muted small", "aria-live": "polite", "aria-label": "Operator token state" }, token.get() ? "set" : "not set");
  let checks = 0;
  /** Keep the token and ask the server whether it is the operator's, so a wrong one is
   * found now, not at the first change. */
  const saveToken = (): void => {
    const value = tokenInput.value.trim();
    token.set(value);
    const check = ++checks;
    tokenState.textContent = value ? "checking…" : "not set";
    tokenState.dataset.state = value ? "checking" : "unset";
    if (!value) return;
    void client.checkToken().then((verdict) => {
      if (check !== checks) return;
      tokenState.textContent = { right: "accepted", wrong: "wrong token", unknown: "set (the server did not answer)" }[verdict];
      tokenState.dataset.state = verdict;
      if (verdict === "wrong") notify("The server refused this operator token: it is the one `pdr serve` printed at start, or PDR_OPERATOR_TOKEN.", "error");
    });
  };
  if (token.get()) saveToken(); // one kept from before this page (a reload) is checked too
  tokenInput.addEventListener("change", saveToken);
  tokenInput.addEventListener("keydown", (e) => {
    if (e.key === "Enter") saveToken();
  });
  const header = h(
    "header",
    { className: "top" },
    h("h1", {}, "PDR console"),
    h("nav", { "aria-label": "Views" }, ...links),
    h("div", { className: "token" }, h("label", { for: "operator-token" }, "Operator token"), tokenInput, button("Set", saveToken, { "aria-label": "Save operator token" }), tokenState),
  );
  const mainEl = h("main", { id: "main" });
  document.getElementById("app")!.append(header, mainEl);
  for (const v of Object.values(views)) {
    v.element.hidden = true;
    mainEl.append(v.element);
  }
  let current: Route | null = null;
  /** The recording and map the address names, where they exist. */
  const selectFromAddress = ({ recording, map }: Address): void => {
    const rec = recording && ctx.recordings.some((r) => r.id === recording) ? recording : ctx.recordingId;
    // the address names a map only when the operator chose it (else the map follows the recording)
    const known = map === null || (map !== undefined && ctx.maps.some((m) => m.id === map));
    ctx.select(rec, known ? map : undefined);
  };
  const keepAddress = (): void => history.replaceState(null, "", formatAddress(current ?? "replay", ctx.recordingId, ctx.mapChosen ? ctx.mapId : undefined));
  ctx.on("selection", keepAddress);
  const route = (): void => {
    const address = parseAddress(window.location.hash);
    const name = (address.view ?? "replay") as Route;
    const next: Route = name in views ? name : "replay";
    const previous = current;
    current = next;  // before the selection: its address names this view
    selectFromAddress(address);
    if (next === previous) return keepAddress();
    if (previous) {
      views[previous].hide();
      views[previous].element.hidden = true;
    }
    views[next].element.hidden = false;
    views[next].show();
    for (const a of links) {
      if (a.dataset.route === next) a.setAttribute("aria-current", "page");
      else a.removeAttribute("aria-current");
    }
    document.title = `PDR console · ${ROUTES.find(([id]) => id === next)![1]}`;
    keepAddress();
  };
  window.addEventListener("hashchange", route);
  Promise.allSettled([ctx.refreshRecordings(), ctx.refreshMaps(), ctx.refreshProfiles()]).then((results) => {
    const failed = results.find((r) => r.status === "rejected") as PromiseRejectedResult | undefined;
    if (failed) notify(`The server did not answer: ${describe(failed.reason)}`, "error");
    route();
    (views.monitor as MonitorView).connect();
  });
}

main();
