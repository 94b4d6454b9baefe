// The bedside page: a view of the bedside system over one WebSocket (/ws).
// Every button acts on release (a click), except RUN-STOP, which also acts on press:
// stopping is always safe and should not wait (WCAG 2.5.2's "essential" exception).
// Press-and-hold: held past HOLD_AFTER_MS, a control moves until released or left;
// the page refreshes the hold every HOLD_REFRESH_MS (the server's deadman stops it
// otherwise). Keys: a short press is a step, a long press holds.
"use strict";

(() => {
  const HOLD_AFTER_MS = 400;
  const HOLD_REFRESH_MS = 150;
  const STEP_LABELS = {
    find_tag: "Find the bed's tag", check_occupancy: "Check that someone is in bed",
    register_head: "Find the head on the pressure mat", track_tag: "Follow the bed's tag",
    move_back: "Drive back from the bed", call_base_selection: "Choose where to stand",
    configure_model_robot: "Set the bed, spine and arms", move_robot: "Drive beside the bed",
    stop_tracking: "Stop following the tag", move_arm: "Bring the hand to the task area",
    do_task: "Your turn: do the task",
  };
  // the mode each plan step switches to (as the original page did)
  const STEP_MODE = {
    find_tag: "look", check_occupancy: "look", register_head: "look", track_tag: "look",
    call_base_selection: "look", move_robot: "look", stop_tracking: "look",
    move_back: "drive", configure_model_robot: "spine", move_arm: "hand", do_task: "hand",
  };
  const MODE_LABELS = { look: "Look", spine: "Spine", left_hand: "Left hand",
    right_hand: "Right hand", drive: "Drive", bed: "Bed" };
  // per mode: [heading, [[control, key], ...]]; null leaves a gap in the grid
  const PAD = {
    look: [["Head", [[null], ["look.up", "ArrowUp"], [null], ["look.left", "ArrowLeft"],
      ["look.down", "ArrowDown"], ["look.right", "ArrowRight"], ["look.hand_left", "["],
      [null], ["look.hand_right", "]"]]]],
    spine: [["Spine (torso)", [["spine.up", "ArrowUp"], ["spine.down", "ArrowDown"]]]],
    drive: [["Base (speed limited)", [["drive.turn_left", "q"], ["drive.forward", "ArrowUp"],
      ["drive.turn_right", "e"], ["drive.left", "ArrowLeft"], ["drive.back", "ArrowDown"],
      ["drive.right", "ArrowRight"]]]],
    bed: [["Bed", [["bed.height.up", "ArrowUp"], ["bed.head_rest.up", "w"],
      ["bed.leg_rest.up", "e"], ["bed.height.down", "ArrowDown"], ["bed.head_rest.down", "s"],
      ["bed.leg_rest.down", "d"]]]],
  };
  for (const side of ["left", "right"]) {
    PAD[`${side}_hand`] = [
      ["Hand position", [[`hand.${side}.up`, "PageUp"], [`hand.${side}.forward`, "ArrowUp"],
        [`hand.${side}.down`, "PageDown"], [`hand.${side}.left`, "ArrowLeft"],
        [`hand.${side}.back`, "ArrowDown"], [`hand.${side}.right`, "ArrowRight"]]],
      ["Wrist rotation", [[`wrist.${side}.yaw_left`, "q"], [`wrist.${side}.pitch_up`, "w"],
        [`wrist.${side}.yaw_right`, "e"], [`wrist.${side}.roll_left`, "a"],
        [`wrist.${side}.pitch_down`, "s"], [`wrist.${side}.roll_right`, "d"]]],
      ["Posture", [[`hand.${side}.ready`, "p"]]],
    ];
  }
  const KEY_NAMES = { ArrowUp: "\u2191", ArrowDown: "\u2193", ArrowLeft: "\u2190",
    ArrowRight: "\u2192", PageUp: "PgUp", PageDown: "PgDn" };
  const SIZE_KEYS = { "7": "XS", "8": "S", "9": "M", "0": "L" };
  const MODE_KEYS = { "1": "look", "2": "spine", "3": "left_hand", "4": "right_hand",
    "5": "drive", "6": "bed" };

  const $ = (id) => document.getElementById(id);
  const ui = {
    token: null, ws: null, connected: false, role: "watch", welcome: null, state: null,
    mode: "look", size: "S", task: "FEEDING", clickMode: "look", holdToggle: false,
    dwellMs: 0, lastStep: null, msgId: 1, hold: null, rtt: null,
    stats: { frames: 0, fps: 0, lastAgeMs: null, ages: [], frameTimes: [] },
    reconnectMs: 500,
  };
  window.tc = ui; // for tests and for the curious

  // ------------------------------------------------------------------ the link's token
  const params = new URLSearchParams(location.search);
  if (params.get("token")) {
    ui.token = params.get("token");
    sessionStorage.setItem("tc-token", ui.token);
    history.replaceState(null, "", location.pathname); // keep the token out of sight
  } else {
    ui.token = sessionStorage.getItem("tc-token");
  }

  // ------------------------------------------------------------------ connection
  function send(msg) {
    if (!ui.ws || ui.ws.readyState !== WebSocket.OPEN) return null;
    msg.id = ui.msgId++;
    ui.ws.send(JSON.stringify(msg));
    return msg.id;
  }

  function connect() {
    if (!ui.token) {
      setConn("lost", "No token: open the link printed by 'taskcentric bedside serve'");
      showAlert("This page needs its link with the token (printed by 'taskcentric bedside " +
        "serve'). Without it, nothing can be controlled.");
      return;
    }
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
    ws.binaryType = "arraybuffer";
    ui.ws = ws;
    setConn("connecting");
    ws.onopen = () => {
      ws.send(JSON.stringify({ type: "hello", token: ui.token, watch: false }));
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === "string") onText(JSON.parse(ev.data));
      else onFrame(ev.data);
    };
    ws.onclose = (ev) => {
      ui.connected = false;
      stopHold(false);
      setConn("lost", ev.reason || "");
      if (ev.code === 4401) { showAlert(ev.reason || "Wrong token."); return; }
      setTimeout(connect, ui.reconnectMs);
      ui.reconnectMs = Math.min(ui.reconnectMs * 2, 5000);
    };
  }

  setInterval(() => { if (ui.connected) send({ type: "ping", t: performance.now() }); }, 250);

  function onText(m) {
    switch (m.type) {
      case "welcome":
        ui.connected = true;
        ui.reconnectMs = 500;
        ui.welcome = m;
        setRole(m.role);
        buildTasks(m.tasks);
        buildSizes(m.sizes);
        buildModes(m.modes);
        buildPad();
        buildKeys();
        setConn("ok");
        hideAlert();
        break;
      case "state": renderState(m); break;
      case "pressure": renderPressure(m); break;
      case "role": setRole(m.role, m.controlled); break;
      case "pong":
        ui.rtt = performance.now() - m.t;
        break;
      case "error":
        if (m.fatal) showAlert(m.message);
        else flash(m.message);
        if (ui.hold && ui.hold.ids.has(m.id)) stopHold(true); // a refused hold ends
        break;
      default: break;
    }
  }

  function setConn(kind, why) {
    const el = $("conn");
    if (kind === "ok") el.textContent = "\u25CF Connected";
    else if (kind === "connecting") el.textContent = "\u25CB Connecting\u2026";
    else el.textContent = "\u2715 Connection lost" + (why ? `: ${why}` : "") +
      " \u2014 motion is stopped";
    el.dataset.state = kind;
    $("stale").hidden = kind === "ok";
  }

  function setRole(role, controlled) {
    ui.role = role;
    $("role").textContent = role === "control" ? "You control the robot"
      : "Watching only" + (controlled === false ? " (nobody controls)" : "");
    $("take").hidden = role === "control";
    document.body.dataset.role = role;
  }

  // ------------------------------------------------------------------ alerts
  let flashTimer = null;
  function flash(text) {
    const el = $("alert");
    el.textContent = text;
    el.hidden = false;
    clearTimeout(flashTimer);
    flashTimer = setTimeout(() => { el.hidden = true; }, 6000);
  }
  function showAlert(text) { clearTimeout(flashTimer); $("alert").textContent = text; $("alert").hidden = false; }
  function hideAlert() { $("alert").hidden = true; }

  // ------------------------------------------------------------------ building the page
  function button(label, key, onClick, extra = {}) {
    const b = document.createElement("button");
    b.type = "button";
    b.innerHTML = "";
    b.append(document.createTextNode(label));
    if (key) {
      const k = document.createElement("kbd");
      k.textContent = KEY_NAMES[key] || key.toUpperCase();
      b.append(k);
    }
    if (onClick) b.addEventListener("click", onClick);
    Object.assign(b.dataset, extra);
    return b;
  }

  function buildTasks(tasks) {
    const box = $("tasks");
    box.replaceChildren();
    for (const t of tasks) {
      const b = button(t.label, null, () => chooseTask(t.key), { task: t.key });
      b.setAttribute("aria-pressed", String(t.key === ui.task));
      box.append(b);
    }
  }
  function chooseTask(key) {
    ui.task = key;
    for (const b of $("tasks").children) b.setAttribute("aria-pressed", String(b.dataset.task === key));
  }

  function buildSizes(sizes) {
    const box = $("sizes");
    box.replaceChildren();
    const span = document.createElement("span");
    span.className = "label";
    span.textContent = "Step:";
    box.append(span);
    const keys = ["7", "8", "9", "0"];
    sizes.forEach((s, i) => {
      const cm = (ui.welcome.step_m[s] * 100).toFixed(1).replace(".0", "");
      const deg = Math.round(ui.welcome.step_deg[s]);
      const b = button(`${s} (${cm} cm, ${deg}\u00B0)`, keys[i], () => setSize(s), { size: s });
      box.append(b);
    });
    setSize(ui.size);
  }
  function setSize(s) {
    ui.size = s;
    for (const b of $("sizes").querySelectorAll("button")) b.setAttribute("aria-pressed", String(b.dataset.size === s));
  }

  function buildModes(modes) {
    const box = $("modes");
    box.replaceChildren();
    const keys = ["1", "2", "3", "4", "5", "6"];
    modes.forEach((m, i) => box.append(button(MODE_LABELS[m], keys[i], () => setMode(m), { mode: m })));
    setMode(ui.mode);
  }
  function setMode(m) {
    if (m === "hand") m = `${(ui.state && ui.state.arm_side) || "left"}_hand`;
    if (ui.mode !== m) stopHold(true);
    ui.mode = m;
    for (const b of $("modes").children) b.setAttribute("aria-pressed", String(b.dataset.mode === m));
    buildPad();
    ui.clickMode = m === "drive" ? "drive" : ui.clickMode === "drive" && m === "look" ? "look" : ui.clickMode;
    renderClickMode();
  }

  function buildPad() {
    if (!ui.welcome) return;
    const pad = $("pad");
    pad.replaceChildren();
    for (const [title, items] of PAD[ui.mode]) {
      const h = document.createElement("h3");
      h.textContent = title;
      pad.append(h);
      for (const [control, key] of items) {
        if (!control) { const g = document.createElement("span"); g.className = "gap"; pad.append(g); continue; }
        const info = ui.welcome.controls[control];
        const b = button(info.label, key, null, { control });
        wireControl(b, control);
        pad.append(b);
      }
    }
    if (ui.state) renderBlocked(ui.state.teleop);
  }

  function buildKeys() {
    const rows = [
      ["Esc", "RUN-STOP (stops everything at once)"], ["R", "Reset RUN-STOP"],
      ["1 \u2013 6", "Mode: Look, Spine, Left hand, Right hand, Drive, Bed"],
      ["7 8 9 0", "Step size XS, S, M, L"],
      ["\u2191 \u2193 \u2190 \u2192, PgUp, PgDn", "Move in the current mode"],
      ["Q W E A S D", "Wrist rotation; turning (Drive); head and leg rest (Bed)"],
      ["P", "Hand: ready posture (joints away from their limits)"],
      ["[ / ]", "Look: at the left / right hand"],
      ["T", "Next task"], ["G", "Start"], ["U", "Undo"], ["K", "Done"],
      ["Y / N", "Answer the question"], ["L / ;", "A click on the view looks / drives"],
      ["H", "Click to start and stop instead of press and hold"], ["O", "Dwell click"],
      ["C", "Take control"], ["Tab", "Move between buttons; Space or Enter presses one"],
    ];
    const body = $("keys-body");
    body.replaceChildren();
    for (const [k, what] of rows) {
      const tr = document.createElement("tr");
      const a = document.createElement("td"); a.textContent = k;
      const b = document.createElement("td"); b.textContent = what;
      tr.append(a, b);
      body.append(tr);
    }
  }

  // ------------------------------------------------------------------ steps and holds
  function step(control) {
    ui.lastStep = control;
    send({ type: "step", control, size: ui.size });
  }

  function startHold(control, el) {
    stopHold(true);
    const h = { control, el, ids: new Set(), timer: null };
    const refresh = () => {
      if (!ui.connected) { stopHold(false); return; }
      const id = send({ type: "hold", control, size: ui.size });
      if (h.ids.size > 50) h.ids.clear();
      if (id !== null) h.ids.add(id);
    };
    ui.hold = h;
    h.timer = setInterval(refresh, HOLD_REFRESH_MS);
    refresh();
  }

  function stopHold(tell) {
    const h = ui.hold;
    if (!h) return;
    clearInterval(h.timer);
    ui.hold = null;
    if (tell) send({ type: "release" });
  }

  function wireControl(b, control) {
    const kind = ui.welcome.controls[control].kind;
    if (kind === "target" || kind === "posture") { // act once, on release
      b.addEventListener("click", () => step(control));
      return;
    }
    let downTimer = null;
    let held = false;
    b.addEventListener("pointerdown", (ev) => {
      if (ev.button !== 0 || ui.holdToggle) return;
      held = false;
      downTimer = setTimeout(() => { held = true; startHold(control, b); }, HOLD_AFTER_MS);
    });
    const end = (ev, isUp) => {
      if (ui.holdToggle) {
        if (!isUp && ui.hold && ui.hold.el === b) stopHold(true); // leaving stops
        return;
      }
      if (downTimer === null && !held) return;
      clearTimeout(downTimer);
      downTimer = null;
      b.dataset.stepped = String(performance.now()); // the click that follows is this one
      if (held) { held = false; stopHold(true); }
      else if (isUp) step(control);
    };
    b.addEventListener("pointerup", (ev) => end(ev, true));
    b.addEventListener("pointercancel", (ev) => end(ev, false));
    b.addEventListener("pointerleave", (ev) => end(ev, false));
    b.addEventListener("pointermove", (ev) => {
      // a touch keeps its pointer on the button it started on: leaving is seen by position
      if (!held && downTimer === null) return;
      const r = b.getBoundingClientRect();
      if (ev.clientX < r.left || ev.clientX > r.right || ev.clientY < r.top || ev.clientY > r.bottom) {
        end(ev, false);
      }
    });
    b.addEventListener("click", () => {
      // keyboard (Space, Enter), a dwell click or a switch: one step, or in toggle mode
      // start / stop a motion
      if (ui.holdToggle) {
        if (ui.hold && ui.hold.el === b) stopHold(true);
        else startHold(control, b);
        return;
      }
      const stepped = Number(b.dataset.stepped || 0);
      if (performance.now() - stepped < 600) return;
      step(control);
    });
  }

  window.addEventListener("blur", () => stopHold(true));
  document.addEventListener("visibilitychange", () => { if (document.hidden) stopHold(true); });

  // ------------------------------------------------------------------ keyboard
  const keyDown = {};
  function padKeyControl(key) {
    for (const [, items] of PAD[ui.mode]) {
      for (const [control, k] of items) if (control && (k === key || k === key.toLowerCase())) return control;
    }
    return null;
  }
  function findPadButton(control) {
    return $("pad").querySelector(`button[data-control="${control}"]`);
  }
  document.addEventListener("keydown", (ev) => {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const key = ev.key;
    if (key === "Escape") { ev.preventDefault(); runStop(); return; }
    const control = padKeyControl(key.length === 1 ? key.toLowerCase() : key);
    if (control) {
      ev.preventDefault();
      if (ev.repeat || keyDown[key]) return;
      const el = findPadButton(control);
      const once = ["target", "posture"].includes(ui.welcome.controls[control].kind);
      keyDown[key] = { control, held: false, timer: once ? null : setTimeout(() => {
        keyDown[key].held = true; startHold(control, el);
      }, HOLD_AFTER_MS) };
      return;
    }
    if (ev.repeat) return;
    const k = key.toLowerCase();
    const actions = {
      r: () => resetStop(), g: () => startTask(), u: () => send({ type: "undo" }),
      k: () => send({ type: "done" }), y: () => answer(true), n: () => answer(false),
      t: () => nextTask(ev.shiftKey ? -1 : 1), l: () => setClickMode("look"),
      ";": () => setClickMode("drive"), h: () => toggleHoldStyle(), o: () => toggleDwell(),
      c: () => send({ type: "take_control" }),
    };
    if (MODE_KEYS[key]) { ev.preventDefault(); setMode(MODE_KEYS[key]); return; }
    if (SIZE_KEYS[key]) { ev.preventDefault(); setSize(SIZE_KEYS[key]); return; }
    if (actions[k]) { ev.preventDefault(); actions[k](); }
  });
  document.addEventListener("keyup", (ev) => {
    const d = keyDown[ev.key];
    if (!d) return;
    delete keyDown[ev.key];
    clearTimeout(d.timer);
    if (d.held) stopHold(true); else step(d.control); // the step happens on release
  });

  function nextTask(dir) {
    if (!ui.welcome) return;
    const keys = ui.welcome.tasks.map((t) => t.key);
    chooseTask(keys[(keys.indexOf(ui.task) + dir + keys.length) % keys.length]);
  }

  // ------------------------------------------------------------------ task, RUN-STOP
  function startTask() { send({ type: "start", task: ui.task }); }
  function answer(yes) { send({ type: "confirm", yes }); }
  function runStop() {
    stopHold(false);
    if (ui.ws && ui.ws.readyState === WebSocket.OPEN) {
      ui.ws.send(JSON.stringify({ type: "run_stop", id: ui.msgId++ }));
    }
  }
  function resetStop() { send({ type: "reset" }); }

  $("start").addEventListener("click", startTask);
  $("undo").addEventListener("click", () => send({ type: "undo" }));
  $("done").addEventListener("click", () => send({ type: "done" }));
  $("yes").addEventListener("click", () => answer(true));
  $("no").addEventListener("click", () => answer(false));
  $("runstop").addEventListener("pointerdown", runStop);
  $("runstop").addEventListener("click", runStop);
  $("reset").addEventListener("click", resetStop);
  $("take").addEventListener("click", () => send({ type: "take_control" }));

  // ------------------------------------------------------------------ the camera
  const cam = $("camera");
  const ctx = cam.getContext("2d");
  let decoding = false;
  let pendingFrame = null;
  function onFrame(buf) {
    // 28-byte header: "TCF1", seq (u32), wall time [s] (f64), sim time [s] (f64), w, h (u16);
    // little-endian; then the JPEG
    if (decoding) { pendingFrame = buf; return; }
    decoding = true;
    const dv = new DataView(buf);
    const wall = dv.getFloat64(8, true);
    const blob = new Blob([buf.slice(28)], { type: "image/jpeg" });
    createImageBitmap(blob).then((bmp) => {
      if (cam.width !== bmp.width) { cam.width = bmp.width; cam.height = bmp.height; }
      ctx.drawImage(bmp, 0, 0);
      bmp.close();
      const now = performance.now();
      const age = Date.now() - wall * 1000;
      const st = ui.stats;
      st.frames += 1;
      st.lastAgeMs = age;
      st.ages.push(age); if (st.ages.length > 50) st.ages.shift();
      st.frameTimes.push(now); if (st.frameTimes.length > 30) st.frameTimes.shift();
      if (st.frameTimes.length > 1) {
        st.fps = 1000 * (st.frameTimes.length - 1) / (now - st.frameTimes[0]);
      }
      if (st.frames % 5 === 0) {
        $("camstats").textContent = `camera: ${st.fps.toFixed(1)} frames/s, ` +
          `picture ${Math.max(0, Math.round(age))} ms old`;
      }
    }).catch(() => {}).finally(() => {
      decoding = false;
      if (pendingFrame) { const b = pendingFrame; pendingFrame = null; onFrame(b); }
    });
  }

  function setClickMode(m) { ui.clickMode = m; renderClickMode(); }
  function renderClickMode() {
    $("click-look").setAttribute("aria-pressed", String(ui.clickMode === "look"));
    $("click-drive").setAttribute("aria-pressed", String(ui.clickMode === "drive"));
  }
  $("click-look").addEventListener("click", () => setClickMode("look"));
  $("click-drive").addEventListener("click", () => setClickMode("drive"));
  cam.addEventListener("click", (ev) => {
    const r = cam.getBoundingClientRect();
    const u = (ev.clientX - r.left) / r.width;
    const v = (ev.clientY - r.top) / r.height;
    if (u < 0 || u > 1 || v < 0 || v > 1) return;
    const mark = document.createElement("div");
    mark.className = "click-mark";
    mark.style.left = `${u * 100}%`;
    mark.style.top = `${v * 100}%`;
    cam.parentElement.append(mark);
    setTimeout(() => mark.remove(), 800);
    send({ type: ui.clickMode === "drive" ? "drive_toward" : "look_at", u, v, size: ui.size });
  });

  // ------------------------------------------------------------------ settings
  function toggleHoldStyle() {
    ui.holdToggle = !ui.holdToggle;
    stopHold(true);
    const b = $("hold-style");
    b.setAttribute("aria-pressed", String(ui.holdToggle));
    b.firstChild.textContent = `Click to start, click to stop: ${ui.holdToggle ? "on" : "off"} `;
  }
  $("hold-style").addEventListener("click", toggleHoldStyle);
  const DWELLS = [0, 1000, 2000];
  function toggleDwell() {
    ui.dwellMs = DWELLS[(DWELLS.indexOf(ui.dwellMs) + 1) % DWELLS.length];
    const b = $("dwell");
    b.setAttribute("aria-pressed", String(ui.dwellMs > 0));
    b.firstChild.textContent = `Dwell click: ${ui.dwellMs ? ui.dwellMs / 1000 + " s" : "off"} `;
  }
  $("dwell").addEventListener("click", toggleDwell);

  // dwell-to-click: resting the pointer on a button for dwellMs clicks it once
  let dwell = null;
  document.addEventListener("pointerover", (ev) => {
    const b = ev.target.closest && ev.target.closest("button");
    if (!ui.dwellMs || !b || (dwell && dwell.el === b)) return;
    cancelDwell();
    const t0 = performance.now();
    dwell = { el: b, timer: setInterval(() => {
      const f = (performance.now() - t0) / ui.dwellMs;
      b.style.setProperty("--dwell", `${Math.min(100, f * 100)}%`);
      b.classList.add("dwelling");
      if (f >= 1) { const el = b; cancelDwell(); el.click(); dwell = { el, timer: null }; }
    }, 50) };
  });
  document.addEventListener("pointerout", (ev) => {
    if (dwell && ev.target.closest && ev.target.closest("button") === dwell.el &&
        !dwell.el.contains(ev.relatedTarget)) { cancelDwell(); dwell = null; }
  });
  function cancelDwell() {
    if (!dwell) return;
    if (dwell.timer) clearInterval(dwell.timer);
    dwell.el.classList.remove("dwelling");
    dwell.el.style.removeProperty("--dwell");
  }

  // ------------------------------------------------------------------ the state
  const fmt = (v, d = 1) => (v === null || v === undefined ? "\u2014" : Number(v).toFixed(d));
  let lastStepName = null;
  function renderState(s) {
    ui.state = s;
    // RUN-STOP
    const rs = $("runstop");
    rs.classList.toggle("latched", s.latched);
    rs.firstChild.textContent = s.latched ? "RUN-STOP latched " : "RUN-STOP ";
    $("reset").hidden = !s.latched;
    const st = $("runstop-state");
    st.textContent = s.latched ? "\u26A0 Motors halted" : "Motors on";
    st.classList.toggle("latched", s.latched);
    $("halted").hidden = !s.latched;
    // status, plan, help, waiting
    const stepName = s.step;
    const label = stepName ? (STEP_LABELS[stepName] || stepName) : null;
    let line = `Status: ${s.status.replace("_", " ")}`;
    if (s.plan.length && s.status !== "idle") {
      line += ` \u2014 step ${Math.min(s.step_index + 1, s.plan.length)} of ${s.plan.length}`;
      if (label) line += `: ${label}`;
    }
    setText("status-line", line);
    setText("help", s.help || "");
    setText("waiting", s.question ? "your answer to the question below" : (s.waiting_for || ""));
    $("question").hidden = !s.question;
    setText("question-text", s.question || "");
    renderPlan(s);
    const lk = s.lookup || {};
    let lt = "";
    if (lk.state === "building") {
      lt = `Preparing ${lk.task}: ${lk.message}` + (lk.total ? ` (${lk.done} of ${lk.total})` : "");
    } else if (lk.state === "failed") lt = `Could not prepare ${lk.task}: ${lk.message}`;
    if (s.notice) lt = lt ? `${s.notice} ${lt}` : s.notice;
    setText("lookup", lt);
    setText("message", s.message ? `Last message: ${s.message}` : (s.connection_note ? `Stopped: ${s.connection_note}` : ""));
    // automatic mode switch when the plan moves on
    if (stepName !== lastStepName) {
      lastStepName = stepName;
      if (stepName && STEP_MODE[stepName] && !ui.hold) setMode(STEP_MODE[stepName]);
    }
    renderBlocked(s.teleop);
    renderDevices(s);
  }

  function setText(id, text) { const el = $(id); if (el.textContent !== text) el.textContent = text; }

  let planKey = "";
  function renderPlan(s) {
    const key = JSON.stringify([s.plan, s.step_index, s.step, s.status]);
    if (key === planKey) return;
    planKey = key;
    const ol = $("plan");
    ol.replaceChildren();
    if (!s.plan.length) {
      const li = document.createElement("li");
      li.textContent = s.status === "done" ? "Task completed." : "No plan yet: choose a task and press Start.";
      ol.append(li);
      return;
    }
    s.plan.forEach((name, i) => {
      const li = document.createElement("li");
      const tag = document.createElement("span");
      tag.className = "tag";
      let state = "next";
      if (i < s.step_index || s.status === "done") state = "done";
      else if (i === s.step_index && s.step === name) state = "now";
      tag.textContent = state === "done" ? "\u2713 done" : state === "now" ? "\u25B6 now" : "\u00B7 next";
      li.append(tag, document.createTextNode(" " + (STEP_LABELS[name] || name)));
      if (state === "now") { li.className = "now"; li.setAttribute("aria-current", "step"); }
      li.dataset.step = name;
      li.dataset.state = state;
      ol.append(li);
    });
  }

  function renderBlocked(t) {
    if (!t) return;
    let msg = "";
    for (const b of $("pad").querySelectorAll("button[data-control]")) {
      const c = b.dataset.control;
      const info = t.blocked[c];
      b.classList.toggle("blocked", Boolean(info));
      b.classList.toggle("active", t.active === c);
      let mv = b.querySelector(".mv");
      if (t.active === c && !mv) {
        mv = document.createElement("span"); mv.className = "mv"; mv.textContent = " \u2014 moving";
        b.append(mv);
      } else if (t.active !== c && mv) mv.remove();
      let why = b.querySelector(".why");
      if (info) {
        if (!why) { why = document.createElement("span"); why.className = "why"; b.append(why); }
        why.textContent = info.kind === "collision" ? "\u26A0 collision" :
          info.kind === "joint_limit" ? "\u26A0 joint limit" : "\u26A0 blocked";
        b.setAttribute("aria-description", `blocked: ${info.message}`);
        if (c === ui.lastStep || !msg) msg = `${ui.welcome.controls[c].label}: ${info.message}`;
      } else if (why) {
        why.remove();
        b.removeAttribute("aria-description");
      }
    }
    setText("blocked-msg", msg);
  }

  function renderDevices(s) {
    const occ = s.occupied !== null && s.occupied !== undefined ? s.occupied : ui.matOccupied;
    setText("occ", occ === null || occ === undefined ? "unknown (no reading yet)" : occ ? "yes, someone is in bed" : "no, nobody");
    const b = s.bed;
    setText("bed", `height ${fmt(b.height * 100)} cm, head rest ${fmt(b.head_rest_deg, 0)}\u00B0, ` +
      `leg rest ${fmt(b.leg_rest_deg, 0)}\u00B0 \u2014 ${b.motion}`);
    setText("head", s.head_estimate ? `${fmt(s.head_estimate[0] * 100, 0)} cm along, ` +
      `${fmt(s.head_estimate[1] * 100, 0)} cm across` : "not estimated yet");
    const base = s.devices.base;
    setText("base", `x ${fmt(base.pose[0], 2)} m, y ${fmt(base.pose[1], 2)} m, ` +
      `${fmt(base.pose[2] * 180 / Math.PI, 0)}\u00B0 \u2014 ${base.motion}`);
    for (const side of ["left", "right"]) {
      const a = s.devices.arms[side];
      if (!a) continue;
      const p = a.in_base;
      const fwd = p[0] >= 0 ? `${fmt(p[0] * 100, 0)} cm ahead` : `${fmt(-p[0] * 100, 0)} cm behind`;
      const lat = p[1] >= 0 ? `${fmt(p[1] * 100, 0)} cm left` : `${fmt(-p[1] * 100, 0)} cm right`;
      setText(`hand-${side}`, `${fwd}, ${lat} of the robot, ${fmt(p[2] * 100, 0)} cm high ` +
        `\u2014 ${a.motion}`);
    }
    const d = s.devices;
    setText("spine", `spine ${fmt(d.torso.height * 100)} cm; head pan ${fmt(d.head.pan * 180 / Math.PI, 0)}\u00B0, ` +
      `tilt ${fmt(d.head.tilt * 180 / Math.PI, 0)}\u00B0`);
    setText("link", `${ui.connected ? "connected" : "lost"}` + (ui.rtt !== null ? `, ${Math.round(ui.rtt)} ms round trip` : "") +
      (ui.stats.fps ? `, camera ${ui.stats.fps.toFixed(1)} frames/s` : ""));
  }

  // ------------------------------------------------------------------ the pressure mat
  const pc = $("pressure");
  const pctx = pc.getContext("2d");
  function renderPressure(m) {
    ui.matOccupied = m.occupied;
    pctx.fillStyle = "#111";
    pctx.fillRect(0, 0, pc.width, pc.height);
    if (!m.taxels) { setText("mat-caption", "Pressure mat: no reading (unplugged?)"); return; }
    const rows = m.rows, cols = m.cols;
    const cw = pc.width / cols, ch = pc.height / rows;
    const top = Math.max(m.max, 1e-6);
    for (let r = 0; r < rows; r++) {
      for (let c = 0; c < cols; c++) {
        const v = m.taxels[r * cols + c] / top;
        if (v <= 0.01) continue;
        // a dark-to-light ramp (brightness, not hue, carries the value)
        const l = Math.round(20 + 80 * Math.sqrt(v));
        pctx.fillStyle = `hsl(200, 80%, ${l}%)`;
        pctx.fillRect(c * cw, r * ch, Math.ceil(cw), Math.ceil(ch));
      }
    }
    if (m.head) {
      const x = m.head.col * cw, y = m.head.row * ch;
      pctx.strokeStyle = "#ffd60a";
      pctx.lineWidth = 3;
      pctx.beginPath(); pctx.arc(x, y, 10, 0, 2 * Math.PI); pctx.stroke();
      pctx.beginPath(); pctx.moveTo(x - 14, y); pctx.lineTo(x + 14, y);
      pctx.moveTo(x, y - 14); pctx.lineTo(x, y + 14); pctx.stroke();
      setText("mat-caption", "Pressure mat, head end at the top; the circled cross is the estimated head.");
    } else {
      setText("mat-caption", "Pressure mat, head end at the top; the head is not estimated yet.");
    }
  }

  connect();
})();
