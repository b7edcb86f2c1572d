// Draws the report's plots from the page's JSON block (orchestration/analysis/webpage.py):
// time panels (decimated to the visible window, time axes linked, bands shaded, a linear/log
// switch), static Plotly figures, and the attitude view with its time slider. A plot is drawn
// when it comes near the screen, so a long page opens at once; each container gets
// data-rendered="1" once drawn (or data-error), which the browser test reads.
(function () {
  "use strict";
  const DATA = JSON.parse(document.getElementById("report-data").textContent);
  const CONFIG = {responsive: true, displaylogo: false, modeBarButtonsToRemove: ["select2d", "lasso2d"]};
  const BUCKETS = 1500;            // min/max pairs per trace: about two points per screen pixel
  const cache = {};
  const timeDivs = [];             // rendered time panels: {div, panel}
  const state = {range: null, cursor: null, syncing: 0};

  function arr(name) {
    if (!(name in cache)) {
      const a = DATA.arrays[name];
      const bin = atob(a.b64);
      const bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      cache[name] = a.dtype === "f8" ? new Float64Array(bytes.buffer) : new Float32Array(bytes.buffer);
    }
    return cache[name];
  }

  function lowerBound(t, x) {
    let lo = 0, hi = t.length;
    while (lo < hi) { const m = (lo + hi) >> 1; if (t[m] < x) lo = m + 1; else hi = m; }
    return lo;
  }

  // The samples of [range] (one more on each side, so lines reach the edges), reduced to the
  // smallest and largest value of each of BUCKETS slices when there are more: a peak is never lost.
  function visible(t, y, range) {
    let i0 = 0, i1 = t.length;
    if (range) {
      i0 = Math.max(0, lowerBound(t, range[0]) - 1);
      i1 = Math.min(t.length, lowerBound(t, range[1]) + 1);
    }
    const n = i1 - i0;
    if (n <= 2 * BUCKETS) return [t.subarray(i0, i1), y.subarray(i0, i1)];
    const xs = new Float64Array(2 * BUCKETS), ys = new Float32Array(2 * BUCKETS);
    let k = 0;
    for (let b = 0; b < BUCKETS; b++) {
      const a = i0 + Math.floor(b * n / BUCKETS), e = i0 + Math.floor((b + 1) * n / BUCKETS);
      let lo = a, hi = a;
      for (let i = a + 1; i < e; i++) {
        if (y[i] < y[lo] || y[lo] !== y[lo]) lo = i;
        if (y[i] > y[hi] || y[hi] !== y[hi]) hi = i;
      }
      const first = Math.min(lo, hi), second = Math.max(lo, hi);
      xs[k] = t[first]; ys[k++] = y[first];
      xs[k] = t[second]; ys[k++] = y[second];
    }
    return [xs, ys];
  }

  // A trace's values; with `minus` (a comparison), the difference of two arrays on one grid.
  function values(tr) {
    if (!tr.minus) return arr(tr.y);
    const key = tr.y + " - " + tr.minus;
    if (!(key in cache)) {
      const a = arr(tr.y), b = arr(tr.minus), d = new Float32Array(a.length);
      for (let i = 0; i < a.length; i++) d[i] = a[i] - b[i];
      cache[key] = d;
    }
    return cache[key];
  }

  function traceXY(panel, range) {
    const xs = [], ys = [];
    for (const tr of panel.traces) {
      const [x, y] = visible(arr(tr.x), values(tr), range);
      xs.push(x); ys.push(y);
    }
    return {x: xs, y: ys};
  }

  function bandShapes(panel) {
    const b = DATA.timeplots.bands || {};
    const shapes = [];
    if (panel.bands === false) return shapes;
    for (const [x0, x1] of b.eclipses || [])
      shapes.push({type: "rect", xref: "x", yref: "paper", x0, x1, y0: 0, y1: 1, layer: "below",
                   fillcolor: "rgba(70,70,100,0.14)", line: {width: 0}});
    for (const m of b.modes || [])
      shapes.push({type: "rect", xref: "x", yref: "paper", x0: m.x0, x1: m.x1, y0: 1.0, y1: 1.045,
                   fillcolor: m.color, line: {width: 0}});
    for (const e of b.events || [])
      shapes.push({type: "line", xref: "x", yref: "paper", x0: e.x, x1: e.x, y0: 0, y1: 1,
                   line: {color: "#aa3377", width: 1.2, dash: "dashdot"}});
    for (const h of panel.hlines || [])
      shapes.push({type: "line", xref: "paper", yref: "y", x0: 0, x1: 1, y0: h.y, y1: h.y,
                   line: {color: h.color || "#cc3311", width: 1, dash: "dash"}});
    return shapes;
  }

  function cursorShape(x) {
    return {type: "line", xref: "x", yref: "paper", x0: x, x1: x, y0: 0, y1: 1, name: "cursor",
            line: {color: "#444", width: 1}};
  }

  function logMenu(panel) {
    const set = type => [{"yaxis.type": type, "yaxis.autorange": true}];
    return [{type: "buttons", direction: "left", showactive: true, active: panel.logDefault ? 1 : 0,
             x: 1.015, xanchor: "left", y: 0, yanchor: "bottom", pad: {r: 0, t: 0, b: 0, l: 0},
             font: {size: 11}, buttons: [{label: "linear", method: "relayout", args: set("linear")},
                                         {label: "log", method: "relayout", args: set("log")}]}];
  }

  function renderTime(div, panel) {
    const xy = traceXY(panel, state.range);
    const traces = panel.traces.map((tr, i) => ({
      type: "scatter", mode: "lines", name: tr.name, x: xy.x[i], y: xy.y[i], showlegend: tr.legend !== false,
      legendgroup: tr.name, line: {color: tr.color || undefined, dash: tr.dash, width: tr.width, shape: tr.shape},
      hovertemplate: "%{y:.4g}" + (panel.ylabel ? " " + panel.ylabel : "")}));
    const events = (DATA.timeplots.bands || {}).events || [];
    const shapes = bandShapes(panel);
    if (state.cursor !== null) shapes.push(cursorShape(state.cursor));
    const layout = {
      height: panel.height || 250, margin: {l: 70, r: 170, t: 34, b: 40},
      title: {text: panel.title, font: {size: 13}, x: 0, xanchor: "left", xref: "paper", y: 0.98},
      xaxis: {title: {text: DATA.timeplots.xlabel, standoff: 4}, showspikes: true, spikemode: "across",
              spikethickness: 1, spikecolor: "#888", spikedash: "solid",
              range: state.range ? state.range.slice() : undefined, autorange: state.range ? false : true},
      yaxis: {title: {text: panel.ylabel}, type: panel.logDefault ? "log" : "linear", exponentformat: "power",
              tickvals: panel.yticks ? panel.yticks.vals : undefined,
              ticktext: panel.yticks ? panel.yticks.text : undefined},
      hovermode: "x unified", showlegend: true,
      legend: {font: {size: 11}, x: 1.015, xanchor: "left", y: 1, yanchor: "top"},
      shapes, updatemenus: panel.log ? logMenu(panel) : [],
      annotations: panel === firstPanel() ? events.map(e => ({x: e.x, y: 1, yref: "paper", text: e.label,
        showarrow: false, xanchor: "left", yanchor: "top", font: {size: 10, color: "#aa3377"}})) : []};
    return Plotly.newPlot(div, traces, layout, CONFIG).then(() => {
      timeDivs.push({div, panel});
      div._panel = panel;
      follower.observe(div);
      div.on("plotly_relayout", ev => onRelayout(div, ev));
      div.on("plotly_click", ev => { if (ev.points && ev.points.length) moveTo(ev.points[0].x); });
    });
  }

  function firstPanel() { return DATA.timeplots.panels[0]; }

  function onRelayout(div, ev) {
    if (state.syncing) return;
    let range;
    if ("xaxis.range[0]" in ev) range = [ev["xaxis.range[0]"], ev["xaxis.range[1]"]];
    else if ("xaxis.range" in ev) range = ev["xaxis.range"].slice();
    else if (ev["xaxis.autorange"]) range = null;
    else return;
    setRange(range, div);
  }

  // The same time window and cursor on every panel, each redrawn from the samples inside the
  // window; a panel's own y zoom is kept, the others fit their y axis to the window. Panels
  // away from the screen are marked and follow when they come near it, so a zoom costs the
  // panels in view, not the page's hundred.
  function near(div) {
    const r = div.getBoundingClientRect();
    return r.bottom > -300 && r.top < innerHeight + 300;
  }

  function follow(div, keepY) {
    div._stale = false;
    const lay = {"xaxis.range": state.range ? state.range.slice() : null, "xaxis.autorange": !state.range,
                 shapes: bandShapes(div._panel).concat(state.cursor !== null ? [cursorShape(state.cursor)] : [])};
    if (!keepY) lay["yaxis.autorange"] = true;
    state.syncing++;
    return Plotly.update(div, traceXY(div._panel, state.range), lay).finally(() => { state.syncing--; });
  }

  function setRange(range, source) {
    state.range = range;
    for (const {div} of timeDivs) {
      if (near(div)) follow(div, div === source);
      else div._stale = true;
    }
  }

  const follower = new IntersectionObserver(entries => {
    for (const e of entries) if (e.isIntersecting && e.target._stale) follow(e.target, false);
  }, {rootMargin: "300px 0px"});

  function setCursor(x) {
    state.cursor = x;
    for (const {div} of timeDivs) {
      if (!near(div)) { div._stale = true; continue; }
      const shapes = (div.layout.shapes || []).filter(s => s.name !== "cursor");
      shapes.push(cursorShape(x));
      state.syncing++;
      Plotly.relayout(div, {shapes}).finally(() => { state.syncing--; });
    }
  }

  let moveTo = () => {};           // set by the attitude view

  function renderFigure(div, fig) {
    return Plotly.newPlot(div, fig.data, fig.layout, CONFIG).then(() => {
      div.on("plotly_click", ev => {
        const url = ev.points && ev.points.length && ev.points[0].customdata;
        if (typeof url === "string" && url) window.location.href = url;
      });
    });
  }

  // ---------------------------------------------------------------- attitude view
  function renderAttitude(div, view) {
    const t = arr(view.t), n = t.length;
    const vec = view.vectors.map(v => arr(v.key));
    const at = (a, k) => [a[3 * k], a[3 * k + 1], a[3 * k + 2]];
    const frameAxes = view.axes.map((label, i) => {
      const e = [0, 0, 0]; e[i] = 1.15;
      return {type: "scatter3d", mode: "lines+text", x: [0, e[0]], y: [0, e[1]], z: [0, e[2]], text: ["", label],
              line: {color: "#bbbbbb", width: 2}, textfont: {color: "#888", size: 10}, hoverinfo: "skip",
              showlegend: false};
    });
    const traces = frameAxes.slice();
    if (view.trail) {
      const p = arr(view.trail.key);
      const xs = [], ys = [], zs = [];
      for (let k = 0; k < p.length / 3; k++) { xs.push(p[3 * k]); ys.push(p[3 * k + 1]); zs.push(p[3 * k + 2]); }
      traces.push({type: "scatter3d", mode: "lines", name: view.trail.name, x: xs, y: ys, z: zs,
                   line: {color: "rgba(120,120,120,0.55)", width: 1.5}, hoverinfo: "skip"});
    }
    const first = traces.length;
    view.vectors.forEach((v, i) => {
      const [x, y, z] = at(vec[i], 0);
      traces.push({type: "scatter3d", mode: "lines+markers+text", name: v.name, x: [0, x], y: [0, y], z: [0, z],
                   text: ["", v.name], line: {color: v.color, width: 6}, marker: {size: [0, 4], color: v.color},
                   textfont: {color: v.color, size: 11}, hovertemplate: v.name + " (%{x:.3f}, %{y:.3f}, %{z:.3f})<extra></extra>"});
    });
    const box = {range: [-1.25, 1.25], zeroline: false, showbackground: false, title: {text: ""}};
    const layout = {height: 520, margin: {l: 0, r: 0, t: 10, b: 0}, showlegend: true, legend: {x: 0, y: 1},
                    scene: {aspectmode: "cube", xaxis: box, yaxis: box, zaxis: box,
                            camera: {eye: {x: 1.4, y: 1.1, z: 0.8}}}, uirevision: "keep"};
    const controls = document.createElement("div");
    controls.className = "slider";
    controls.innerHTML = "<button type='button'>play</button><input type='range' min='0' step='1'>" +
                         "<span class='readout'></span>";
    div.after(controls);
    const [play, slider, readout] = controls.children;
    slider.max = String(n - 1);
    slider.value = "0";
    const modeNames = {0: "STANDBY", 1: "ACQUISITION", 2: "NOMINAL", 3: "TWO_AXIS"};
    let pending = null;
    function show(k) {
      const update = {x: [], y: [], z: []};
      vec.forEach(a => { const [x, y, z] = at(a, k); update.x.push([0, x]); update.y.push([0, y]); update.z.push([0, z]); });
      Plotly.restyle(div, update, view.vectors.map((_, i) => first + i));
      let text = `${DATA.timeplots.xlabel.replace("time ", "t ")} = ${t[k].toFixed(4).replace(/\.?0+$/, "")}`;
      if (view.mode) text += `; mode ${modeNames[arr(view.mode)[k]] || arr(view.mode)[k]}`;
      if (view.illumination) text += arr(view.illumination)[k] < 0.5 ? "; eclipse" : "; sunlit";
      readout.textContent = text;
      if (pending === null) pending = requestAnimationFrame(() => { pending = null; setCursor(t[+slider.value]); });
    }
    slider.addEventListener("input", () => show(+slider.value));
    let timer = null;
    play.addEventListener("click", () => {
      if (timer) { clearInterval(timer); timer = null; play.textContent = "play"; return; }
      play.textContent = "pause";
      const stride = Math.max(1, Math.round(n / 600));
      timer = setInterval(() => {
        const k = Math.min(n - 1, +slider.value + stride);
        slider.value = String(k); show(k);
        if (k === n - 1) play.click();
      }, 33);
    });
    moveTo = x => { const k = Math.min(n - 1, lowerBound(t, x)); slider.value = String(k); show(k); };
    return Plotly.newPlot(div, traces, layout, CONFIG).then(() => show(0));
  }

  // ---------------------------------------------------------------- lazy drawing
  function draw(div) {
    if (div.dataset.state) return;
    div.dataset.state = "drawing";
    let job;
    if (div.dataset.panel) job = renderTime(div, DATA.timeplots.panels.find(p => p.id === div.dataset.panel));
    else if (div.dataset.figure) job = renderFigure(div, DATA.figures[div.dataset.figure]);
    else job = renderAttitude(div, DATA.attitude);
    job.then(() => { div.dataset.rendered = "1"; },
             err => { div.dataset.error = String(err); console.error(err); });
  }

  const divs = Array.from(document.querySelectorAll(".plot, #attitude"));
  const observer = new IntersectionObserver(entries => {
    for (const e of entries) if (e.isIntersecting) { observer.unobserve(e.target); draw(e.target); }
  }, {rootMargin: "600px 0px"});
  divs.forEach(d => observer.observe(d));
})();
