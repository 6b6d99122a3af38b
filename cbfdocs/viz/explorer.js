/* cbfdocs in-page explorer: fills a Bokeh document from precomputed runs.
 *
 * The data file of an explorer sets window.cbfdocsExplorerData[name] (see
 * cbfdocs/viz/explorer.py); every Bokeh callback of the document calls
 * window.cbfdocsExplorer.handle(name, what, cb_obj, models). Arrays are decoded here exactly as
 * cbfdocs/viz/encoding.py decodes them in Python.
 */
(function () {
  "use strict";
  if (window.cbfdocsExplorer) return;
  const registry = (window.cbfdocsExplorerData = window.cbfdocsExplorerData || {});
  const NAN_CODE = -32768, POS_INF = 32767, NEG_INF = -32767;

  function bytes(b64) {
    const bin = atob(b64);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }

  function ints(b64, width) {
    const raw = bytes(b64);
    const view = new DataView(raw.buffer);
    const n = raw.length / width;
    const out = new Array(n);
    for (let i = 0; i < n; i++) {
      out[i] = width === 4 ? view.getInt32(4 * i, true) : view.getInt16(2 * i, true);
    }
    return out;
  }

  function dequantise(q) {
    if (q._values) return q._values;
    const codes = ints(q.d, 2);
    const out = new Float64Array(codes.length);
    for (let i = 0; i < codes.length; i++) {
      const c = codes[i];
      out[i] = c === NAN_CODE ? NaN : c === POS_INF ? Infinity : c === NEG_INF ? -Infinity
        : q.o + q.s * c;
    }
    q._values = out;
    return out;
  }

  function formatNumber(n, digits, plus) {
    const sign = n < 0 ? "-" : plus ? "+" : "";
    const m = Math.abs(n);
    if (digits === 0) return sign + String(m);
    const p = Math.pow(10, digits);
    const whole = Math.floor(m / p), frac = m - whole * p;
    return sign + whole + "." + String(frac).padStart(digits, "0");
  }

  function decodeTexts(packed) {
    if (packed._texts) return packed._texts;
    const index = bytes(packed.i);
    const values = packed.k ? ints(packed.v, packed.w) : [];
    const out = new Array(index.length);
    for (let f = 0; f < index.length; f++) {
      const [parts, formats] = packed.t[index[f]];
      let text = parts[0];
      for (let j = 0; j < formats.length; j++) {
        text += formatNumber(values[f * packed.k + j], formats[j][0], formats[j][1]) + parts[j + 1];
      }
      out[f] = text;
    }
    packed._texts = out;
    return out;
  }

  function escapeHtml(text) {
    return String(text).replace(/[&<>"]/g, (c) => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;"})[c]);
  }

  function get(models, key) {
    return models instanceof Map ? models.get(key) : models[key];
  }

  function arrows(sourceData, px, py, vx, vy) {
    sourceData.x0.push(px);
    sourceData.y0.push(py);
    sourceData.x1.push(px + vx);
    sourceData.y1.push(py + vy);
  }

  class Explorer {
    constructor(name, models) {
      const data = registry[name];
      if (!data) throw new Error("cbfdocs explorer: no data for " + name);
      this.name = name;
      this.data = data;
      this.models = models;
      this.selection = data.parameters.map((p) => p.default);
      this.frame = 0;
      this.time = 0;
      this.speed = 1;
      this.timer = null;
      this.renders = 0;
      this.syncing = false;
      const goal = data.parameters.find((p) => p.kind === "goal");
      const candidates = get(models, "candidates");
      candidates.data = goal
        ? {x: goal.points.map((p) => p[0]), y: goal.points.map((p) => p[1])}
        : {x: [], y: []};
      const range = get(models, "x_range");
      range.start = 0;
      range.end = data.end_time;
      this.setRun();
    }

    get runKey() {
      return this.selection.join(",");
    }

    setRun() {
      const run = this.data.runs[this.runKey];
      if (!run) throw new Error("cbfdocs explorer: no run " + this.runKey);
      this.run = run;
      this.t = dequantise(run.t);
      this.pos = dequantise(run.pos);
      this.unom = dequantise(run.unom);
      this.u = dequantise(run.u);
      this.vel = run.vel ? dequantise(run.vel) : null;
      if (!run._status) run._status = bytes(run.status);
      this.status = run._status;
      this.texts = run.readouts.map(decodeTexts);
      this.fillRegions();
      const obs = run.obstacles;
      get(this.models, "obstacles").data = {
        x: obs.map((o) => o[0]), y: obs.map((o) => o[1]),
        r: obs.map((o) => o[2]), rs: obs.map((o) => o[3]),
      };
      this.fillStrip();
      this.fillPanels();
      const slider = get(this.models, "time");
      const end = this.t[this.t.length - 1];
      // A new range may move the slider's value; that is not the reader moving it.
      this.syncing = true;
      try {
        slider.end = end;
        slider.step = this.t.length > 1 ? Math.max(end / (this.t.length - 1), 1e-3) : 1;
      } finally {
        this.syncing = false;
      }
      this.time = Math.min(this.time, end);
      if (run.view) {  // each run fills the scene (multi-agent layouts differ in size)
        const sx = get(this.models, "scene_x"), sy = get(this.models, "scene_y");
        sx.start = run.view.x[0]; sx.end = run.view.x[1];
        sy.start = run.view.y[0]; sy.end = run.view.y[1];
      }
      // The time axes span this run (a short run does not sit in a half-empty plot).
      const range = get(this.models, "x_range");
      range.start = 0;
      range.end = end > 0 ? end : 1;
      get(this.models, "run_label").text = this.describeRun();
      this.showTime(this.time);
    }

    fillRegions() {
      const layers = this.data.style.layers;
      const data = {left: [], right: [], bottom: [], top: [], color: [], edge: [], alpha: []};
      for (const region of this.run.regions || []) {
        const style = layers[region.layer];
        for (const r of region.rects) {
          data.left.push(r[0]); data.bottom.push(r[1]);
          data.right.push(r[2]); data.top.push(r[3]);
          data.color.push(style.color); data.edge.push(style.edge || style.color);
          data.alpha.push(style.alpha);
        }
      }
      get(this.models, "regions").data = data;
    }

    describeRun() {
      const parts = this.data.parameters.map((p, i) =>
        "<span>" + escapeHtml(p.label) + ": <b>" + escapeHtml(p.options[this.selection[i]]) + "</b></span>");
      return '<div class="cbfdocs-run">' + parts.join(" · ") + "</div>";
    }

    worstStatus(f) {
      const n = this.run.robots;
      let worst = 0;
      for (let i = 0; i < n; i++) worst = Math.max(worst, this.status[f * n + i]);
      return worst;
    }

    fillStrip() {
      const colors = this.data.style.status.map((s) => s.color);
      const left = [], right = [], color = [];
      for (let f = 0; f < this.t.length; f++) {
        left.push(this.t[f]);
        right.push(f + 1 < this.t.length ? this.t[f + 1] : this.t[f] + (this.t[f] - (this.t[f - 1] || 0)));
        color.push(colors[this.worstStatus(f)]);
      }
      get(this.models, "strip").data = {left, right, color};
    }

    fillPanels() {
      const sources = get(this.models, "panels");
      this.data.panels.forEach((panel, i) => {
        const data = {t: Array.from(this.t)};
        for (const line of panel.lines) {
          data[line.key] = Array.from(dequantise(this.run.series[line.key]), (v) => (isFinite(v) ? v : NaN));
        }
        sources[i].data = data;
      });
    }

    frameAt(time) {
      let lo = 0, hi = this.t.length - 1;
      while (lo < hi) {
        const mid = (lo + hi + 1) >> 1;
        if (this.t[mid] <= time + 1e-9) lo = mid; else hi = mid - 1;
      }
      return lo;
    }

    showTime(time) {
      this.time = time;
      this.frame = this.frameAt(time);
      // One clock: the slider shows the time of the frame drawn, as the scene's clock does
      // (play keeps its own, finer time in this.time).
      const slider = get(this.models, "time");
      const shown = this.t[this.frame];
      if (Math.abs(slider.value - shown) > 1e-9) {
        this.syncing = true;
        try { slider.value = shown; } finally { this.syncing = false; }
      }
      this.render();
    }

    render() {
      const f = this.frame, n = this.run.robots, m = this.models;
      const style = this.data.style;
      const scale = style.arrow_scale;
      const robots = {x: [], y: [], color: [], r: [], rim: [], rim_width: []};
      const marks = this.run.marks;
      const marked = new Set(marks ? marks.indices : []);
      const trail = {xs: [], ys: []};
      const nominal = {x0: [], y0: [], x1: [], y1: []};
      const filtered = {x0: [], y0: [], x1: [], y1: []};
      const velocity = {x0: [], y0: [], x1: [], y1: []};
      for (let i = 0; i < n; i++) {
        const j = 2 * (f * n + i);
        const px = this.pos[j], py = this.pos[j + 1];
        robots.x.push(px);
        robots.y.push(py);
        robots.color.push(style.status[this.status[f * n + i]].color);
        const mark = marked.has(i), other = marks && !mark;
        robots.r.push(style.robot_radius * (other ? marks.others_scale : 1));
        robots.rim.push(mark ? "#111111" : other ? "#666666" : "#000000");
        robots.rim_width.push(mark ? 3.5 : other ? 1 : 1.5);
        const xs = [], ys = [];
        for (let g = 0; g <= f; g++) {
          xs.push(this.pos[2 * (g * n + i)]);
          ys.push(this.pos[2 * (g * n + i) + 1]);
        }
        trail.xs.push(xs);
        trail.ys.push(ys);
        arrows(nominal, px, py, scale * this.unom[j], scale * this.unom[j + 1]);
        arrows(filtered, px, py, scale * this.u[j], scale * this.u[j + 1]);
        if (this.vel) arrows(velocity, px, py, scale * this.vel[j], scale * this.vel[j + 1]);
      }
      get(m, "robots").data = robots;
      const radius = this.run.agent_radius || 0;  // multi-agent runs: each agent's safety disc
      get(m, "discs").data = radius > 0
        ? {x: robots.x, y: robots.y, r: robots.x.map(() => radius)}
        : {x: [], y: [], r: []};
      get(m, "trail").data = trail;
      this.renderGraph(f);
      get(m, "nominal").data = nominal;
      get(m, "filtered").data = filtered;
      get(m, "velocity").data = velocity;
      this.renderGoal(f);
      this.renderOverlays(f);
      get(m, "clock").text = "t = " + this.t[f].toFixed(2) + " s";
      for (const cursor of get(m, "cursors")) cursor.location = this.t[f];
      const rows = this.data.readouts.map((name, r) =>
        "<tr><th>" + escapeHtml(name) + "</th><td>" + escapeHtml(this.texts[r][f]) + "</td></tr>");
      get(m, "readout").text =
        '<table class="cbfdocs-readouts"><tbody>' + rows.join("") + "</tbody></table>";
      this.renders += 1;
    }

    renderGraph(f) {
      const graph = this.run.graph, n = this.run.robots;
      const edges = {xs: [], ys: [], width: [], alpha: []};
      const disc = {x: [], y: [], r: []};
      if (graph) {
        const w = dequantise(graph.w), k = graph.pairs.length;
        for (let e = 0; e < k; e++) {
          const share = w[f * k + e];
          if (!(share > 0)) continue;
          const [a, b] = graph.pairs[e];
          const ja = 2 * (f * n + a), jb = 2 * (f * n + b);
          edges.xs.push([this.pos[ja], this.pos[jb]]);
          edges.ys.push([this.pos[ja + 1], this.pos[jb + 1]]);
          edges.width.push(0.5 + 3 * share);
          edges.alpha.push(0.25 + 0.75 * share);
        }
        if (graph.centre !== null && graph.radius) {
          const j = 2 * (f * n + graph.centre);
          disc.x.push(this.pos[j]);
          disc.y.push(this.pos[j + 1]);
          disc.r.push(dequantise(graph.radius)[f]);
        }
      }
      get(this.models, "edges").data = edges;
      get(this.models, "range").data = disc;
    }

    renderGoal(f) {
      const goal = this.run.goal, n = this.run.robots;
      const data = {x: [], y: []};
      if (Array.isArray(goal)) {
        for (const g of goal) { data.x.push(g[0]); data.y.push(g[1]); }
      } else {
        const values = dequantise(goal.frames);
        for (let i = 0; i < n; i++) {
          data.x.push(values[2 * (f * n + i)]);
          data.y.push(values[2 * (f * n + i) + 1]);
        }
      }
      get(this.models, "goal").data = data;
    }

    renderOverlays(f) {
      const used = new Set();
      for (const layer of this.run.overlays) {
        const source = get(this.models, layer.layer);
        if (!source) continue;
        const vec = dequantise(layer.vec);
        const pts = layer.points ? null : dequantise(layer.point_frames);
        const data = {x0: [], y0: [], x1: [], y1: []};
        for (let k = 0; k < layer.k; k++) {
          const px = pts ? pts[2 * (f * layer.k + k)] : layer.points[k][0];
          const py = pts ? pts[2 * (f * layer.k + k) + 1] : layer.points[k][1];
          const j = 2 * ((layer.static ? 0 : f) * layer.k + k);
          arrows(data, px, py, vec[j], vec[j + 1]);
        }
        source.data = data;
        used.add(layer.layer);
      }
      for (const name of this.data.overlay_layers || ["field", "estimate"]) {
        if (!used.has(name)) get(this.models, name).data = {x0: [], y0: [], x1: [], y1: []};
      }
    }

    setParameter(index, value) {
      const options = this.data.parameters[index].options.length;
      const chosen = Math.max(0, Math.min(options - 1, Math.round(value)));
      if (chosen === this.selection[index]) return;
      this.selection[index] = chosen;
      this.setRun();
    }

    pickGoal(x, y) {
      const index = this.data.parameters.findIndex((p) => p.kind === "goal");
      if (index < 0) return;
      const points = this.data.parameters[index].points;
      let best = 0, bestDistance = Infinity;
      points.forEach((p, i) => {
        const d = (p[0] - x) ** 2 + (p[1] - y) ** 2;
        if (d < bestDistance) { best = i; bestDistance = d; }
      });
      this.setParameter(index, best);
    }

    togglePlay() {
      const button = get(this.models, "play");
      if (this.timer !== null) {
        clearInterval(this.timer);
        this.timer = null;
        button.label = "▶ play";
        return;
      }
      const end = this.t[this.t.length - 1];
      if (this.time >= end - 1e-9) this.showTime(0);
      let last = performance.now();
      button.label = "❚❚ pause";
      this.timer = setInterval(() => {
        const now = performance.now();
        const next = Math.min(this.time + this.speed * (now - last) / 1000, end);
        last = now;
        this.showTime(next);
        if (next >= end) this.togglePlay();
      }, 40);
    }
  }

  const instances = {};

  function instance(name, models) {
    if (!instances[name]) instances[name] = new Explorer(name, models);
    return instances[name];
  }

  window.cbfdocsExplorer = {
    instances,
    handle(name, what, obj, models) {
      const ex = instance(name, models);
      if (what === "ready") return;
      if (what === "time") {
        // The slider shows the drawn frame's time; that value coming back (as Bokeh echoes a
        // value after a new range) is not a move.
        const echo = Math.abs(obj.value - ex.t[ex.frame]) <= 1e-9;
        if (!ex.syncing && !echo && Math.abs(obj.value - ex.time) > 1e-9) ex.showTime(obj.value);
      } else if (what === "play") {
        ex.togglePlay();
      } else if (what === "speed") {
        ex.speed = parseFloat(obj.value) || 1;
      } else if (what === "tap") {
        ex.pickGoal(obj.x, obj.y);
      } else if (what.startsWith("param:")) {
        const index = parseInt(what.slice(6), 10);
        ex.setParameter(index, obj.active !== undefined && obj.value === undefined ? obj.active : obj.value);
      }
    },
  };
})();
