// report.js: the interactive part of a magmas report.html (experiments/studies/report.hpp).
// Hand-written canvas code, no library: the report must open from disk with no network, and
// the project has no npm or JavaScript build step. CMake embeds this file into the magmas
// binary (report_assets.hpp); the writer puts it inline in every report.
//
// Data: the JSON in <script id="magmas-data"> (written by report.cpp). Geometry in metres,
// world frame (y up); see report.hpp for the load and thrust formulas drawn here.
// Testing: the fragment #t=SECONDS&group=G&exaggeration=E opens paused at t; the page's state
// (errors, frames shown, pixel positions of the joints and the tip) is written as JSON into
// <pre id="magmas-state">.
'use strict';
(function () {
  var errors = [];
  window.addEventListener('error', function (e) {
    errors.push('error: ' + (e.message || String(e)) + (e.lineno ? ' (line ' + e.lineno + ')' : ''));
    writeState();
  });
  window.addEventListener('unhandledrejection', function (e) {
    errors.push('unhandled rejection: ' + String(e.reason));
    writeState();
  });
  var consoleError = console.error;
  console.error = function () {
    errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    writeState();
    consoleError.apply(console, arguments);
  };

  var D = JSON.parse(document.getElementById('magmas-data').textContent);
  var M = D.model;
  var COLORS = ['#2ca02c', '#d62728', '#1f77b4', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf'];
  var JOINT_COLOR = 'rgb(212,0,212)';
  var TIP_COLOR = 'rgb(0,150,0)';

  function el(tag, attrs, parent) {
    var e = document.createElement(tag);
    if (attrs) for (var k in attrs) {
      if (k === 'text') e.textContent = attrs[k];
      else if (k === 'html') e.innerHTML = attrs[k];
      else e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }
  function esc(s) {
    return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
  }
  function fmt(v) {
    if (v === null || v === undefined) return '-';
    if (typeof v !== 'number') return String(v);
    if (v === 0) return '0';
    var a = Math.abs(v);
    return (a >= 1e5 || a < 1e-3) ? v.toExponential(3) : String(Number(v.toPrecision(5)));
  }
  function hashParams() {
    var out = {};
    var h = window.location.hash.replace(/^#/, '');
    if (!h) return out;
    h.split('&').forEach(function (kv) {
      var p = kv.split('=');
      if (p.length === 2) out[decodeURIComponent(p[0])] = decodeURIComponent(p[1]);
    });
    return out;
  }

  // ---- page skeleton ----
  var app = document.getElementById('app');
  el('h1', {text: D.title}, app);
  el('p', {class: 'meta', text: D.version + ' \u00b7 study: ' + D.study +
    ' \u00b7 n = ' + M.n + ' links, m = ' + M.m + ' modes, k = ' + M.k + ' aerial robot(s)'}, app);

  // ---- animation ----
  var groups = [];
  D.runs.forEach(function (r, i) {
    if (!r.animate) return;
    var g = groups.filter(function (x) { return x.name === r.group; })[0];
    if (!g) { g = {name: r.group, runs: []}; groups.push(g); }
    g.runs.push(i);
  });
  var params = hashParams();
  var anim = {t: 0, playing: true, speed: 1, group: 0, exaggeration: 20, last: null};
  if (params.group !== undefined) anim.group = Math.max(0, Math.min(groups.length - 1, parseInt(params.group, 10) || 0));
  if (params.exaggeration !== undefined) anim.exaggeration = Math.max(0, parseFloat(params.exaggeration));
  if (!isFinite(anim.exaggeration)) anim.exaggeration = 1;
  if (params.t !== undefined) { anim.t = Math.max(0, parseFloat(params.t) || 0); anim.playing = false; }

  var sec = el('section', {id: 'animation'}, app);
  el('h2', {text: 'Animation'}, sec);
  var controls = el('div', {class: 'controls'}, sec);
  var groupSel = el('select', {id: 'group', title: 'runs shown side by side'}, controls);
  groups.forEach(function (g, i) { el('option', {value: String(i), text: g.name}, groupSel); });
  groupSel.value = String(anim.group);
  var playBtn = el('button', {id: 'play', type: 'button'}, controls);
  var speedSel = el('select', {id: 'speed', title: 'speed (simulated s per s)'}, controls);
  [0.1, 0.25, 0.5, 1, 2, 4].forEach(function (s) { el('option', {value: String(s), text: s + '\u00d7'}, speedSel); });
  speedSel.value = '1';
  var slider = el('input', {id: 'time', type: 'range', min: '0', max: '1', step: '0.001', value: '0'}, controls);
  var timeLabel = el('span', {class: 'time'}, controls);
  el('label', {for: 'exaggeration', text: 'deflection \u00d7'}, controls);
  var exInput = el('input', {id: 'exaggeration', type: 'number', min: '0', max: '1000', step: '1',
    value: String(anim.exaggeration), title: 'exaggeration of the load deflection w(x)'}, controls);
  el('p', {class: 'note', text: 'Arm: grey links, magenta joints. Load: orange, drawn from its mode shapes ' +
    '(deflection multiplied by the factor at the right; 1 = true scale). Aerial robots: black bodies, red thrust ' +
    'vectors (longest = largest thrust of the group). Blue: the load tip\u2019s trace; green dot: the tip; ' +
    'dashed: the reference, its marker at the current time.'}, sec);
  var panelsDiv = el('div', {class: 'panels'}, sec);
  var panels = [];

  function frameAt(run, t) {
    var ts = run.frames.t;
    var lo = 0, hi = ts.length - 1;
    if (t <= ts[0]) return 0;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t + 1e-9) lo = mid; else hi = mid;
    }
    // nearest of the two neighbours
    return (t - ts[lo] <= ts[hi] - t) ? lo : hi;
  }
  function loadPoint(f, i, xs, phiRow, e) {
    var w = 0;
    for (var j = 0; j < M.m; ++j) w += phiRow[j] * f.delta[i][j];
    var c = Math.cos(f.angle[i]), s = Math.sin(f.angle[i]);
    var n = 2 * M.n;
    var px = f.joints[i][n], py = f.joints[i][n + 1];
    return [px + xs * c - e * w * s, py + xs * s + e * w * c];
  }
  function groupTimeEnd(g) {
    var end = 0;
    g.runs.forEach(function (ri) { var ts = D.runs[ri].frames.t; end = Math.max(end, ts[ts.length - 1]); });
    return end;
  }
  function buildPanels() {
    panelsDiv.innerHTML = '';
    panels = [];
    var g = groups[anim.group];
    if (!g) return;
    var avail = Math.max(300, (document.documentElement.clientWidth || 1200) - 60);
    var w = Math.floor(Math.min(620, (avail - 16 * g.runs.length) / g.runs.length));
    var h = Math.floor(w * 0.78);
    // One world window for the whole group (so the panels compare), from every frame at e = 1.
    var xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity, thrustMax = 0;
    function grow(x, y) { xmin = Math.min(xmin, x); xmax = Math.max(xmax, x); ymin = Math.min(ymin, y); ymax = Math.max(ymax, y); }
    g.runs.forEach(function (ri) {
      var r = D.runs[ri], f = r.frames;
      for (var i = 0; i < f.t.length; ++i) {
        for (var j = 0; j <= M.n; ++j) grow(f.joints[i][2 * j], f.joints[i][2 * j + 1]);
        grow(f.tip[i][0], f.tip[i][1]);
        for (var k = 0; k < M.k; ++k) thrustMax = Math.max(thrustMax, Math.abs(f.thrust[i][k]));
      }
      (r.reference.xy || []).forEach(function (p) { grow(p[0], p[1]); });
    });
    var span = Math.max(xmax - xmin, ymax - ymin, 1e-3);
    xmin -= 0.12 * span; xmax += 0.12 * span; ymin -= 0.12 * span; ymax += 0.25 * span;
    var scale = Math.min(w / (xmax - xmin), h / (ymax - ymin));
    var ox = (w - scale * (xmax + xmin)) / 2, oy = (h + scale * (ymax + ymin)) / 2;
    g.runs.forEach(function (ri, pi) {
      var box = el('figure', {class: 'panel'}, panelsDiv);
      var cv = el('canvas', {width: String(w), height: String(h), 'data-run': String(ri)}, box);
      var dpr = window.devicePixelRatio || 1;
      cv.style.width = w + 'px'; cv.style.height = h + 'px';
      cv.width = Math.round(w * dpr); cv.height = Math.round(h * dpr);
      el('figcaption', {text: D.runs[ri].label}, box);
      panels.push({run: ri, canvas: cv, w: w, h: h, dpr: dpr, ox: ox, oy: oy, scale: scale,
        thrustScale: thrustMax > 0 ? 0.18 * span / thrustMax : 0, color: COLORS[pi % COLORS.length]});
    });
    slider.max = String(groupTimeEnd(g));
  }
  function drawPanel(p, t) {
    var r = D.runs[p.run], f = r.frames, e = anim.exaggeration;
    var ctx = p.canvas.getContext('2d');
    ctx.setTransform(p.dpr, 0, 0, p.dpr, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, p.w, p.h);
    function X(x) { return p.ox + p.scale * x; }
    function Y(y) { return p.oy - p.scale * y; }
    // ground line at y = 0 and the base
    ctx.strokeStyle = '#dddddd'; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(0, Y(0)); ctx.lineTo(p.w, Y(0)); ctx.stroke();
    var i = frameAt(r, t);
    // reference
    var ref = r.reference;
    if (ref.xy && ref.xy.length) {
      ctx.strokeStyle = '#999999'; ctx.setLineDash([5, 4]); ctx.lineWidth = 1.2;
      ctx.beginPath();
      ref.xy.forEach(function (q, j) { if (j) ctx.lineTo(X(q[0]), Y(q[1])); else ctx.moveTo(X(q[0]), Y(q[1])); });
      ctx.stroke(); ctx.setLineDash([]);
      var rj = 0;
      while (rj + 1 < ref.t.length && ref.t[rj + 1] <= f.t[i] + 1e-9) ++rj;
      ctx.strokeStyle = '#ff7f0e'; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(X(ref.xy[rj][0]), Y(ref.xy[rj][1]), 7, 0, 2 * Math.PI); ctx.stroke();
    }
    // tip trace up to now
    ctx.strokeStyle = 'rgba(31,119,180,0.8)'; ctx.lineWidth = 1.2;
    ctx.beginPath();
    for (var j = 0; j <= i; ++j) {
      var tp = loadPoint(f, j, M.load_length, M.phi_tip, e);
      if (j) ctx.lineTo(X(tp[0]), Y(tp[1])); else ctx.moveTo(X(tp[0]), Y(tp[1]));
    }
    ctx.stroke();
    // load
    ctx.strokeStyle = '#e07b00'; ctx.lineWidth = 4; ctx.lineCap = 'round';
    ctx.beginPath();
    for (var a = 0; a < M.xs.length; ++a) {
      var lp = loadPoint(f, i, M.xs[a], M.phi[a], e);
      if (a) ctx.lineTo(X(lp[0]), Y(lp[1])); else ctx.moveTo(X(lp[0]), Y(lp[1]));
    }
    ctx.stroke();
    // aerial robots and their thrust
    for (var k = 0; k < M.k; ++k) {
      var rp = loadPoint(f, i, M.robot_x[k], M.robot_phi[k], e);
      var th = f.att[i][k], c = Math.cos(th), s = Math.sin(th);
      var bx = X(rp[0]), by = Y(rp[1]);
      ctx.save(); ctx.translate(bx, by); ctx.rotate(-th);
      ctx.fillStyle = '#222222'; ctx.fillRect(-14, -4, 28, 5);
      ctx.fillRect(-16, -7, 8, 2); ctx.fillRect(8, -7, 8, 2);
      ctx.restore();
      var L = p.thrustScale * f.thrust[i][k] * p.scale;
      var ex = bx - s * L, ey = by - c * L;
      ctx.strokeStyle = '#d62728'; ctx.fillStyle = '#d62728'; ctx.lineWidth = 2.5;
      ctx.beginPath(); ctx.moveTo(bx, by); ctx.lineTo(ex, ey); ctx.stroke();
      var ang = Math.atan2(ey - by, ex - bx);
      ctx.beginPath(); ctx.moveTo(ex, ey);
      ctx.lineTo(ex - 9 * Math.cos(ang - 0.4), ey - 9 * Math.sin(ang - 0.4));
      ctx.lineTo(ex - 9 * Math.cos(ang + 0.4), ey - 9 * Math.sin(ang + 0.4));
      ctx.closePath(); ctx.fill();
    }
    // arm
    ctx.strokeStyle = '#666666'; ctx.lineWidth = 6; ctx.lineCap = 'round';
    ctx.beginPath();
    for (var q = 0; q <= M.n; ++q) {
      var jx = X(f.joints[i][2 * q]), jy = Y(f.joints[i][2 * q + 1]);
      if (q) ctx.lineTo(jx, jy); else ctx.moveTo(jx, jy);
    }
    ctx.stroke();
    ctx.fillStyle = '#333333';
    ctx.fillRect(X(0) - 10, Y(0), 20, 7);
    var jointsPx = [];
    ctx.fillStyle = JOINT_COLOR;
    for (q = 0; q <= M.n; ++q) {
      var cx = X(f.joints[i][2 * q]), cy = Y(f.joints[i][2 * q + 1]);
      ctx.beginPath(); ctx.arc(cx, cy, 5.5, 0, 2 * Math.PI); ctx.fill();
      jointsPx.push([cx, cy]);
    }
    var tip = loadPoint(f, i, M.load_length, M.phi_tip, e);
    ctx.fillStyle = TIP_COLOR;
    ctx.beginPath(); ctx.arc(X(tip[0]), Y(tip[1]), 4.5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = '#333333'; ctx.font = '12px sans-serif';
    ctx.fillText('t = ' + f.t[i].toFixed(2) + ' s   w(L) = ' + (1e3 * wTip(f, i)).toFixed(2) + ' mm', 8, 16);
    var rect = p.canvas.getBoundingClientRect();
    var left = rect.left + window.scrollX, top = rect.top + window.scrollY;
    return {label: r.label, run: p.run, log: r.log, frame: i, frame_t: f.t[i],
      rect: {left: left, top: top, width: rect.width, height: rect.height},
      map: {x0: left + p.ox, y0: top + p.oy, s: p.scale},
      joints: jointsPx.map(function (v) { return [left + v[0], top + v[1]]; }),
      tip: [left + X(tip[0]), top + Y(tip[1])]};
  }
  function wTip(f, i) {
    var w = 0;
    for (var j = 0; j < M.m; ++j) w += M.phi_tip[j] * f.delta[i][j];
    return w;
  }
  var lastPanels = [];
  function render() {
    var end = Number(slider.max);
    if (anim.t > end) anim.t = end;
    lastPanels = panels.map(function (p) { return drawPanel(p, anim.t); });
    slider.value = String(anim.t);
    timeLabel.textContent = anim.t.toFixed(2) + ' / ' + end.toFixed(2) + ' s';
    playBtn.textContent = anim.playing ? 'pause' : 'play';
    writeState();
  }
  function writeState() {
    var st = document.getElementById('magmas-state');
    if (!st) return;
    st.textContent = JSON.stringify({ready: true, errors: errors, t: anim.t, group: anim.group,
      exaggeration: anim.exaggeration, panels: lastPanels});
  }
  function tick(now) {
    if (anim.playing) {
      if (anim.last !== null) {
        anim.t += Math.min(0.1, (now - anim.last) / 1000) * anim.speed;
        if (anim.t > Number(slider.max)) anim.t = 0;
      }
      anim.last = now;
      render();
    } else {
      anim.last = null;
    }
    window.requestAnimationFrame(tick);
  }
  playBtn.addEventListener('click', function () { anim.playing = !anim.playing; render(); });
  speedSel.addEventListener('change', function () { anim.speed = Number(speedSel.value); });
  slider.addEventListener('input', function () { anim.t = Number(slider.value); render(); });
  exInput.addEventListener('input', function () {
    var v = Number(exInput.value);
    if (isFinite(v) && v >= 0) { anim.exaggeration = v; render(); }
  });
  groupSel.addEventListener('change', function () { anim.group = Number(groupSel.value); buildPanels(); render(); });

  // ---- interactive plots ----
  function niceTicks(lo, hi, count) {
    var span = hi - lo;
    if (!(span > 0)) return [lo];
    var step = Math.pow(10, Math.floor(Math.log10(span / count)));
    var err = span / count / step;
    if (err >= 7.5) step *= 10; else if (err >= 3.5) step *= 5; else if (err >= 1.5) step *= 2;
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(Math.abs(v) < 1e-12 * step ? 0 : v);
    return out;
  }
  function lowerIndex(xs, x) {
    var lo = 0, hi = xs.length - 1;
    if (x <= xs[0]) return 0;
    if (x >= xs[hi]) return hi;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (xs[mid] <= x) lo = mid; else hi = mid; }
    return (x - xs[lo] <= xs[hi] - x) ? lo : hi;
  }
  function makePlot(spec, parent) {
    var box = el('figure', {class: 'plot'}, parent);
    el('figcaption', {text: spec.title}, box);
    var W = 920, H = 300, L = 78, R = 12, T = 10, B = 40;
    var cv = el('canvas', {}, box);
    var dpr = window.devicePixelRatio || 1;
    cv.style.width = W + 'px'; cv.style.height = H + 'px';
    cv.width = W * dpr; cv.height = H * dpr;
    var tip = el('div', {class: 'tooltip'}, box);
    var legend = el('div', {class: 'legend'}, box);
    var hidden = spec.series.map(function () { return false; });
    spec.series.forEach(function (s, i) {
      var item = el('span', {class: 'item', html: '<i style="background:' + COLORS[i % COLORS.length] + '"></i>' + esc(s.name)}, legend);
      item.addEventListener('click', function () { hidden[i] = !hidden[i]; item.classList.toggle('off', hidden[i]); draw(); });
    });
    var x0 = Infinity, x1 = -Infinity;
    spec.series.forEach(function (s) { if (s.x.length) { x0 = Math.min(x0, s.x[0]); x1 = Math.max(x1, s.x[s.x.length - 1]); } });
    if (!isFinite(x0)) { x0 = 0; x1 = 1; }
    if (x1 <= x0) x1 = x0 + 1;
    var full = [x0, x1], view = [x0, x1], hover = null, drag = null;
    function yRange() {
      var lo = Infinity, hi = -Infinity;
      spec.series.forEach(function (s, si) {
        if (hidden[si]) return;
        for (var i = 0; i < s.x.length; ++i) if (s.x[i] >= view[0] && s.x[i] <= view[1] && isFinite(s.y[i])) {
          lo = Math.min(lo, s.y[i]); hi = Math.max(hi, s.y[i]);
        }
      });
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (hi - lo < 1e-12) { lo -= 0.5; hi += 0.5; }
      var pad = 0.05 * (hi - lo);
      return [lo - pad, hi + pad];
    }
    function draw() {
      var ctx = cv.getContext('2d');
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, W, H);
      var yr = yRange();
      function px(x) { return L + (x - view[0]) / (view[1] - view[0]) * (W - L - R); }
      function py(y) { return T + (yr[1] - y) / (yr[1] - yr[0]) * (H - T - B); }
      ctx.strokeStyle = '#eee'; ctx.fillStyle = '#444'; ctx.font = '11px sans-serif'; ctx.lineWidth = 1;
      niceTicks(view[0], view[1], 8).forEach(function (v) {
        ctx.beginPath(); ctx.moveTo(px(v), T); ctx.lineTo(px(v), H - B); ctx.stroke();
        ctx.fillText(fmt(v), px(v) - 10, H - B + 14);
      });
      niceTicks(yr[0], yr[1], 6).forEach(function (v) {
        ctx.beginPath(); ctx.moveTo(L, py(v)); ctx.lineTo(W - R, py(v)); ctx.stroke();
        ctx.textAlign = 'right'; ctx.fillText(fmt(v), L - 6, py(v) + 4); ctx.textAlign = 'left';
      });
      ctx.fillText(spec.xlabel, W / 2, H - 6);
      ctx.save(); ctx.translate(14, H / 2 + 30); ctx.rotate(-Math.PI / 2); ctx.fillText(spec.ylabel, 0, 0); ctx.restore();
      ctx.strokeStyle = '#999'; ctx.strokeRect(L, T, W - L - R, H - T - B);
      ctx.save(); ctx.beginPath(); ctx.rect(L, T, W - L - R, H - T - B); ctx.clip();
      spec.series.forEach(function (s, si) {
        if (hidden[si]) return;
        ctx.strokeStyle = COLORS[si % COLORS.length]; ctx.lineWidth = 1.5;
        ctx.beginPath();
        var started = false;
        for (var i = 0; i < s.x.length; ++i) {
          if (!isFinite(s.y[i])) { started = false; continue; }
          if (started) ctx.lineTo(px(s.x[i]), py(s.y[i])); else { ctx.moveTo(px(s.x[i]), py(s.y[i])); started = true; }
        }
        ctx.stroke();
      });
      if (drag && drag.x1 !== undefined) {
        ctx.fillStyle = 'rgba(31,119,180,0.15)';
        ctx.fillRect(Math.min(drag.x0, drag.x1), T, Math.abs(drag.x1 - drag.x0), H - T - B);
      }
      if (hover !== null) {
        var x = view[0] + (hover - L) / (W - L - R) * (view[1] - view[0]);
        ctx.strokeStyle = '#555'; ctx.beginPath(); ctx.moveTo(hover, T); ctx.lineTo(hover, H - B); ctx.stroke();
        var lines = [spec.xlabel + ' = ' + fmt(x)];
        spec.series.forEach(function (s, si) {
          if (hidden[si] || !s.x.length) return;
          var j = lowerIndex(s.x, x);
          lines.push('<i style="background:' + COLORS[si % COLORS.length] + '"></i>' + esc(s.name) + ': ' + fmt(s.y[j]));
          ctx.fillStyle = COLORS[si % COLORS.length];
          ctx.beginPath(); ctx.arc(px(s.x[j]), py(s.y[j]), 3, 0, 2 * Math.PI); ctx.fill();
        });
        tip.innerHTML = lines.join('<br>');
        tip.style.display = 'block';
        tip.style.left = Math.min(hover + 14, W - 240) + 'px';
      } else {
        tip.style.display = 'none';
      }
      ctx.restore();
    }
    function mouseX(ev) { return ev.clientX - cv.getBoundingClientRect().left; }
    cv.addEventListener('mousemove', function (ev) {
      var mx = mouseX(ev);
      hover = (mx >= L && mx <= W - R) ? mx : null;
      if (drag) drag.x1 = mx;
      draw();
    });
    cv.addEventListener('mouseleave', function () { hover = null; drag = null; draw(); });
    cv.addEventListener('mousedown', function (ev) { drag = {x0: mouseX(ev)}; });
    cv.addEventListener('mouseup', function (ev) {
      if (drag && Math.abs(mouseX(ev) - drag.x0) > 4) {
        var a = Math.min(drag.x0, mouseX(ev)), b = Math.max(drag.x0, mouseX(ev));
        var va = view[0] + (a - L) / (W - L - R) * (view[1] - view[0]);
        var vb = view[0] + (b - L) / (W - L - R) * (view[1] - view[0]);
        view = [Math.max(full[0], va), Math.min(full[1], vb)];
      }
      drag = null; draw();
    });
    cv.addEventListener('wheel', function (ev) {
      ev.preventDefault();
      var mx = Math.max(L, Math.min(W - R, mouseX(ev)));
      var x = view[0] + (mx - L) / (W - L - R) * (view[1] - view[0]);
      var f = ev.deltaY < 0 ? 0.8 : 1.25;
      var a = x - (x - view[0]) * f, b = x + (view[1] - x) * f;
      view = [Math.max(full[0], a), Math.min(full[1], b)];
      if (view[1] - view[0] < 1e-9) view = [full[0], full[1]];
      draw();
    }, {passive: false});
    cv.addEventListener('dblclick', function () { view = [full[0], full[1]]; draw(); });
    draw();
  }
  if (D.plots.length) {
    var psec = el('section', {id: 'figures'}, app);
    el('h2', {text: 'Figures'}, psec);
    el('p', {class: 'note', text: 'Wheel: zoom in time; drag: zoom to a range; double click: reset; hover: values; ' +
      'click a legend entry to hide or show its line.'}, psec);
    D.plots.forEach(function (p) { makePlot(p, psec); });
  }

  // ---- tables ----
  function inline(s) {
    return esc(s).replace(/`([^`]*)`/g, '<code>$1</code>').replace(/\*\*([^*]*)\*\*/g, '<b>$1</b>');
  }
  function cells(line) {
    var c = line.trim().replace(/^\|/, '').replace(/\|$/, '').split('|');
    return c.map(function (x) { return x.trim(); });
  }
  function renderMarkdown(text, parent) {
    var lines = text.split('\n');
    for (var i = 0; i < lines.length; ++i) {
      var line = lines[i];
      if (/^\s*\|/.test(line)) {
        var table = el('table', {}, parent);
        var head = el('tr', {}, el('thead', {}, table));
        cells(line).forEach(function (c) { el('th', {html: inline(c)}, head); });
        var body = el('tbody', {}, table);
        i += 1;  // the |---| line
        while (i + 1 < lines.length && /^\s*\|/.test(lines[i + 1])) {
          ++i;
          var tr = el('tr', {}, body);
          cells(lines[i]).forEach(function (c) { el('td', {html: inline(c)}, tr); });
        }
      } else if (/^#+ /.test(line)) {
        el('h4', {html: inline(line.replace(/^#+ /, ''))}, parent);
      } else if (line.trim()) {
        el('p', {html: inline(line)}, parent);
      }
    }
  }
  if (D.markdown.length || D.json.length) {
    var tsec = el('section', {id: 'tables'}, app);
    el('h2', {text: 'Tables'}, tsec);
    D.markdown.forEach(function (m) {
      el('h3', {text: m.title}, tsec);
      renderMarkdown(m.text, el('div', {class: 'md'}, tsec));
    });
    D.json.forEach(function (j) {
      el('h3', {text: j.title}, tsec);
      var obj = JSON.parse(j.text);
      var table = el('table', {class: 'kv'}, tsec);
      Object.keys(obj).forEach(function (key) {
        var v = obj[key];
        if (v !== null && typeof v === 'object') return;
        var tr = el('tr', {}, table);
        el('th', {text: key}, tr);
        el('td', {text: fmt(v)}, tr);
      });
      var det = el('details', {}, tsec);
      el('summary', {text: 'all of ' + j.title}, det);
      el('pre', {text: JSON.stringify(obj, null, 2)}, det);
    });
  }

  // ---- inputs ----
  var isec = el('section', {id: 'inputs'}, app);
  el('h2', {text: 'Inputs'}, isec);
  var it = el('table', {class: 'kv'}, isec);
  [['version', D.version], ['command line', D.inputs.command_line || '(not recorded: a library call)']].forEach(function (kv) {
    var tr = el('tr', {}, it);
    el('th', {text: kv[0]}, tr);
    el('td', {html: '<code>' + esc(kv[1]) + '</code>'}, tr);
  });
  D.inputs.files.forEach(function (f) {
    var det = el('details', {open: ''}, isec);
    el('summary', {text: f.title}, det);
    el('pre', {text: f.text}, det);
  });

  buildPanels();
  render();
  window.requestAnimationFrame(tick);
})();
