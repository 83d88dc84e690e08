// The live stations page: server-sent events from /api/stations/events redraw the cards;
// a command form posts to /api/stations/NAME/commands and shows the station's reply.
// Every value is put in as text (textContent), never as markup: a station's state is input.
"use strict";
const list = document.getElementById("stations");
const none = document.getElementById("no-stations");
const linkState = document.getElementById("link-state");
const tpl = document.getElementById("station-card");
const cards = new Map();

function fmt(v, digits, unit) {
  return (v === null || v === undefined) ? "—" : v.toFixed(digits) + (unit || "");
}
function clock(s) {
  if (s === null || s === undefined) return "—";
  const m = Math.floor(s / 60), r = Math.floor(s % 60);
  return m + ":" + String(r).padStart(2, "0");
}
function card(name) {
  let c = cards.get(name);
  if (c) return c;
  c = tpl.content.firstElementChild.cloneNode(true);
  c.dataset.station = name;
  c.querySelector(".name").textContent = name;
  const form = c.querySelector("form.command");
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const input = form.elements.command;
    const reply = c.querySelector(".reply");
    reply.className = "reply";
    reply.textContent = "sending…";
    try {
      const r = await fetch("/api/stations/" + encodeURIComponent(name) + "/commands", {
        method: "POST", headers: {"content-type": "application/json"},
        body: JSON.stringify({command: input.value})});
      const body = await r.json();
      reply.className = "reply " + (body.ok ? "ok" : "refused");
      reply.textContent = body.ok ? ("done at t = " + fmt(body.t, 2, " s") + ": " + body.text)
                                  : ("refused: " + body.error);
      if (body.ok) input.value = "";
    } catch (e) {
      reply.className = "reply refused";
      reply.textContent = "no answer from the server";
    }
  });
  cards.set(name, c);
  list.appendChild(c);
  return c;
}
function draw(stations) {
  const seen = new Set();
  for (const s of stations) {
    seen.add(s.station);
    const c = card(s.station);
    const st = s.state;
    const ex = st && st.exercise;
    let badge = !s.online ? "offline" : (!st ? "idle" : (st.failsafe ? "failsafe" : (ex && ex.state !== "running" ? ex.state : st.state)));
    const b = c.querySelector(".badge");
    b.textContent = badge.toUpperCase();
    b.className = "badge " + badge;
    c.classList.toggle("offline", !s.online);
    c.querySelector(".who").textContent = "trainee " + (s.trainee || "—");
    c.querySelector(".exercise").textContent = st ? (st.name || "—") : "—";
    c.querySelector(".objective").textContent = ex ? ((ex.objective || "—") + (ex.progress ? " · " + ex.progress : "")) : "—";
    c.querySelector(".time").textContent = st ? clock(st.t) : "—";
    c.querySelector(".left").textContent = ex ? clock(ex.time_left) : "—";
    c.querySelector(".depth").textContent = st ? fmt(st.z, 2, " m") + " (Z_d " + fmt(st.depth_ref, 2, " m") + ")" : "—";
    c.querySelector(".heading").textContent = st ? fmt(st.heading, 0, "°") : "—";
    c.querySelector(".input").textContent = st ? (st.input || "—") : "—";
    const ul = c.querySelector(".events");
    ul.replaceChildren(...((st && st.events) || []).slice().reverse().map(e => {
      const li = document.createElement("li");
      li.textContent = fmt(e[0], 1, " s") + " " + e[1] + ": " + e[2];
      return li;
    }));
    c.querySelector("form.command").hidden = !(s.online && s.instructor);
  }
  for (const [name, c] of cards) {
    if (!seen.has(name)) { c.remove(); cards.delete(name); }
  }
  none.hidden = stations.length > 0;
}
function connect() {
  const es = new EventSource("/api/stations/events");
  es.onopen = () => { linkState.textContent = "live"; };
  es.onmessage = (ev) => { draw(JSON.parse(ev.data)); linkState.textContent = "live · updated " + new Date().toLocaleTimeString(); };
  es.onerror = () => { linkState.textContent = "connection to the server lost, retrying…"; };
}
connect();
