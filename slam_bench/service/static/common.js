"use strict";
// Shared by the pages: the CSRF token of this session and fetch() that sends it.
const CSRF = document.querySelector('meta[name="csrf-token"]').content;

async function api(method, url, body, headers) {
  const h = Object.assign({"X-CSRF-Token": CSRF}, headers || {});
  const res = await fetch(url, {method, body, headers: h, credentials: "same-origin"});
  let data = null;
  try { data = await res.json(); } catch (e) { data = {error: res.statusText}; }
  if (!res.ok) throw new Error((data && data.error) || res.statusText);
  return data;
}

function cell(tr, text, cls) {
  const td = document.createElement("td");
  td.textContent = text === null || text === undefined ? "–" : String(text);
  if (cls) td.className = cls;
  tr.appendChild(td);
  return td;
}

function fmt(v, digits) {
  return typeof v === "number" ? v.toFixed(digits) : v;
}

function say(el, text, good) {
  el.textContent = text;
  el.className = "message " + (good ? "good" : "bad");
}
