// Interactive charts of report.html: each <div class="chart" data-plot="{...}"> holds one panel
// of a figure (the same data the PNG was drawn from) and is drawn here as SVG. Drag a rectangle
// to zoom, double-click to return to the whole panel, hover for the nearest point's values,
// click a legend entry to hide or show its series. No library, no network: the page stays one
// file that opens offline. Written for omnitune (workflow/src/report.cc embeds it).
(function () {
  'use strict';
  var NS = 'http://www.w3.org/2000/svg';
  var COLORS = ['#000000', '#d62728', '#1f5fbf', '#2ca02c', '#ff7f0e', '#7b3fa0', '#888888'];
  var PAD = {l: 58, r: 12, t: 34, b: 40};

  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }

  // About five round tick values over [lo, hi].
  function ticks(lo, hi) {
    var span = hi - lo;
    if (!(span > 0)) return [lo];
    var step = Math.pow(10, Math.floor(Math.log10(span / 5)));
    var r = span / 5 / step;
    step *= r >= 5 ? 10 : r >= 2 ? 5 : r >= 1 ? 2 : 1;
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(Math.abs(v) < 1e-12 * span ? 0 : v);
    return out;
  }

  function fmt(v) {
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(2);
    return String(Math.round(v * 1e4) / 1e4);
  }

  // The data range of the visible series, with the plot's fixed limits where it gives them.
  function fullRange(plot, hidden) {
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    plot.series.forEach(function (s, i) {
      if (hidden[i]) return;
      for (var k = 0; k < s.x.length; ++k) {
        var x = s.x[k], y = s.y[k];
        if (x === null || y === null) continue;
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (y < y0) y0 = y;
        if (y > y1) y1 = y;
      }
    });
    if (!(x1 >= x0)) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
    if (x1 === x0) { x0 -= 0.5; x1 += 0.5; }
    if (y1 === y0) { y0 -= 0.5; y1 += 0.5; }
    var my = 0.05 * (y1 - y0);
    y0 -= my; y1 += my;
    if (plot.x_min !== null) x0 = plot.x_min;
    if (plot.x_max !== null) x1 = plot.x_max;
    if (plot.y_min !== null) y0 = plot.y_min;
    if (plot.y_max !== null) y1 = plot.y_max;
    return {x0: x0, x1: x1, y0: y0, y1: y1};
  }

  function Chart(div) {
    this.div = div;
    this.plot = JSON.parse(div.getAttribute('data-plot'));
    this.hidden = {};
    this.view = null;  // the zoomed range, null for the whole panel
    this.width = Math.max(240, div.clientWidth || 480);
    this.height = parseInt(div.getAttribute('data-height') || '300', 10);
    this.svg = el('svg', {width: this.width, height: this.height, viewBox: '0 0 ' + this.width + ' ' + this.height,
                          'class': 'chart-svg', role: 'img', 'aria-label': this.plot.title || 'chart'}, div);
    this.tip = document.createElement('div');
    this.tip.className = 'chart-tip';
    div.appendChild(this.tip);
    this.legend();
    this.draw();
    this.bind();
  }

  Chart.prototype.range = function () {
    var r = this.view || fullRange(this.plot, this.hidden);
    if (this.plot.equal_aspect && !this.view) {
      // Same scale on both axes: widen the shorter side around its middle.
      var w = this.width - PAD.l - PAD.r, h = this.height - PAD.t - PAD.b;
      var sx = (r.x1 - r.x0) / w, sy = (r.y1 - r.y0) / h, s = Math.max(sx, sy);
      var cx = 0.5 * (r.x0 + r.x1), cy = 0.5 * (r.y0 + r.y1);
      r = {x0: cx - 0.5 * s * w, x1: cx + 0.5 * s * w, y0: cy - 0.5 * s * h, y1: cy + 0.5 * s * h};
    }
    return r;
  };

  Chart.prototype.draw = function () {
    var svg = this.svg, p = this.plot, r = this.range(), self = this;
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    var w = this.width - PAD.l - PAD.r, h = this.height - PAD.t - PAD.b;
    var X = function (x) { return PAD.l + (x - r.x0) / (r.x1 - r.x0) * w; };
    var Y = function (y) { return PAD.t + (r.y1 - y) / (r.y1 - r.y0) * h; };
    this.X = X; this.Y = Y; this.r = r;
    el('rect', {x: PAD.l, y: PAD.t, width: w, height: h, fill: '#fff', stroke: '#333'}, svg);
    ticks(r.x0, r.x1).forEach(function (v) {
      el('line', {x1: X(v), x2: X(v), y1: PAD.t, y2: PAD.t + h, stroke: '#ddd'}, svg);
      el('text', {x: X(v), y: PAD.t + h + 14, 'text-anchor': 'middle', 'font-size': 11}, svg).textContent = fmt(v);
    });
    ticks(r.y0, r.y1).forEach(function (v) {
      el('line', {x1: PAD.l, x2: PAD.l + w, y1: Y(v), y2: Y(v), stroke: '#ddd'}, svg);
      el('text', {x: PAD.l - 4, y: Y(v) + 4, 'text-anchor': 'end', 'font-size': 11}, svg).textContent = fmt(v);
    });
    el('text', {x: PAD.l + w / 2, y: this.height - 6, 'text-anchor': 'middle', 'font-size': 12}, svg).textContent = p.x_label;
    el('text', {x: 12, y: PAD.t + h / 2, 'text-anchor': 'middle', 'font-size': 12,
                transform: 'rotate(-90 12 ' + (PAD.t + h / 2) + ')'}, svg).textContent = p.y_label;
    el('text', {x: PAD.l + w / 2, y: 14, 'text-anchor': 'middle', 'font-size': 13}, svg).textContent = p.title;
    if (p.subtitle) el('text', {x: PAD.l + w / 2, y: 28, 'text-anchor': 'middle', 'font-size': 10, fill: '#444'}, svg).textContent = p.subtitle;
    var clipId = 'clip' + Math.random().toString(36).slice(2);
    var defs = el('defs', {}, svg);
    el('rect', {x: PAD.l, y: PAD.t, width: w, height: h}, el('clipPath', {id: clipId}, defs));
    var g = el('g', {'clip-path': 'url(#' + clipId + ')'}, svg);
    p.series.forEach(function (s, i) {
      if (self.hidden[i]) return;
      var color = COLORS[s.color % COLORS.length];
      if (s.style === 'markers') {
        var d = '', rad = 2.2 * s.width;
        for (var k = 0; k < s.x.length; ++k) {
          if (s.x[k] === null || s.y[k] === null) continue;
          var cx = X(s.x[k]), cy = Y(s.y[k]);
          d += 'M' + (cx - rad).toFixed(1) + ',' + cy.toFixed(1) + 'a' + rad + ',' + rad + ' 0 1,0 ' + (2 * rad) +
               ',0a' + rad + ',' + rad + ' 0 1,0 ' + (-2 * rad) + ',0';
        }
        el('path', {d: d, fill: color, 'class': 'series'}, g);
      } else {
        var pts = [];
        for (var k2 = 0; k2 < s.x.length; ++k2) {
          if (s.x[k2] === null || s.y[k2] === null) continue;
          pts.push(X(s.x[k2]).toFixed(1) + ',' + Y(s.y[k2]).toFixed(1));
        }
        el('polyline', {points: pts.join(' '), fill: 'none', stroke: color, 'stroke-width': 1.4 * s.width,
                        'stroke-dasharray': s.dashed ? '5,3' : 'none', 'class': 'series'}, g);
      }
    });
    this.cross = el('circle', {r: 4, fill: 'none', stroke: '#000', 'stroke-width': 1.5, visibility: 'hidden'}, svg);
    this.box = el('rect', {fill: 'rgba(31,95,191,0.15)', stroke: '#1f5fbf', visibility: 'hidden'}, svg);
  };

  Chart.prototype.legend = function () {
    var self = this, any = false;
    var box = document.createElement('div');
    box.className = 'chart-legend';
    this.plot.series.forEach(function (s, i) {
      if (!s.label) return;
      any = true;
      var item = document.createElement('span');
      item.className = 'chart-key';
      item.innerHTML = '<i style="background:' + COLORS[s.color % COLORS.length] + '"></i>';
      item.appendChild(document.createTextNode(s.label));
      item.title = 'click to hide or show';
      item.addEventListener('click', function () {
        self.hidden[i] = !self.hidden[i];
        item.style.opacity = self.hidden[i] ? 0.35 : 1;
        self.draw();
      });
      box.appendChild(item);
    });
    if (any) this.div.appendChild(box);
  };

  // The visible sample nearest to (px, py) in screen units: {s, k, d}.
  Chart.prototype.nearest = function (px, py) {
    var best = {s: -1, k: -1, d: Infinity}, X = this.X, Y = this.Y, self = this;
    this.plot.series.forEach(function (s, i) {
      if (self.hidden[i]) return;
      for (var k = 0; k < s.x.length; ++k) {
        if (s.x[k] === null || s.y[k] === null) continue;
        var dx = X(s.x[k]) - px, dy = Y(s.y[k]) - py, d = dx * dx + dy * dy;
        if (d < best.d) best = {s: i, k: k, d: d};
      }
    });
    return best;
  };

  Chart.prototype.hover = function (px, py) {
    var n = this.nearest(px, py);
    if (n.s < 0 || n.d > 900) {
      this.cross.setAttribute('visibility', 'hidden');
      this.tip.style.display = 'none';
      return false;
    }
    var s = this.plot.series[n.s], x = s.x[n.k], y = s.y[n.k];
    this.cross.setAttribute('cx', this.X(x));
    this.cross.setAttribute('cy', this.Y(y));
    this.cross.setAttribute('visibility', 'visible');
    this.tip.textContent = (s.label ? s.label + ': ' : '') + this.plot.x_label + ' = ' + fmt(x) + ', ' +
                           this.plot.y_label + ' = ' + fmt(y);
    this.tip.style.display = 'block';
    this.tip.style.left = Math.min(this.width - 160, px + 12) + 'px';
    this.tip.style.top = (py + 12) + 'px';
    return true;
  };

  Chart.prototype.zoom = function (ax, ay, bx, by) {
    if (Math.abs(bx - ax) < 4 || Math.abs(by - ay) < 4) return false;
    var r = this.r, w = this.width - PAD.l - PAD.r, h = this.height - PAD.t - PAD.b;
    var ux = function (px) { return r.x0 + (px - PAD.l) / w * (r.x1 - r.x0); };
    var uy = function (py) { return r.y1 - (py - PAD.t) / h * (r.y1 - r.y0); };
    this.view = {x0: ux(Math.min(ax, bx)), x1: ux(Math.max(ax, bx)), y0: uy(Math.max(ay, by)), y1: uy(Math.min(ay, by))};
    this.draw();
    this.div.setAttribute('data-zoomed', 'yes');
    return true;
  };

  Chart.prototype.reset = function () {
    this.view = null;
    this.draw();
    this.div.setAttribute('data-zoomed', 'no');
  };

  Chart.prototype.bind = function () {
    var self = this, start = null;
    var at = function (ev) {
      var b = self.svg.getBoundingClientRect();
      return [ev.clientX - b.left, ev.clientY - b.top];
    };
    this.svg.addEventListener('mousedown', function (ev) { start = at(ev); ev.preventDefault(); });
    this.svg.addEventListener('mousemove', function (ev) {
      var q = at(ev);
      if (start) {
        self.box.setAttribute('x', Math.min(start[0], q[0]));
        self.box.setAttribute('y', Math.min(start[1], q[1]));
        self.box.setAttribute('width', Math.abs(q[0] - start[0]));
        self.box.setAttribute('height', Math.abs(q[1] - start[1]));
        self.box.setAttribute('visibility', 'visible');
      } else {
        self.hover(q[0], q[1]);
      }
    });
    window.addEventListener('mouseup', function (ev) {
      if (!start) return;
      var q = at(ev), a = start;
      start = null;
      self.box.setAttribute('visibility', 'hidden');
      self.zoom(a[0], a[1], q[0], q[1]);
    });
    this.svg.addEventListener('mouseleave', function () {
      self.cross.setAttribute('visibility', 'hidden');
      self.tip.style.display = 'none';
    });
    this.svg.addEventListener('dblclick', function () { self.reset(); });
  };

  window.addEventListener('load', function () {
    var divs = Array.prototype.slice.call(document.querySelectorAll('div.chart'));
    var charts = [], failed = 0;
    divs.forEach(function (d) {
      try {
        charts.push(new Chart(d));
        d.setAttribute('data-rendered', 'yes');
      } catch (e) {
        ++failed;
        d.setAttribute('data-rendered', 'error: ' + e);
      }
    });
    document.body.setAttribute('data-charts-count', String(divs.length));
    document.body.setAttribute('data-charts-rendered', failed === 0 ? 'all' : 'failed ' + failed);
    // report.html#selftest: hover and zoom the first chart as a user would, for the browser test.
    if (location.hash === '#selftest' && charts.length > 0) {
      var c = charts[0], w = c.width - PAD.l - PAD.r, h = c.height - PAD.t - PAD.b, hovered = false;
      var s = c.plot.series.filter(function (x) { return x.x.length > 0; })[0];
      if (s) {
        var k = Math.floor(s.x.length / 2);
        hovered = c.hover(c.X(s.x[k]), c.Y(s.y[k]));
      }
      var zoomed = c.zoom(PAD.l + 0.25 * w, PAD.t + 0.25 * h, PAD.l + 0.75 * w, PAD.t + 0.75 * h);
      var narrower = c.r.x1 - c.r.x0 < fullRange(c.plot, c.hidden).x1 - fullRange(c.plot, c.hidden).x0;
      document.body.setAttribute('data-selftest', 'hover ' + (hovered ? 'ok' : 'failed') + ', zoom ' +
                                 (zoomed && narrower ? 'ok' : 'failed') + ', tip ' + c.tip.textContent);
    }
  });
})();
