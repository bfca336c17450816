/* Rule viewer and surface viewer of a fuzzy system, computed in the page from the data embedded
   in it (workbench/report/viewer.py): sliders for every input; each term's membership degree; each
   rule's firing strength (activation = firing x weight); per output the aggregated set and the
   crisp value, from the fast engine's lookup table where it has one (within the table's error
   bound of the exact value) and by exact inference here (scikit-fuzzy's arithmetic, as
   workbench/fuzzy/inference.py and defuzzify.py compute it: sampled terms interpolated like
   np.interp, hedges, t-/s-norms folded left to right, accumulation in rule order, the output
   universe upsampled at every term's crossing of its cut, then centroid, bisector, mom, som or lom;
   Sugeno: weighted average or sum of constant/linear consequents); and the control surface over
   two chosen inputs (the others at their slider values) with the current point. */
(function () {
  "use strict";
  var EPS = 2.220446049250313e-16;

  // --- arithmetic ------------------------------------------------------------------------------
  function clip(x, lo, hi) { return x < lo ? lo : (x > hi ? hi : x); }
  function wrap(a) {                         // workbench.fuzzy.inspection.wrap_angle: to (-pi, pi]
    if (a > -Math.PI && a <= Math.PI) return a;
    var T = 2 * Math.PI, m = (a + Math.PI) % T;
    if (m < 0) m += T;                       // np.mod takes the sign of the divisor
    var y = m - Math.PI;
    return y === -Math.PI ? Math.PI : y;
  }
  function searchRight(xs, v) {            // number of xs <= v (np.searchsorted side="right")
    var lo = 0, hi = xs.length;
    while (lo < hi) { var m = (lo + hi) >> 1; if (xs[m] <= v) lo = m + 1; else hi = m; }
    return lo;
  }
  function interp(x, xs, fs) {              // np.interp inside the range
    var n = xs.length;
    if (x === xs[n - 1]) return fs[n - 1];
    var j = Math.min(Math.max(searchRight(xs, x) - 1, 0), n - 2);
    var slope = (fs[j + 1] - fs[j]) / (xs[j + 1] - xs[j]);
    return slope * (x - xs[j]) + fs[j];
  }
  var HEDGES = {
    "not": function (m) { return 1.0 - m; }, "very": function (m) { return m * m; },
    "extremely": function (m) { return m * m * m; }, "somewhat": Math.sqrt, "more_or_less": Math.sqrt
  };
  var AND = {
    "min": function (a, b) { return Math.min(a, b); }, "product": function (a, b) { return a * b; },
    "bounded_difference": function (a, b) { return Math.max(0.0, a + b - 1.0); }
  };
  var OR = {
    "max": function (a, b) { return Math.max(a, b); }, "probabilistic_sum": function (a, b) { return a + b - a * b; },
    "bounded_sum": function (a, b) { return Math.min(1.0, a + b); }
  };
  var ACC = {
    "max": function (a, b) { return Math.max(a, b); }, "sum": function (a, b) { return a + b; },
    "probabilistic_sum": function (a, b) { return a + b - a * b; }
  };
  function sig(x, b, c) { return 1.0 / (1.0 + Math.exp(-c * (x - b))); }
  function gauss(x, m, s) { return Math.exp(-Math.pow(x - m, 2.0) / (2 * Math.pow(s, 2.0))); }
  function tri(x, a, b, c) {
    if (x === b) return 1;
    if (a !== b && a < x && x < b) return (x - a) / (b - a);
    if (b !== c && b < x && x < c) return (c - x) / (c - b);
    return 0;
  }
  function rise(x, a, b, lowerAtMiddle) {   // S-curve; at the middle smf takes the upper formula, pimf the lower
    var mid = (a + b) / 2, lower = lowerAtMiddle ? x <= mid : x < mid;
    return lower ? 2.0 * Math.pow((x - a) / (b - a), 2.0) : 1 - 2.0 * Math.pow((x - b) / (b - a), 2.0);
  }
  var SHAPES = {                            // workbench/fuzzy/membership.py at one point
    trimf: function (x, p) { return tri(x, p[0], p[1], p[2]); },
    trapmf: function (x, p) {
      if (x < p[0] || x > p[3]) return 0;
      if (x <= p[1]) return tri(x, p[0], p[1], p[1]);
      if (x >= p[2]) return tri(x, p[2], p[2], p[3]);
      return 1;
    },
    gaussmf: function (x, p) { return gauss(x, p[0], p[1]); },
    gauss2mf: function (x, p) { return x <= p[0] ? gauss(x, p[0], p[1]) : (x > p[2] ? gauss(x, p[2], p[3]) : 1); },
    gbellmf: function (x, p) { return 1.0 / (1.0 + Math.pow(Math.abs((x - p[2]) / p[0]), 2 * p[1])); },
    sigmf: function (x, p) { return sig(x, p[0], p[1]); },
    smf: function (x, p) { return x <= p[0] ? 0 : (x > p[1] ? 1 : rise(x, p[0], p[1], false)); },
    zmf: function (x, p) {
      if (x >= p[1]) return 0;
      if (x < p[0]) return 1;
      return x < (p[0] + p[1]) / 2 ? 1 - 2.0 * Math.pow((x - p[0]) / (p[1] - p[0]), 2.0) : 2.0 * Math.pow((x - p[1]) / (p[1] - p[0]), 2.0);
    },
    pimf: function (x, p) {
      if (x <= p[0] || x >= p[3]) return 0;
      if (x <= p[1]) return rise(x, p[0], p[1], true);
      if (x < p[2]) return 1;
      return x < (p[2] + p[3]) / 2 ? 1 - 2.0 * Math.pow((x - p[2]) / (p[3] - p[2]), 2.0) : 2.0 * Math.pow((x - p[3]) / (p[3] - p[2]), 2.0);
    },
    dsigmf: function (x, p) { return sig(x, p[0], p[1]) - sig(x, p[2], p[3]); },
    psigmf: function (x, p) { return sig(x, p[0], p[1]) * sig(x, p[2], p[3]); }
  };

  function Model(D) {
    this.D = D;
    var outRules = D.outputs.map(function () { return []; });
    D.rules.forEach(function (r, i) { r.then.forEach(function (t) { outRules[t[0]].push([i, t[1]]); }); });
    this.outRules = outRules;
  }
  Model.prototype.degrees = function (xs) {        // per input, per term: membership at the clipped value
    var D = this.D;
    return D.inputs.map(function (v, i) {
      var x = clip(xs[i], v.lo, v.hi);
      return v.terms.map(function (t) { return D.type === "sugeno" ? SHAPES[t.shape](x, t.params) : interp(x, v.universe, t.mu); });
    });
  };
  Model.prototype.activations = function (mu) {
    var D = this.D, inf = D.inference;
    return D.rules.map(function (r) {
      var value = null;
      r.clauses.forEach(function (c) {
        var m = mu[c[0]][c[1]];
        for (var h = c[2].length - 1; h >= 0; h--) m = HEDGES[c[2][h]](m);
        value = value === null ? m : (r.join === "or" ? OR[inf.or] : AND[inf.and])(value, m);
      });
      return value * r.weight;
    });
  };
  Model.prototype.cuts = function (o, acts) {      // output term -> accumulated activation, in rule order
    var acc = ACC[this.D.inference.aggregation], cut = {};
    this.outRules[o].forEach(function (rt) { var a = acts[rt[0]]; cut[rt[1]] = (rt[1] in cut) ? acc(a, cut[rt[1]]) : a; });
    return cut;
  };
  Model.prototype.aggregated = function (o, cut) { // (grid, set) of a Mamdani output
    var out = this.D.outputs[o], x = out.universe, n = x.length, rows = Object.keys(cut).map(Number).sort(function (a, b) { return a - b; });
    var pts = x.slice();
    rows.forEach(function (t) {
      var mf = out.terms[t].mu, y = cut[t];
      for (var i = 0; i < n - 1; i++) {
        var a0 = y === 0 ? mf[i] > 0 : mf[i] >= y, a1 = y === 0 ? mf[i + 1] > 0 : mf[i + 1] >= y;
        if (a0 !== a1) pts.push(x[i] + (y - mf[i]) * (x[i + 1] - x[i]) / (mf[i + 1] - mf[i]));
      }
    });
    pts.sort(function (a, b) { return a - b; });
    var grid = [];
    pts.forEach(function (p) { if (!grid.length || p !== grid[grid.length - 1]) grid.push(p); });
    var agg = grid.map(function () { return 0; }), prod = this.D.inference.implication === "product";
    rows.forEach(function (t) {
      var c = cut[t], mf = out.terms[t].mu;
      if (!(c > 0)) return;
      for (var g = 0; g < grid.length; g++) {
        var v = grid[g], up;
        if (v === x[n - 1]) up = mf[n - 1];
        else { var j = Math.min(Math.max(searchRight(x, v) - 1, 0), n - 2); up = (mf[j + 1] - mf[j]) / (x[j + 1] - x[j]) * (v - x[j]) + mf[j]; }
        agg[g] = Math.max(agg[g], prod ? c * up : Math.min(c, up));
      }
    });
    return { grid: grid, set: agg };
  };
  function centroid(g, a) {
    var num = 0, den = 0;
    for (var i = 0; i < g.length - 1; i++) {
      var dx = g[i + 1] - g[i], s = a[i] + a[i + 1], area = 0.5 * dx * s;
      var m = (s > 0 && dx > 0) ? g[i] + dx * (2.0 * a[i + 1] + a[i]) / (3.0 * s) : 0.0;
      num += m * area; den += area;
    }
    return num / Math.max(den, EPS);
  }
  function bisector(g, a) {
    var n = g.length - 1, accum = [], running = 0, counted = [];
    for (var i = 0; i < n; i++) {
      var real = g[i + 1] - g[i] > 0, c = real && !(a[i] === 0 && a[i + 1] === 0);
      running += c ? 0.5 * (g[i + 1] - g[i]) * (a[i] + a[i + 1]) : 0.0;
      counted.push(c); accum.push(c ? running : 0.0);
    }
    var total = running, index = 0;
    for (i = 0; i < n; i++) { if (accum[i] >= total / 2.0) { index = i; break; } }
    var prev = -1;
    for (i = index - 1; i >= 0; i--) { if (g[i + 1] - g[i] > 0) { prev = i; break; } }
    var sub = total / 2.0 - (prev >= 0 ? accum[prev] : 0.0);
    var x1 = g[index], x2 = g[index + 1], p = a[index], q = a[index + 1], w = x2 - x1, m = (q - p) / w;
    if (p === q) return sub / p + x1;
    if (p === 0.0) return x1 + Math.sqrt(2.0 * sub * w / q);
    if (q === 0.0) return x2 - Math.sqrt(w * w - (2.0 * sub * w / p));
    return x1 - (p - Math.sqrt(p * p + 2.0 * m * sub)) / m;
  }
  function ofMaximum(pick) {
    return function (g, a) {
      var top = Math.max.apply(null, a), sum = 0, k = 0, lo = Infinity, hi = -Infinity;
      for (var i = 0; i < g.length; i++) if (a[i] === top) { sum += g[i]; k++; lo = Math.min(lo, g[i]); hi = Math.max(hi, g[i]); }
      return pick === "mom" ? sum / k : (pick === "som" ? lo : hi);
    };
  }
  var DEFUZZ = { centroid: centroid, bisector: bisector, mom: ofMaximum("mom"), som: ofMaximum("som"), lom: ofMaximum("lom") };

  Model.prototype.exact = function (o, xs, acts) {   // crisp value of output o (NaN where no rule fired)
    var D = this.D, rules = this.outRules[o];
    if (!rules.some(function (rt) { return acts[rt[0]] > 0; })) return NaN;
    if (D.type === "sugeno") {
      var coef = D.outputs[o].coef, num = 0, den = 0;
      rules.forEach(function (rt) {
        var c = coef[rt[1]], z = c[c.length - 1];
        for (var k = 0; k < D.inputs.length; k++) if (c[k] !== 0) z += c[k] * clip(xs[k], D.inputs[k].lo, D.inputs[k].hi);
        num += acts[rt[0]] * z; den += acts[rt[0]];
      });
      return D.inference.defuzzification === "wtsum" ? num : num / den;
    }
    var s = this.aggregated(o, this.cuts(o, acts));
    if (!s.set.some(function (v) { return v > 0; })) return NaN;
    return DEFUZZ[D.inference.defuzzification](s.grid, s.set);
  };
  Model.prototype.table = function (o, xs) {          // the fast engine's lookup (null: no table here)
    var sys = this.D.systems[o], t = sys.table;
    if (!t || !t.values) return null;
    var D = this.D, v = t.values;
    var p = sys.inputs.map(function (i, d) { return (clip(xs[i], D.inputs[i].lo, D.inputs[i].hi) - t.lo[d]) / t.step[d]; });
    // a cell where no rule fires is null in the page (NaN in the engine): NaN if a corner is one
    function at(j) { return v[j] === null ? NaN : v[j]; }
    if (t.size.length === 1) {
      var i = Math.min(Math.max(Math.floor(p[0]), 0), t.size[0] - 2), f = p[0] - i;
      return at(i) + f * (at(i + 1) - at(i));
    }
    var n1 = t.size[1], a = Math.min(Math.max(Math.floor(p[0]), 0), t.size[0] - 2), b = Math.min(Math.max(Math.floor(p[1]), 0), n1 - 2);
    var ff = p[0] - a, g = p[1] - b, k = a * n1 + b;
    return (at(k) * (1 - g) + at(k + 1) * g) * (1 - ff) + (at(k + n1) * (1 - g) + at(k + n1 + 1) * g) * ff;
  };
  Model.prototype.crisp = function (o, xs) {          // what the fast engine gives: table, exact where none / NaN
    var y = this.table(o, xs);
    if (y === null || y !== y) return this.exact(o, xs, this.activations(this.degrees(xs)));
    return y;
  };

  // --- drawing ---------------------------------------------------------------------------------
  var VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141], [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];
  function colour(f) {
    if (!(f === f)) return "rgb(255,255,255)";
    f = clip(f, 0, 1) * (VIRIDIS.length - 1);
    var i = Math.min(Math.floor(f), VIRIDIS.length - 2), r = f - i, a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return "rgb(" + Math.round(a[0] + r * (b[0] - a[0])) + "," + Math.round(a[1] + r * (b[1] - a[1])) + "," + Math.round(a[2] + r * (b[2] - a[2])) + ")";
  }
  var LINE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
  function sized(canvas) {
    var r = window.devicePixelRatio || 1, w = canvas.clientWidth || 300, h = canvas.clientHeight || 150;
    canvas.width = Math.round(w * r); canvas.height = Math.round(h * r);
    var c = canvas.getContext("2d"); c.setTransform(r, 0, 0, r, 0, 0); c.font = "11px sans-serif";
    return { c: c, w: w, h: h };
  }
  function axes(g, lo, hi, ytop, unit) {
    var L = 34, B = 18, W = g.w - L - 6, H = g.h - B - 6;
    return { X: function (x) { return L + W * (x - lo) / (hi - lo); }, Y: function (y) { return 6 + H * (1 - y / ytop); }, L: L, B: B, W: W, H: H,
      frame: function (label) {
        var c = g.c; c.strokeStyle = "#bbb"; c.lineWidth = 1; c.strokeRect(L, 6, W, H); c.fillStyle = "#333";
        c.fillText(String(+lo.toPrecision(3)), L, g.h - 4); var s = String(+hi.toPrecision(3)); c.fillText(s, L + W - c.measureText(s).width, g.h - 4);
        c.fillText(label + (unit ? " [" + unit + "]" : " [-]"), L + W / 2 - c.measureText(label).width / 2, g.h - 4);
        c.fillText(String(+ytop.toPrecision(2)), 2, 14); c.fillText("0", 2, 6 + H);
      } };
  }
  function make(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in attrs) { if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]); }
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmt(v) { return v === v && v !== null ? (+v.toPrecision(6)).toString() : "no rule fired"; }

  function Viewer(el) {
    var D = JSON.parse(el.querySelector("script.wb-data").textContent), M = new Model(D), self = this;
    var xs = D.inputs.map(function (v) { return v.start; });
    this.model = M; this.values = xs;
    el.setAttribute("tabindex", "-1");
    make("p", { "class": "wb-note", text: D.summary }, el);
    var inBox = make("div", { "class": "wb-inputs" }, el), inputs = [];
    D.inputs.forEach(function (v, i) {
      var box = make("div", { "class": "wb-input" }, inBox), lab = make("label", {}, box);
      make("span", { text: v.name + (v.unit ? " [" + v.unit + "]" : "") }, lab);
      var step = String((v.hi - v.lo) / 1000);
      var slider = make("input", { type: "range", min: String(v.lo), max: String(v.hi), step: step, value: String(v.start), "aria-label": v.name, "data-input": v.name }, lab);
      var num = make("input", { type: "number", min: String(v.lo), max: String(v.hi), step: "any", value: String(v.start), "aria-label": v.name + " value" }, lab);
      var cv = make("canvas", { "class": "wb-mf" }, box), deg = make("div", { "class": "wb-degrees" }, box);
      slider.addEventListener("input", function () { self.set(v.name, +slider.value, true); });
      num.addEventListener("change", function () { self.set(v.name, +num.value, true); });
      inputs.push({ slider: slider, num: num, canvas: cv, degrees: deg });
    });
    var rulesBox = make("details", { "class": "wb-rules-box", open: "" }, el);
    make("summary", { text: "Rules: firing strength (activation = firing \u00d7 weight)" }, rulesBox);
    var ruleTable = make("table", { "class": "wb-rules" }, rulesBox);
    var outBox = make("div", { "class": "wb-outputs" }, el), outputs = [];
    D.outputs.forEach(function (o) {
      var box = make("div", { "class": "wb-output" }, outBox);
      var head = make("div", { "class": "wb-crisp", "data-output": o.name }, box);
      var cv = make("canvas", { "class": "wb-out" }, box), note = make("div", { "class": "wb-note" }, box);
      outputs.push({ head: head, canvas: cv, note: note });
    });
    var surf = make("div", { "class": "wb-surface-box" }, outBox);
    var sel = make("div", { "class": "wb-controls" }, surf);
    make("span", { text: "surface of" }, sel);
    var sOut = make("select", { "aria-label": "surface output" }, sel);
    D.outputs.forEach(function (o, k) { make("option", { value: String(k), text: o.name }, sOut); });
    make("span", { text: "over" }, sel);
    var sX = make("select", { "aria-label": "surface x input" }, sel), sY = make("select", { "aria-label": "surface y input" }, sel);
    D.inputs.forEach(function (v, i) { make("option", { value: String(i), text: v.name }, sX); make("option", { value: String(i), text: v.name }, sY); });
    var surfCanvas = make("canvas", { "class": "wb-surface" }, surf), surfNote = make("div", { "class": "wb-note" }, surf);
    function defaults() {
      var sys = D.systems[+sOut.value].inputs;
      sX.value = String(sys.length ? sys[0] : 0);
      sY.value = String(sys.length > 1 ? sys[1] : (D.inputs.length > 1 ? (+sX.value === 0 ? 1 : 0) : 0));
    }
    defaults();
    [sX, sY].forEach(function (s) { s.addEventListener("change", function () { surface = null; self.update(); }); });
    sOut.addEventListener("change", function () { defaults(); surface = null; self.update(); });
    var surface = null, surfaceKey = "";

    this.set = function (name, value, fromUser) {
      var i = D.inputs.map(function (v) { return v.name; }).indexOf(name);
      if (i < 0) throw new Error("unknown input " + name);
      xs[i] = D.inputs[i].angle ? wrap(+value) : +value;
      inputs[i].slider.value = String(value); if (!fromUser || document.activeElement !== inputs[i].num) inputs[i].num.value = String(value);
      self.update();
    };

    this.state = function () {
      var mu = M.degrees(xs), acts = M.activations(mu), out = {};
      D.outputs.forEach(function (o, k) {
        var t = M.table(k, xs);
        out[o.name] = { table: t === null || t !== t ? null : t, exact: M.exact(k, xs, acts), crisp: M.crisp(k, xs), bound: D.systems[k].bound };
      });
      var deg = {}, fire = {};
      D.inputs.forEach(function (v, i) { deg[v.name] = {}; v.terms.forEach(function (t, j) { deg[v.name][t.name] = mu[i][j]; }); });
      D.rules.forEach(function (r, i) { fire[r.label] = acts[i]; });
      return { inputs: xs.slice(), degrees: deg, firing: fire, outputs: out, surface: surface && { output: surface.o, x: surface.xi, y: surface.yi, n: surface.n, point: surface.point } };
    };

    function drawInput(i, mu) {
      var v = D.inputs[i], g = sized(inputs[i].canvas), c = g.c, A = axes(g, v.lo, v.hi, 1.05, v.unit);
      A.frame(v.name);
      v.terms.forEach(function (t, j) {
        c.strokeStyle = LINE[j % LINE.length]; c.lineWidth = 1.3; c.beginPath();
        var ux = v.universe || [], N = D.type === "sugeno" ? 200 : ux.length;
        for (var s = 0; s < N; s++) {
          var x = D.type === "sugeno" ? v.lo + (v.hi - v.lo) * s / (N - 1) : ux[s];
          var y = D.type === "sugeno" ? SHAPES[t.shape](x, t.params) : t.mu[s];
          if (s) c.lineTo(A.X(x), A.Y(y)); else c.moveTo(A.X(x), A.Y(y));
        }
        c.stroke();
      });
      var x = clip(xs[i], v.lo, v.hi);
      c.strokeStyle = "#000"; c.lineWidth = 1.5; c.beginPath(); c.moveTo(A.X(x), 6); c.lineTo(A.X(x), 6 + A.H); c.stroke();
      var html = v.terms.map(function (t, j) {
        return "<span style=\"color:" + LINE[j % LINE.length] + "\">" + esc(t.name) + "</span> \u03bc = <b data-term=\"" + esc(t.name) + "\">" + mu[i][j].toFixed(4) + "</b>";
      }).join(" \u00b7 ");
      inputs[i].degrees.innerHTML = html + (xs[i] !== x ? " <i>(clipped to " + x + ")</i>" : "");
    }
    function esc(s) { return String(s).replace(/[&<>"]/g, function (ch) { return { "&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;" }[ch]; }); }
    function drawRules(acts) {
      var rows = "<tr><th>rule</th><th>if \u2026 then \u2026</th><th>activation</th><th></th></tr>";
      D.rules.forEach(function (r, i) {
        rows += "<tr data-rule=\"" + esc(r.label) + "\"><td>" + esc(r.label) + "</td><td>" + esc(r.text) + "</td><td>" + acts[i].toFixed(4) +
          "</td><td class=\"bar\"><div class=\"fill\" style=\"width:" + (100 * clip(acts[i], 0, 1)).toFixed(1) + "%\"></div></td></tr>";
      });
      ruleTable.innerHTML = rows;
    }
    function drawOutput(k, acts) {
      var o = D.outputs[k], g = sized(outputs[k].canvas), c = g.c, sys = D.systems[k];
      var t = M.table(k, xs), ex = M.exact(k, xs, acts), y = (t === null || t !== t) ? ex : t;
      outputs[k].head.textContent = o.name + " = " + fmt(y) + (o.unit ? " " + o.unit : "");
      outputs[k].head.setAttribute("data-crisp", String(y));
      outputs[k].note.textContent = (t === null ? "no lookup table for this output (" + sys.why + "): exact inference in the page" :
        "lookup table: " + fmt(t) + "; exact in the page: " + fmt(ex) + "; the table's error bound: " + (sys.bound === null ? "not measured" : sys.bound.toPrecision(3))) + ".";
      if (D.type === "sugeno") {
        var A = axes(g, o.lo, o.hi, 1.05, o.unit); A.frame(o.name);
        M.outRules[k].forEach(function (rt) {
          var cf = o.coef[rt[1]], z = cf[cf.length - 1];
          for (var q = 0; q < D.inputs.length; q++) if (cf[q] !== 0) z += cf[q] * clip(xs[q], D.inputs[q].lo, D.inputs[q].hi);
          c.strokeStyle = "#1f77b4"; c.lineWidth = 3; c.beginPath(); c.moveTo(A.X(clip(z, o.lo, o.hi)), A.Y(0)); c.lineTo(A.X(clip(z, o.lo, o.hi)), A.Y(acts[rt[0]])); c.stroke();
        });
      } else {
        var cut = M.cuts(k, acts), s = M.aggregated(k, cut), top = Math.max(1.05, Math.max.apply(null, s.set) * 1.05);
        var B = axes(g, o.lo, o.hi, top, o.unit); B.frame(o.name);
        o.terms.forEach(function (term) {
          c.strokeStyle = "#aaa"; c.lineWidth = 1; c.beginPath();
          o.universe.forEach(function (x, q) { if (q) c.lineTo(B.X(x), B.Y(term.mu[q])); else c.moveTo(B.X(x), B.Y(term.mu[q])); });
          c.stroke();
        });
        c.fillStyle = "rgba(255,127,14,0.55)"; c.beginPath(); c.moveTo(B.X(s.grid[0]), B.Y(0));
        s.grid.forEach(function (x, q) { c.lineTo(B.X(x), B.Y(s.set[q])); });
        c.lineTo(B.X(s.grid[s.grid.length - 1]), B.Y(0)); c.closePath(); c.fill();
        A = B;
      }
      if (y === y) { c.strokeStyle = "#d62728"; c.lineWidth = 2; c.beginPath(); c.moveTo(A.X(y), 6); c.lineTo(A.X(y), 6 + A.H); c.stroke(); }
    }
    function drawSurface() {
      var o = +sOut.value, sys = D.systems[o], xi = +sX.value, yi = +sY.value, g = sized(surfCanvas), c = g.c;
      var one = D.inputs.length < 2 || xi === yi || sys.inputs.length < 2;
      sY.style.display = sys.inputs.length < 2 ? "none" : "";
      var others = xs.map(function (v, i) { return (sys.inputs.indexOf(i) >= 0 && i !== xi && (one || i !== yi)) ? v : null; });
      var key = [o, xi, yi, one, JSON.stringify(others)].join("|");
      var vx = D.inputs[xi], vy = D.inputs[yi], out = D.outputs[o];
      if (!surface || surfaceKey !== key) {
        var n = one ? 401 : (sys.table && sys.table.values ? 81 : 41), z = [], p = xs.slice();
        var zlo = Infinity, zhi = -Infinity;
        for (var a = 0; a < n; a++) {
          p[xi] = vx.lo + (vx.hi - vx.lo) * a / (n - 1);
          if (one) { var q = M.crisp(o, p); z.push(q); if (q === q) { zlo = Math.min(zlo, q); zhi = Math.max(zhi, q); } continue; }
          for (var b = 0; b < n; b++) {
            p[yi] = vy.lo + (vy.hi - vy.lo) * b / (n - 1);
            var w = M.crisp(o, p); z.push(w); if (w === w) { zlo = Math.min(zlo, w); zhi = Math.max(zhi, w); }
          }
        }
        surface = { o: out.name, xi: vx.name, yi: one ? null : vy.name, n: n, z: z, lo: zlo, hi: zhi, one: one };
        surfaceKey = key;
      }
      self.surfaceTicks = { x: [], y: [] };
      var S = surface, L = one ? 44 : 58, R = one ? 8 : 56, T = 8, B = 30, W = g.w - L - R, H = g.h - T - B;
      c.clearRect(0, 0, g.w, g.h); c.fillStyle = "#333";
      var cx = L + W * (clip(xs[xi], vx.lo, vx.hi) - vx.lo) / (vx.hi - vx.lo), here = M.crisp(o, xs);
      if (S.one) {
        var zl = S.lo === Infinity ? 0 : S.lo, zh = S.hi === -Infinity ? 1 : (S.hi > zl ? S.hi : zl + 1);
        c.strokeStyle = "#bbb"; c.strokeRect(L, T, W, H); c.strokeStyle = "#1f77b4"; c.lineWidth = 1.5; c.beginPath();
        var started = false;
        S.z.forEach(function (v, a) { if (v !== v) { started = false; return; } var px = L + W * a / (S.n - 1), py = T + H * (1 - (v - zl) / (zh - zl)); if (started) c.lineTo(px, py); else c.moveTo(px, py); started = true; });
        c.stroke();
        if (here === here) { c.fillStyle = "#d62728"; c.beginPath(); c.arc(cx, T + H * (1 - (here - zl) / (zh - zl)), 5, 0, 2 * Math.PI); c.fill(); }
        c.fillStyle = "#333"; c.fillText(String(+zh.toPrecision(3)), 2, T + 10); c.fillText(String(+zl.toPrecision(3)), 2, T + H);
        surfNote.textContent = "Control curve of " + out.name + " over " + vx.name + (sys.inputs.length > 1 ? " (other inputs at their slider values)" : "") +
          "; red: the current point, " + out.name + " = " + fmt(here) + ".";
      } else {
        var lo = S.lo, hi = S.hi > S.lo ? S.hi : S.lo + 1, cw = W / S.n, ch = H / S.n;
        for (var a2 = 0; a2 < S.n; a2++) for (var b2 = 0; b2 < S.n; b2++) {
          var zv = S.z[a2 * S.n + b2];
          c.fillStyle = zv === zv ? colour((zv - lo) / (hi - lo)) : "#d9d9d9";   // grey: no rule fires here
          c.fillRect(L + a2 * cw, T + H - (b2 + 1) * ch, cw + 0.6, ch + 0.6);
        }
        var cy = T + H * (1 - (clip(xs[yi], vy.lo, vy.hi) - vy.lo) / (vy.hi - vy.lo));
        c.strokeStyle = "#fff"; c.lineWidth = 2.5; c.beginPath(); c.arc(cx, cy, 6, 0, 2 * Math.PI); c.stroke();
        c.strokeStyle = "#d62728"; c.lineWidth = 1.5; c.beginPath(); c.arc(cx, cy, 6, 0, 2 * Math.PI); c.stroke();
        for (var k = 0; k < 50; k++) { c.fillStyle = colour(k / 49); c.fillRect(g.w - R + 10, T + H - (k + 1) * H / 50, 12, H / 50 + 0.6); }
        c.fillStyle = "#333"; c.fillText(String(+hi.toPrecision(3)), g.w - R + 24, T + 10); c.fillText(String(+lo.toPrecision(3)), g.w - R + 24, T + H);
        var yl = vy.name + (vy.unit ? " [" + vy.unit + "]" : " [-]");
        c.save(); c.translate(11, T + H / 2 + c.measureText(yl).width / 2); c.rotate(-Math.PI / 2); c.fillText(yl, 0, 0); c.restore();
        var yt = ticks(vy.lo, vy.hi, Math.max(3, Math.floor(H / 40)));
        c.strokeStyle = "#333"; c.lineWidth = 1;
        yt.forEach(function (v) {
          var py = T + H * (1 - (v - vy.lo) / (vy.hi - vy.lo)), t = String(+v.toPrecision(3));
          c.beginPath(); c.moveTo(L - 4, py); c.lineTo(L, py); c.stroke();
          c.fillText(t, L - 6 - c.measureText(t).width, py + 4);
        });
        self.surfaceTicks.y = yt;
        surfNote.textContent = "Control surface of " + out.name + " (colour, " + (out.unit || "-") + ") over " + vx.name + " and " + vy.name +
          (sys.inputs.length > 2 ? ", the other inputs at their slider values" : "") + "; white ring: the current point" + (S.z.some(function (v) { return v !== v; }) ? "; grey: no rule fires" : "") + ", " +
          out.name + " = " + fmt(here) + (sys.table && sys.table.values ? "; drawn from the lookup table." : "; exact inference in the page.");
      }
      c.fillStyle = "#333"; c.strokeStyle = "#333"; c.lineWidth = 1;
      var xt = ticks(vx.lo, vx.hi, Math.max(3, Math.floor(W / 60)));
      xt.forEach(function (v) {
        var px = L + W * (v - vx.lo) / (vx.hi - vx.lo), t = String(+v.toPrecision(3));
        c.beginPath(); c.moveTo(px, T + H); c.lineTo(px, T + H + 4); c.stroke();
        c.fillText(t, Math.min(Math.max(px - c.measureText(t).width / 2, 0), g.w - c.measureText(t).width), g.h - 14);
      });
      self.surfaceTicks.x = xt;
      var xl = vx.name + (vx.unit ? " [" + vx.unit + "]" : " [-]"); c.fillText(xl, L + W / 2 - c.measureText(xl).width / 2, g.h - 2);
    }
    // Tick values of an axis from lo to hi: multiples of 1, 2 or 5 × 10^k, about ``count`` of them.
    function ticks(lo, hi, count) {
      if (!(hi > lo)) return [lo];
      var raw = (hi - lo) / count, mag = Math.pow(10, Math.floor(Math.log10(raw))), step = mag;
      [1, 2, 5, 10].forEach(function (m) { if (raw > m * mag * 0.75) step = m * mag; });
      var out = [];
      for (var v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : +v.toPrecision(12));
      return out;
    }
    this.update = function () {
      var mu = M.degrees(xs), acts = M.activations(mu);
      D.inputs.forEach(function (v, i) { drawInput(i, mu); });
      drawRules(acts);
      D.outputs.forEach(function (o, k) { drawOutput(k, acts); });
      drawSurface();
    };
    window.addEventListener("resize", function () { self.update(); });
    this.update();
  }

  function init() {
    Array.prototype.forEach.call(document.querySelectorAll(".wb-viewer"), function (el) { if (!el.wbViewer) el.wbViewer = new Viewer(el); });
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})();
