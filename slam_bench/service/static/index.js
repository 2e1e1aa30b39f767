"use strict";
// The library, the algorithms, the job list; the submit and upload forms (sent with fetch and
// the session's CSRF token).

async function loadSequences() {
  const data = await api("GET", "/api/sequences");
  const body = document.querySelector("#sequences tbody");
  body.replaceChildren();
  let pending = false;
  for (const s of data.sequences) {
    const tr = document.createElement("tr");
    const td = document.createElement("td");
    if (!s.error && !s.pending) {
      const box = document.createElement("input");
      box.type = "checkbox"; box.className = "pick-sequence"; box.value = s.ref;
      box.dataset.name = s.name.replace(/[^A-Za-z0-9_.-]/g, "_");
      td.appendChild(box);
    }
    tr.appendChild(td);
    cell(tr, s.ref);
    if (s.pending) { pending = true; cell(tr, "reading…"); }
    else if (s.error) { cell(tr, "unreadable: " + s.error, "error"); }
    else {
      cell(tr, s.format); cell(tr, s.scans, "num"); cell(tr, fmt(s.duration_s, 1), "num");
      cell(tr, s.path_length_m === null ? null : fmt(s.path_length_m, 1) + " (" + s.path_length_from + ")", "num");
      cell(tr, s.reference ? "yes" : "no"); cell(tr, s.relations ? "yes" : "no");
    }
    body.appendChild(tr);
  }
  if (pending) setTimeout(loadSequences, 2000);
}

async function loadAlgorithms() {
  const data = await api("GET", "/api/algorithms");
  const ul = document.getElementById("algorithms");
  ul.replaceChildren();
  for (const a of data.algorithms) {
    const li = document.createElement("li");
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox"; box.className = "pick-algorithm"; box.value = a.name;
    label.append(box, " " + a.name + " (" + a.kind + ")");
    li.appendChild(label);
    ul.appendChild(li);
  }
}

async function loadJobs() {
  const data = await api("GET", "/api/jobs");
  const body = document.querySelector("#jobs-table tbody");
  body.replaceChildren();
  for (const j of data.jobs) {
    const tr = document.createElement("tr");
    const td = document.createElement("td");
    const a = document.createElement("a");
    a.href = "/jobs/" + j.id; a.textContent = "#" + j.id;
    td.appendChild(a); tr.appendChild(td);
    cell(tr, j.owner); cell(tr, j.state, "state " + j.state); cell(tr, j.runs, "num");
    cell(tr, new Date(j.created * 1000).toLocaleString()); cell(tr, j.message);
    body.appendChild(tr);
  }
}

async function submitJob(ev) {
  ev.preventDefault();
  const msg = document.getElementById("submit-message");
  const yaml = document.getElementById("yaml").value.trim();
  try {
    let job;
    if (yaml) {
      job = await api("POST", "/api/jobs", yaml, {"Content-Type": "application/yaml"});
    } else {
      const seqs = Array.from(document.querySelectorAll(".pick-sequence:checked"))
        .map(b => ({name: b.dataset.name, path: b.value}));
      const algs = Array.from(document.querySelectorAll(".pick-algorithm:checked")).map(b => b.value);
      const config = {
        iterations: Number(document.getElementById("iterations").value),
        jobs: Number(document.getElementById("jobs").value),
        rate: Number(document.getElementById("rate").value),
        sequences: seqs, algorithms: algs,
      };
      job = await api("POST", "/api/jobs", JSON.stringify(config), {"Content-Type": "application/json"});
    }
    say(msg, "job " + job.id + " queued", true);
    window.location.href = "/jobs/" + job.id;
  } catch (e) { say(msg, e.message, false); }
}

async function upload(ev) {
  ev.preventDefault();
  const msg = document.getElementById("upload-message");
  const form = new FormData();
  form.append("name", document.getElementById("upload-name").value);
  for (const part of ["log", "reference", "relations"]) {
    const input = document.getElementById("upload-" + part);
    if (input.files.length) form.append(part, input.files[0]);
  }
  say(msg, "uploading…", true);
  try {
    const s = await api("POST", "/api/uploads", form);
    say(msg, "accepted " + s.ref + ": " + s.scans + " scans, " + fmt(s.duration_s, 1) + " s", true);
    await loadSequences();
  } catch (e) { say(msg, e.message, false); }
}

const submitForm = document.getElementById("submit-form");
if (submitForm) submitForm.addEventListener("submit", submitJob);
const uploadForm = document.getElementById("upload-form");
if (uploadForm) uploadForm.addEventListener("submit", upload);
loadSequences(); loadAlgorithms(); loadJobs();
setInterval(loadJobs, 3000);
