/* Run player of a workbench report: animates the runs of one scenario from the data embedded in
   the page (no network). Each .wb-player element holds its data in a <script type="application/json">
   child; see workbench/report/player.py for the fields. Controls: play/pause, scrub, speed, and the
   keyboard when the player has focus (Space play/pause, Left/Right one sample, Shift + arrows ten,
   Home/End, - and + slower/faster). The robot is drawn to scale: body D x D, wheels 2 kappa long at
   +-D/2. Everything drawn for frame k comes from row k of that run's columns (el.wbPlayer.drawn). */
(function () {
  "use strict";
  var SPEEDS = [0.25, 0.5, 1, 2, 4, 8];

  function make(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in attrs) { if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]); }
    if (parent) parent.appendChild(e);
    return e;
  }

  function sized(canvas) {
    var r = window.devicePixelRatio || 1, w = canvas.clientWidth || 600, h = canvas.clientHeight || 400;
    if (canvas.width !== Math.round(w * r) || canvas.height !== Math.round(h * r)) {
      canvas.width = Math.round(w * r); canvas.height = Math.round(h * r);
    }
    var c = canvas.getContext("2d");
    c.setTransform(r, 0, 0, r, 0, 0);
    return { c: c, w: w, h: h };
  }

  function Player(el) {
    var D = JSON.parse(el.querySelector("script.wb-data").textContent);
    var self = this, runs = D.runs, n = D.frames, ref = D.reference;
    this.data = D; this.frame = 0; this.playing = false; this.speed = 1; this.drawn = {};
    var shown = {}; runs.forEach(function (r) { shown[r.label] = true; });
    this.shown = shown;

    // --- layout ---------------------------------------------------------------------------
    el.setAttribute("tabindex", "0");
    var stage = make("div", { "class": "wb-stage" }, el);
    var world = make("canvas", { "class": "wb-world", "aria-label": "robots and reference" }, stage);
    var side = make("div", { "class": "wb-side" }, stage);
    var speeds = make("canvas", { "class": "wb-speeds", "aria-label": "commanded and applied speeds" }, side);
    var now = make("table", { "class": "wb-now" }, side);
    var bar = make("div", { "class": "wb-controls" }, el);
    var play = make("button", { "class": "wb-play", type: "button", text: "\u25b6 play" }, bar);
    var scrub = make("input", { "class": "wb-scrub", type: "range", min: "0", max: String(n - 1), step: "1", value: "0",
                                "aria-label": "frame" }, bar);
    var speedSel = make("select", { "class": "wb-speed", "aria-label": "playback speed" }, bar);
    SPEEDS.forEach(function (s) { var o = make("option", { value: String(s), text: s + "\u00d7" }, speedSel); if (s === 1) o.selected = true; });
    var clock = make("span", { "class": "wb-time" }, bar);
    make("span", { text: " speeds of " }, bar);
    var focus = make("select", { "class": "wb-focus", "aria-label": "controller whose speeds are plotted" }, bar);
    runs.forEach(function (r) { make("option", { value: r.label, text: r.name }, focus); });
    var legend = make("div", { "class": "wb-legend" }, el);
    runs.forEach(function (r) {
      var lab = make("label", {}, legend);
      var box = make("input", { type: "checkbox", value: r.label }, lab);
      box.checked = true;
      make("span", { "class": "wb-swatch", style: "background:" + r.colour }, lab);
      make("span", { text: r.name }, lab);
      box.addEventListener("change", function () { shown[r.label] = box.checked; self.draw(); });
    });
    make("span", { "class": "wb-key", text: "\u25cf reference point (labelled in the drawing)  \u2013 \u2013 reference path  " +
      "\u25cb cusp" }, legend);
    var keys = make("p", { "class": "wb-note" }, el);
    keys.textContent = "Keys (click the player first): Space play/pause, \u2190/\u2192 one sample, Shift+\u2190/\u2192 ten, " +
      "Home/End, \u2212/+ slower/faster. Speeds: applied (after Eqs. 9\u201310) thick in the run's colour, commanded " +
      "thin black, the robot's limits dashed red. " + D.note;

    // --- world transform: every robot and reference point in view, equal scales ----------
    var lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    function extend(xs, ys) {
      for (var i = 0; i < xs.length; i++) {
        if (xs[i] < lo[0]) lo[0] = xs[i]; if (xs[i] > hi[0]) hi[0] = xs[i];
        if (ys[i] < lo[1]) lo[1] = ys[i]; if (ys[i] > hi[1]) hi[1] = ys[i];
      }
    }
    extend(ref.x, ref.y);
    runs.forEach(function (r) { extend(r.x, r.y); });
    var pad = D.robot.axle_length * 1.5;
    lo[0] -= pad; lo[1] -= pad; hi[0] += pad; hi[1] += pad;
    var view = null;
    function fit(w, h) {
      var s = Math.min(w / (hi[0] - lo[0]), h / (hi[1] - lo[1]));
      view = { s: s, ox: (w - s * (hi[0] - lo[0])) / 2 - s * lo[0], oy: (h + s * (hi[1] - lo[1])) / 2 + s * lo[1] };
    }
    this.toPixel = function (x, y) { return [view.ox + view.s * x, view.oy - view.s * y]; };
    var P = this.toPixel;

    function polyline(c, xs, ys, upto) {
      c.beginPath();
      for (var i = 0; i <= upto && i < xs.length; i++) { var p = P(xs[i], ys[i]); if (i) c.lineTo(p[0], p[1]); else c.moveTo(p[0], p[1]); }
      c.stroke();
    }

    function robot(c, x, y, th, colour) {
      var Dm = D.robot.axle_length, k = D.robot.wheel_radius, s = view.s;
      var p = P(x, y);
      c.save();
      c.translate(p[0], p[1]); c.rotate(-th); c.scale(s, s);          // metres from here on, y up is -y
      c.fillStyle = colour; c.globalAlpha = 0.85;
      c.fillRect(-Dm / 2, -Dm / 2, Dm, Dm);                             // body D x D
      c.globalAlpha = 1; c.fillStyle = "#222";
      var ww = Math.max(Dm * 0.22, 1.2 / s);
      c.fillRect(-k, -Dm / 2 - ww, 2 * k, ww);                          // left wheel (y > 0 side)
      c.fillRect(-k, Dm / 2, 2 * k, ww);                                // right wheel
      c.fillStyle = "#fff";
      c.beginPath(); c.moveTo(Dm / 2, 0); c.lineTo(Dm / 8, -Dm / 4); c.lineTo(Dm / 8, Dm / 4); c.closePath(); c.fill();
      c.restore();
    }

    this.draw = function () {
      var k = self.frame, g = sized(world), c = g.c;
      fit(g.w, g.h);
      c.clearRect(0, 0, g.w, g.h);
      c.fillStyle = "#fbfbfb"; c.fillRect(0, 0, g.w, g.h);
      // scale bar
      var bar_m = Math.pow(10, Math.floor(Math.log10((hi[0] - lo[0]) / 4)));
      c.strokeStyle = "#444"; c.lineWidth = 2; c.beginPath(); c.moveTo(12, g.h - 14); c.lineTo(12 + bar_m * view.s, g.h - 14); c.stroke();
      c.fillStyle = "#444"; c.font = "11px sans-serif"; c.fillText(bar_m + " m", 14, g.h - 20);
      // reference path, cusps, reference point
      c.setLineDash([5, 4]); c.strokeStyle = "#555"; c.lineWidth = 1; polyline(c, ref.x, ref.y, ref.x.length - 1); c.setLineDash([]);
      D.cusps.forEach(function (q) {
        var p = P(q.x, q.y);
        c.strokeStyle = "#b00"; c.lineWidth = 1.5; c.beginPath(); c.arc(p[0], p[1], 7, 0, 2 * Math.PI); c.stroke();
        c.fillStyle = "#b00"; c.fillText("cusp t=" + q.t.toFixed(2) + " s", p[0] + 9, p[1] - 6);
      });
      var r0 = runs[0], rp0 = P(r0.x_ref[k], r0.y_ref[k]);      // the reference point, under the robots
      c.fillStyle = "#000"; c.beginPath(); c.arc(rp0[0], rp0[1], 4, 0, 2 * Math.PI); c.fill();
      self.refLabel = referenceLabel(c, k, rp0, g);   // where no robot or trail is; the robots are drawn over its leader
      self.drawn = {};
      runs.forEach(function (r) {
        if (!shown[r.label]) return;
        c.strokeStyle = r.colour; c.lineWidth = 1.6; c.globalAlpha = 0.8; polyline(c, r.x, r.y, k); c.globalAlpha = 1;
        var rp = P(r.x_ref[k], r.y_ref[k]), bp = P(r.x[k], r.y[k]);
        c.strokeStyle = r.colour; c.lineWidth = 1.2; c.beginPath(); c.moveTo(bp[0], bp[1]); c.lineTo(rp[0], rp[1]); c.stroke();
        robot(c, r.x[k], r.y[k], r.theta[k], r.colour);
        self.drawn[r.label] = { x: r.x[k], y: r.y[k], theta: r.theta[k], x_ref: r.x_ref[k], y_ref: r.y_ref[k], px: bp[0], py: bp[1] };
      });
      drawSpeeds(k);
      scrub.value = String(k);
      clock.textContent = "t = " + D.t[k].toFixed(2) + " s (sample " + D.index[k] + " of " + D.samples + ")";
      var rows = "<tr><th></th><th>v cmd</th><th>v</th><th>\u03c9 cmd</th><th>\u03c9</th><th>e [m]</th></tr>";
      runs.forEach(function (r) {
        if (!shown[r.label]) return;
        rows += "<tr><td><span class=\"wb-swatch\" style=\"background:" + r.colour + "\"></span>" + r.name + "</td><td>" +
          r.v_cmd[k].toFixed(3) + "</td><td>" + r.v[k].toFixed(3) + "</td><td>" + r.omega_cmd[k].toFixed(3) + "</td><td>" +
          r.omega[k].toFixed(3) + "</td><td>" + r.range_error[k].toFixed(4) + "</td></tr>";
      });
      now.innerHTML = rows;
    };

    // The label of the reference point: of 16 places around it (two rings), the one whose box
    // covers the fewest robots (weighted heavily) and trail or path points, nearest first on a
    // tie; drawn on a white box with a leader line before the robots (which no box overlaps), so
    // a robot at the reference point hides only the start of the leader line.
    function referenceLabel(c, k, rp, g) {
      c.font = "11px sans-serif";
      var text = "reference point", w = c.measureText(text).width + 6, h = 15, best = null;
      var bodies = [], pts = [], reach = 90;
      var near = function (p) { return Math.abs(p[0] - rp[0]) < reach + w && Math.abs(p[1] - rp[1]) < reach + h; };
      runs.forEach(function (r) {
        if (!shown[r.label]) return;
        bodies.push(P(r.x[k], r.y[k]));
        for (var i = 0; i <= k && i < r.x.length; i++) { var q = P(r.x[i], r.y[i]); if (near(q)) pts.push(q); }
      });
      for (var j = 0; j < ref.x.length; j++) { var q2 = P(ref.x[j], ref.y[j]); if (near(q2)) pts.push(q2); }
      var body = D.robot.axle_length * view.s * 0.75 + 4;              // robot half-diagonal with wheels, px
      for (var ring = 0; ring < 2; ring++) for (var a = 0; a < 8; a++) {
        var ang = (a + ring * 0.5) * Math.PI / 4, dist = ring ? 62 : 34;
        var cx = rp[0] + dist * Math.cos(ang), cy = rp[1] - dist * Math.sin(ang);
        var box = { x: cx - w / 2, y: cy - h / 2, w: w, h: h };
        if (box.x < 2 || box.y < 2 || box.x + w > g.w - 2 || box.y + h > g.h - 2) continue;
        var score = ring * 0.5;
        bodies.forEach(function (b) {
          var dx = Math.max(box.x - b[0], 0, b[0] - box.x - w), dy = Math.max(box.y - b[1], 0, b[1] - box.y - h);
          if (dx * dx + dy * dy < body * body) score += 100;
        });
        pts.forEach(function (p) { if (p[0] > box.x - 2 && p[0] < box.x + w + 2 && p[1] > box.y - 2 && p[1] < box.y + h + 2) score += 1; });
        D.cusps.forEach(function (q) {                                   // the cusps' own labels: keep clear of them
          var p = P(q.x, q.y), tw = c.measureText("cusp t=" + q.t.toFixed(2) + " s").width;
          if (box.x < p[0] + 9 + tw + 2 && box.x + w > p[0] - 9 && box.y < p[1] + 9 && box.y + h > p[1] - 18) score += 20;
        });
        if (best === null || score < best.score) best = { score: score, box: box };
      }
      if (best === null) best = { score: 0, box: { x: Math.min(rp[0] + 8, g.w - w - 2), y: Math.max(rp[1] - 24, 2), w: w, h: h } };
      var b = best.box, ex = Math.max(b.x, Math.min(rp[0], b.x + w)), ey = Math.max(b.y, Math.min(rp[1], b.y + h));
      c.strokeStyle = "#000"; c.lineWidth = 0.8; c.beginPath(); c.moveTo(rp[0], rp[1]); c.lineTo(ex, ey); c.stroke();
      c.fillStyle = "rgba(255,255,255,0.92)"; c.fillRect(b.x, b.y, w, h);
      c.strokeStyle = "#000"; c.strokeRect(b.x, b.y, w, h);
      c.fillStyle = "#000"; c.fillText(text, b.x + 3, b.y + h - 4);
      return { x: b.x, y: b.y, w: w, h: h, covered: best.score >= 100 };
    }

    function drawSpeeds(k) {
      var g = sized(speeds), c = g.c, r = runs.filter(function (q) { return q.label === focus.value; })[0] || runs[0];
      c.clearRect(0, 0, g.w, g.h);
      var half = g.h / 2, left = 44, t0 = D.t[0], t1 = D.t[n - 1] > t0 ? D.t[n - 1] : t0 + 1;
      [["v", "v_cmd", D.robot.s_max, "m/s"], ["omega", "omega_cmd", D.robot.omega_max, "rad/s"]].forEach(function (spec, row) {
        var top = row * half + 14, h = half - 30, lim = spec[2];
        var m = lim;
        for (var i = 0; i < n; i++) { m = Math.max(m, Math.abs(r[spec[0]][i])); }
        m = Math.min(Math.max(m, lim) * 1.15, 3 * lim);
        function X(t) { return left + (g.w - left - 8) * (t - t0) / (t1 - t0); }
        function Y(v) { return top + h / 2 - (h / 2) * Math.max(-1, Math.min(1, v / m)); }
        c.strokeStyle = "#ddd"; c.lineWidth = 1; c.strokeRect(left, top, g.w - left - 8, h);
        c.strokeStyle = "#c00"; c.setLineDash([4, 3]);
        [lim, -lim].forEach(function (l) { c.beginPath(); c.moveTo(left, Y(l)); c.lineTo(g.w - 8, Y(l)); c.stroke(); });
        c.setLineDash([]);
        [[spec[0], 2.2, r.colour], [spec[1], 0.9, "#222"]].forEach(function (s) {
          c.strokeStyle = s[2]; c.lineWidth = s[1]; c.beginPath();
          for (var i = 0; i < n; i++) { var px = X(D.t[i]), py = Y(r[s[0]][i]); if (i) c.lineTo(px, py); else c.moveTo(px, py); }
          c.stroke();
        });
        c.strokeStyle = "#000"; c.lineWidth = 1; c.beginPath(); c.moveTo(X(D.t[k]), top); c.lineTo(X(D.t[k]), top + h); c.stroke();
        c.fillStyle = "#333"; c.font = "11px sans-serif";
        c.fillText((spec[0] === "v" ? "v" : "\u03c9") + " [" + spec[3] + "] of " + r.name + ", applied and commanded", left, top - 3);
        c.fillText(m.toPrecision(2), 2, top + 8); c.fillText((-m).toPrecision(2), 2, top + h);
      });
      c.fillText("t [s] " + t0.toFixed(0) + " \u2026 " + t1.toFixed(0), left, g.h - 4);
    }

    // --- playing ---------------------------------------------------------------------------
    var last = null, acc = 0, dt = D.t.length > 1 ? (D.t[n - 1] - D.t[0]) / (n - 1) : 0.1;
    function tick(ts) {
      if (!self.playing) { last = null; return; }
      if (last !== null) {
        acc += (ts - last) / 1000 * self.speed / dt;
        var step = Math.floor(acc);
        if (step > 0) { acc -= step; self.setFrame(Math.min(n - 1, self.frame + step)); }
        if (self.frame >= n - 1) { self.pause(); return; }
      }
      last = ts;
      window.requestAnimationFrame(tick);
    }
    this.setFrame = function (k) { self.frame = Math.max(0, Math.min(n - 1, Math.round(k))); self.draw(); };
    this.play = function () {
      if (self.frame >= n - 1) self.frame = 0;
      self.playing = true; play.textContent = "\u275a\u275a pause"; last = null; acc = 0; window.requestAnimationFrame(tick);
    };
    this.pause = function () { self.playing = false; play.textContent = "\u25b6 play"; };
    this.setSpeed = function (s) { self.speed = s; speedSel.value = String(s); };
    play.addEventListener("click", function () { if (self.playing) self.pause(); else self.play(); });
    scrub.addEventListener("input", function () { self.pause(); self.setFrame(+scrub.value); });
    speedSel.addEventListener("change", function () { self.speed = +speedSel.value; });
    focus.addEventListener("change", function () { self.draw(); });
    el.addEventListener("keydown", function (ev) {
      var i = SPEEDS.indexOf(self.speed), used = true;
      if (ev.key === " ") { if (self.playing) self.pause(); else self.play(); }
      else if (ev.key === "ArrowRight") { self.pause(); self.setFrame(self.frame + (ev.shiftKey ? 10 : 1)); }
      else if (ev.key === "ArrowLeft") { self.pause(); self.setFrame(self.frame - (ev.shiftKey ? 10 : 1)); }
      else if (ev.key === "Home") { self.setFrame(0); }
      else if (ev.key === "End") { self.setFrame(n - 1); }
      else if (ev.key === "+" || ev.key === "=") { self.setSpeed(SPEEDS[Math.min(SPEEDS.length - 1, i + 1)]); }
      else if (ev.key === "-") { self.setSpeed(SPEEDS[Math.max(0, i - 1)]); }
      else used = false;
      if (used) ev.preventDefault();
    });
    window.addEventListener("resize", function () { self.draw(); });
    this.draw();
  }

  function init() {
    Array.prototype.forEach.call(document.querySelectorAll(".wb-player"), function (el) {
      if (!el.wbPlayer) el.wbPlayer = new Player(el);
    });
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})();
