// The replay page: draws the record written into the page (#replay-data); it simulates nothing.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("replay-data").textContent);
  const record = data.record, frames = data.frames, layout = frames.layout, end = frames.end;
  const N = record.iterations;
  const GROUP_COLOURS = ["#cc79a7", "#56b4e9", "#f0e442", "#009e73", "#e69f00", "#0072b2", "#d55e00"];
  let frame = 0, timer = null;

  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attrs || {})) {
      if (key === "class") node.className = value; else node.setAttribute(key, value);
    }
    for (const child of children) node.append(child);
    return node;
  }
  const fmt = (x, digits) => Number(x).toFixed(digits === undefined ? 3 : digits);
  const subenvOf = (i) => layout.subenv[i];
  const roomOfAction = (i, action) => layout.blocks[subenvOf(i)][0] + action - 1;
  const state = (f) => (f === 0 ? frames.start : frames.steps[f - 1].state);
  const beliefsAfter = (f) => (f === 0 ? frames.start.beliefs : record.trace[f - 1].beliefs);
  const endedAt = {};
  frames.steps.forEach((step, t) => step.ended.forEach((e) => { endedAt[e.agent] = { step: t + 1, reason: e.reason }; }));

  function condition(w, counts) {
    const n = counts[w], n0 = layout.initial_counts[w], l = data.options.l;
    const text = {
      equation: `N_w < l: ${n} < ${l}`,
      example: `N_w(0) − N_w ≥ l: ${n0} − ${n} ≥ ${l}`,
      half: `N_w < N_w(0)/2: ${n} < ${n0}/2`,
    }[data.options.reading];
    return `Eq. (12) (${data.options.reading}) ${text}`;
  }

  function drawBuilding(f) {
    const s = state(f), box = document.getElementById("building");
    box.replaceChildren();
    layout.blocks.forEach(([start, size], w) => {
      const holds = s.eq12[w];
      const when = f === 0 ? "before step 1" : `after step ${f}`;
      const counts = el("p", { class: "counts" },
        `${when}: N_w = ${s.counts[w]} of N_w(0) = ${layout.initial_counts[w]} agents left · `);
      counts.append(layout.coordinated
        ? el("span", { class: holds ? "holds" : "" }, `${condition(w, s.counts)}: ${holds ? "holds — every agent ends" : "does not hold"}`)
        : "Eq. (12) does not apply here (η = 1 and single = uncoordinated, A-191)");
      const rooms = el("div", { class: "rooms" });
      const home = el("div", { class: "room home", "data-room": "home" }, el("div", { class: "name" }, "home"));
      rooms.append(home);
      const cells = {};
      for (let k = 0; k < size; k++) {
        const room = start + k;
        const classes = ["room"];
        if (room === end.fire_room) classes.push("fire");
        if (f === N && room === end.claimed_room) classes.push("claimed");
        cells[room] = el("div", { class: classes.join(" "), "data-room": room }, el("div", { class: "name" }, String(room)));
        rooms.append(cells[room]);
      }
      s.locations.forEach((room, i) => {
        if (subenvOf(i) !== w) return;
        const chip = el("span", { class: s.active[i] ? "chip" : "chip ended", title: `agent ${i}` }, String(i));
        (room === null ? home : cells[room]).append(chip);
      });
      box.append(el("div", { class: "subenv" },
        el("h3", {}, `Sub-environment ${w}: rooms ${start}–${start + size - 1}`), counts, rooms));
    });
  }

  function drawEvents(f) {
    const list = document.getElementById("events");
    list.replaceChildren();
    if (f === 0) {
      list.append(el("li", {}, "Before step 1: every agent at the home of its sub-environment, half of its belief on u (A-031)."));
      return;
    }
    const step = record.trace[f - 1], ended = {};
    frames.steps[f - 1].ended.forEach((e) => { ended[e.agent] = e.reason; });
    step.actions.forEach((action, i) => {
      if (action === -1) return;
      let text = action === 0
        ? `agent ${i} plays end: ${data.endings[ended[i]]}`
        : `agent ${i} scouts room ${roomOfAction(i, action)} and sees ${data.observations[step.observations[i]]}`;
      if (action !== 0 && ended[i] === "cap") text += `; ${data.endings.cap}`;
      list.append(el("li", {}, text));
    });
  }

  function drawBeliefs(f) {
    const box = document.getElementById("beliefs"), after = beliefsAfter(f), s = state(f);
    const before = f === 0 ? null : frames.steps[f - 1].before;
    const groups = f === 0 ? [] : frames.steps[f - 1].groups;
    box.replaceChildren();
    after.forEach((belief, i) => {
      const w = subenvOf(i), start = layout.blocks[w][0];
      const group = groups.find((g) => g.includes(i));
      const observed = f > 0 && record.trace[f - 1].observations[i] !== -1;
      const received = f === 0 ? null : record.trace[f - 1].received;  // with message loss only
      const lost = group && received ? group.filter((j) => j !== i && !received[i][j]) : [];
      const note = f === 0 ? "initial belief"
        : group ? `consensus group of sub-environment ${w}: agents ${group.join(", ")}` +
          (lost.length ? ` (lost the messages of ${lost.join(", ")})` : "")
        : observed ? "observed, no one to agree with" : "did not observe this step";
      const bars = el("div", { class: "bars", role: "img", "aria-label": `belief of agent ${i}` });
      const labels = el("div", { class: "labels" });
      belief.forEach((value, k) => {
        const name = k === 0 ? "u" : String(start + k - 1);
        const entry = el("div", { class: "entry" });
        if (before) entry.append(el("div", { class: "bar before", style: `height:${100 * before[i][k]}%`, title: `${name}: ${fmt(before[i][k])} before consensus` }));
        entry.append(el("div", { class: "bar after", style: `height:${100 * value}%`, title: `${name}: ${fmt(value)} after consensus` }));
        bars.append(entry);
        labels.append(el("span", { class: k > 0 && start + k - 1 === end.fire_room ? "fire" : "" }, name));
      });
      const top = belief.indexOf(Math.max(...belief));
      const status = s.active[i] ? "active" : endedAt[i] ? `ended in step ${endedAt[i].step}: ${data.endings[endedAt[i].reason]}` : "ended";
      const card = { class: s.active[i] ? "agent" : "agent ended", "data-agent": i };
      if (group) card.style = `border-left: 6px solid ${GROUP_COLOURS[w % GROUP_COLOURS.length]}`;
      box.append(el("div", card,
        el("h3", {}, `agent ${i} · sub-environment ${w} · ${status}`),
        el("p", { class: "group" }, `${note}; largest: ${top === 0 ? "u" : "room " + (start + top - 1)} = ${fmt(belief[top])}`),
        bars, labels));
    });
  }

  function drawOutcome() {
    const success = end.success;
    const claim = end.claimed_room === null ? "no room (its largest belief is u)" : `room ${end.claimed_room}`;
    const who = end.claimant === null ? "no agent" : `agent ${end.claimant}`;
    const confidence = end.confidence === null ? "" : `, confidence ${fmt(end.confidence, 2)} (its largest belief over its second, A-062)`;
    document.getElementById("summary").replaceChildren(
      el("strong", {}, `${N} iterations`), " · ",
      el("span", { class: success ? "success" : "failure", id: "verdict" }, success ? "✔ success" : "✘ failure"),
      ` · ${who} claims ${claim}; the fire is in room ${end.fire_room}`);
    const list = el("ul", { class: "events" });
    Object.keys(endedAt).map(Number).sort((a, b) => a - b).forEach((i) => {
      list.append(el("li", {}, `agent ${i}: step ${endedAt[i].step}, ${data.endings[endedAt[i].reason]}`));
    });
    document.getElementById("outcome").replaceChildren(
      el("p", {}, el("strong", {}, `${N} iterations`), ` (global steps); the claimant is ${who}${confidence}; it claims ${claim}, the fire is in room ${end.fire_room}: `,
        el("span", { class: success ? "success" : "failure" }, success ? "✔ success" : "✘ failure")),
      el("p", {}, "Why each agent ended:"), list);
  }

  function show(f) {
    frame = Math.max(0, Math.min(N, f));
    document.getElementById("slider").value = String(frame);
    document.getElementById("step").textContent = `step ${frame} of ${N}`;
    drawBuilding(frame);
    drawEvents(frame);
    drawBeliefs(frame);
    if (frame === N) pause();
  }
  function pause() {
    if (timer !== null) clearInterval(timer);
    timer = null;
    document.getElementById("play").textContent = "play";
  }
  function toggle() {
    if (timer !== null) { pause(); return; }
    if (frame === N) show(0);
    timer = setInterval(() => show(frame + 1), 900);
    document.getElementById("play").textContent = "pause";
  }

  document.getElementById("about").textContent = data.about;
  const slider = document.getElementById("slider");
  slider.max = String(N);
  slider.addEventListener("input", () => show(Number(slider.value)));
  document.getElementById("first").addEventListener("click", () => show(0));
  document.getElementById("back").addEventListener("click", () => show(frame - 1));
  document.getElementById("forward").addEventListener("click", () => show(frame + 1));
  document.getElementById("last").addEventListener("click", () => show(N));
  document.getElementById("play").addEventListener("click", toggle);
  document.addEventListener("keydown", (event) => {
    const onSlider = event.target === slider, onButton = event.target.tagName === "BUTTON";
    if (event.key === "ArrowRight" && !onSlider) show(frame + 1);
    else if (event.key === "ArrowLeft" && !onSlider) show(frame - 1);
    else if (event.key === "Home" && !onSlider) show(0);
    else if (event.key === "End" && !onSlider) show(N);
    else if (event.key === " " && !onButton) toggle();
    else return;
    event.preventDefault();
  });
  drawOutcome();
  show(0);
  document.body.dataset.ready = "true";
})();
