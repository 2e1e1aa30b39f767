"use strict";
// The live page of one job: every snapshot the server pushes (server-sent events) redraws the
// table of runs; the stream ends with the job.
const JOB = document.getElementById("job-script").dataset.job;
let updates = 0;

function render(snap) {
  updates += 1;
  document.body.dataset.updates = String(updates);
  const job = snap.job;
  const state = document.getElementById("job-state");
  state.textContent = job.state; state.className = "state " + job.state;
  document.getElementById("job-progress").textContent =
    snap.finished_runs + " of " + snap.total_runs + " runs finished" +
    (snap.not_run ? ", " + snap.not_run + " not run" : "");
  document.getElementById("job-message").textContent = job.message || "";
  const report = document.getElementById("report-link");
  if (job.report) { report.href = job.report; report.hidden = false; }
  const cancel = document.getElementById("cancel");
  if (cancel) cancel.hidden = ["done", "failed", "cancelled"].includes(job.state);
  const body = document.querySelector("#runs tbody");
  body.replaceChildren();
  for (const r of snap.runs) {
    const tr = document.createElement("tr");
    tr.dataset.run = r.run; tr.dataset.state = r.state;
    cell(tr, r.run);
    const state = cell(tr, r.state, "state " + r.state);
    if (r.reason) state.title = r.reason;  // why a run failed or timed out
    cell(tr, r.player_state);
    cell(tr, typeof r.progress === "number" ? Math.round(100 * r.progress) + " %" : null, "num");
    cell(tr, r.scans_sent, "num"); cell(tr, r.scans_processed, "num");
    cell(tr, r.maps, "num"); cell(tr, fmt(r.ate_rmse, 3), "num");
    cell(tr, fmt(r.occupied_proportion, 4), "num"); cell(tr, fmt(r.map_update_rate, 2), "num");
    cell(tr, fmt(r.sim_time, 1), "num");
    body.appendChild(tr);
  }
}

const source = new EventSource("/api/jobs/" + JOB + "/events");
const status = document.getElementById("live-status");
source.addEventListener("open", () => { status.textContent = "live"; });
source.addEventListener("snapshot", ev => render(JSON.parse(ev.data)));
source.addEventListener("end", () => { status.textContent = "finished"; source.close(); });
source.addEventListener("error", () => { if (source.readyState !== 2) status.textContent = "reconnecting…"; });

const cancelButton = document.getElementById("cancel");
if (cancelButton) cancelButton.addEventListener("click", async () => {
  try { await api("POST", "/api/jobs/" + JOB + "/cancel"); }
  catch (e) { document.getElementById("job-message").textContent = e.message; }
});
