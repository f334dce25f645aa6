'use strict';
// The dashboard's #/figure/NAME?view=paper|episode&configs=... page: the median and quartile band of each
// configuration's curve, drawn by dygraphs (on common.js).
(() => {
  const {h, escapeHtml, isNumber, isMissing, pad2, plain, count, score, links, api, requireDygraph,
    zoomState, drawEpisodeLines, BASE_CHART_OPTIONS, routes} = Sprout;

  const FILL_ALPHA = 0.15;
  // Twenty colours that stay distinct as lines and as pale quartile bands; further series get generated hues.
  const PALETTE = [
    '#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f',
    '#393b79', '#637939', '#e6ab02', '#843c39', '#7b4173', '#00a087', '#f0027f', '#a6761d', '#6baed6', '#000000',
  ];

  // Colour i: the palette, then golden-angle hues as hex (dygraphs derives the band colour from it).
  function colorAt(i) {
    if (i < PALETTE.length) return PALETTE[i];
    const hue = (i * 137.508) % 360, s = 0.65, l = 0.42;
    const f = n => {
      const k = (n + hue / 30) % 12;
      const c = l - s * Math.min(l, 1 - l) * Math.max(-1, Math.min(k - 3, 9 - k, 1));
      return pad2(Math.round(c * 255).toString(16));
    };
    return `#${f(0)}${f(8)}${f(4)}`;
  }

  function rgbOf(color) {
    const m = /^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(color);
    if (m) return m.slice(1).map(x => parseInt(x, 16));
    const c = Dygraph.toRGB_(color);
    return [c.r, c.g, c.b];
  }

  // dygraphs' own band plotter closes one sub-path per point: about 0.5 s for 20 × 2000 points. One polygon per
  // unbroken run of points (the q3 edge forward, the q1 edge back) fills the same band, the series colour at
  // fillAlpha, several times faster.
  function quartileBandPlotter(e) {
    const ctx = e.drawingContext, area = e.plotArea, points = e.points;
    const [r, g, b] = rgbOf(e.color);
    const y = (edge, middle) => area.h * (Number.isNaN(edge) ? middle : edge) + area.y;
    ctx.fillStyle = `rgba(${r},${g},${b},${e.dygraph.getNumericOption('fillAlpha', e.setName)})`;
    ctx.beginPath();
    let start = -1;
    const closeRun = end => {  // points[start, end) are one polygon
      if (end - start > 1) {
        ctx.moveTo(points[start].canvasx, y(points[start].y_top, points[start].y));
        for (let k = start + 1; k < end; k++) ctx.lineTo(points[k].canvasx, y(points[k].y_top, points[k].y));
        for (let k = end - 1; k >= start; k--) ctx.lineTo(points[k].canvasx, y(points[k].y_bottom, points[k].y));
        ctx.closePath();
      }
      start = -1;
    };
    for (let k = 0; k < points.length; k++) {
      const missing = isMissing(points[k].y);
      if (missing && start >= 0) closeRun(k);
      else if (!missing && start < 0) start = k;
    }
    if (start >= 0) closeRun(points.length);
    ctx.fill();
  }

  const VIEWS = {paper: 'best so far (paper)', episode: 'per episode'};

  // One row per episode: [episode, [q1, median, q3] or null per series], as dygraphs' customBars wants.
  function figureRows(series, episodes) {
    const length = Math.max(isNumber(episodes) ? episodes : 0, ...series.map(s => (s.median || []).length));
    const rows = new Array(length);
    for (let e = 0; e < length; e++) {
      const row = new Array(series.length + 1);
      row[0] = e;
      for (let i = 0; i < series.length; i++) row[i + 1] = quartilePoint(series[i], e);
      rows[e] = row;
    }
    return rows;
  }

  function quartilePoint(s, e) {
    const median = s.median ? s.median[e] : null;
    if (!isNumber(median)) return null;
    const q1 = s.q1 ? s.q1[e] : null, q3 = s.q3 ? s.q3[e] : null;
    return [isNumber(q1) ? q1 : median, median, isNumber(q3) ? q3 : median];
  }

  class FigurePage {
    constructor(sweep, query) {
      this.name = 'figure';
      this.nav = 'sweeps';
      this.title = `${sweep} figure`;
      this.sweep = sweep;
      this.view = query.get('view') === 'episode' ? 'episode' : 'paper';
      this.configs = (query.get('configs') || '').split(',').map(s => s.trim()).filter(Boolean);
      this.version = undefined;
      this.chart = null;
      this.series = [];
      this.colors = [];
      this.transfers = [];
      this.rows = [];
      this.hidden = new Set();  // ids of series the user switched off in the legend
      this.legendItems = [];
      this.readout = h('span', {className: 'readout muted'});
      this.legend = h('ul', {id: 'legend', className: 'legend'});
      this.container = h('div', {id: 'figure', className: 'chart'});
      this.message = h('p', {className: 'muted chart-message', hidden: true});
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'},
          h('h1', {}, h('a', {href: '#/', className: 'crumb'}, 'Sweeps'), ' / ',
            h('a', {href: links.sweep(sweep), className: 'crumb'}, sweep), ' / figure'),
          this.viewToggle()),
        h('div', {className: 'figure-layout'},
          h('div', {className: 'chart-column'}, this.message, this.container,
            h('p', {className: 'hint muted'}, 'Drag to zoom, shift-drag to pan, double-click to reset. ',
              'Dashed lines: the median episode of each transfer. Click a legend entry to hide it. ', this.readout)),
          h('div', {className: 'legend-column'}, this.legend)));
    }

    viewToggle() {
      return h('div', {className: 'toggle', role: 'group', 'aria-label': 'view'},
        Object.entries(VIEWS).map(([view, text]) => h('a', {
          href: links.figure(this.sweep, view, this.configs), className: view === this.view ? 'active' : undefined,
          dataset: {view}, 'aria-current': view === this.view ? 'true' : undefined}, text)));
    }

    async refresh(signal) {
      const params = {sweep: this.sweep, view: this.view};
      if (this.configs.length) params.configs = this.configs.join(',');
      // Unchanged data comes back as {version, unchanged: true}: not the whole figure again every 2 s.
      if (this.version !== undefined) params.since = this.version;
      const data = await api('figure', params, signal);
      if (data.version === this.version) return;
      requireDygraph();
      this.version = data.version;
      this.draw(data);
    }

    draw(data) {
      const started = performance.now();
      this.series = data.series || [];
      this.colors = this.series.map((_, i) => colorAt(i));
      this.transfers = this.series.map(s => (s.transfers || []).map(t => t.median).filter(isNumber));
      this.rows = figureRows(this.series, data.episodes);
      this.renderLegend();
      const empty = !this.rows.length || !this.rows.some(row => row.some((v, i) => i > 0 && v !== null));
      this.message.hidden = !empty;
      this.message.textContent = this.series.length ? 'No run of these configurations has a test return yet.'
        : 'No configuration to show.';
      this.container.classList.toggle('is-empty', empty);
      if (empty) return this.expose(started);
      const options = {
        file: this.rows,
        labels: ['episode', ...this.series.map((_, i) => `s${i}`)],
        colors: this.colors,
        visibility: this.series.map(s => !this.hidden.has(s.id)),
        ylabel: escapeHtml(data.y_label || ''),
      };
      if (this.chart) {
        this.chart.updateOptions({...options, ...zoomState(this.chart)});
      } else {
        this.chart = new Dygraph(this.container, this.rows, {
          ...BASE_CHART_OPTIONS, ...options,
          customBars: true,
          fillAlpha: FILL_ALPHA,
          plotter: [quartileBandPlotter, Dygraph.Plotters.linePlotter],
          underlayCallback: (ctx, area, chart) => this.drawTransfers(ctx, area, chart),
          highlightCallback: (event, x, points, row) => this.showValues(row),
          unhighlightCallback: () => this.showValues(null),
        });
      }
      this.expose(started);
    }

    // For the automated browser test: what was drawn, with which colours.
    expose(started) {
      window.sproutFigure = {
        series: this.series.map((s, i) => ({id: s.id, color: this.colors[i]})),
        fillAlpha: FILL_ALPHA,
        chart: this.chart,
        drawMs: performance.now() - started,
      };
    }

    drawTransfers(ctx, area, chart) {
      this.series.forEach((s, i) => {
        if (!this.hidden.has(s.id)) drawEpisodeLines(ctx, area, chart, this.transfers[i], this.colors[i]);
      });
    }

    renderLegend() {
      this.legendItems = this.series.map((s, i) => {
        const value = h('span', {className: 'value'});
        const transfers = (s.transfers || []).filter(t => isNumber(t.median))
          .map(t => `transfer ${t.transfer} at episode ${t.median} (reached by ${count(t.reached)})`).join('\n');
        const swatch = h('span', {className: 'swatch'});
        swatch.style.backgroundColor = this.colors[i];
        const item = h('li', {dataset: {series: `s${i}`, configuration: s.id}, title: transfers || undefined,
          className: this.hidden.has(s.id) ? 'off' : undefined},
          h('button', {type: 'button', on: {click: () => this.toggleSeries(i, item)}},
            swatch, h('span', {className: 'legend-text'}, plain(s.legend)),
            h('span', {className: 'legend-label muted'}, plain(s.label)), value));
        return {item, value};
      });
      this.legend.replaceChildren(...this.legendItems.map(entry => entry.item));
    }

    toggleSeries(i, item) {
      const id = this.series[i].id;
      const visible = this.hidden.has(id);
      if (visible) this.hidden.delete(id); else this.hidden.add(id);
      item.classList.toggle('off', !visible);
      if (this.chart) this.chart.setVisibility(i, visible);
    }

    // Our legend doubles as the hover readout: median [q1, q3] of each series at the hovered episode.
    showValues(row) {
      const values = row === null ? null : this.rows[row];
      this.readout.textContent = values ? `episode ${values[0]}` : '';
      this.legendItems.forEach((entry, i) => {
        const point = values ? values[i + 1] : null;
        entry.value.textContent = point ? `${score(point[1])} [${score(point[0])}, ${score(point[2])}]` : '';
      });
    }

    destroy() {
      if (this.chart) this.chart.destroy();
      this.chart = null;
      window.sproutFigure = undefined;
    }
  }

  routes.figure = (name, query) => (name ? new FigurePage(name, query) : null);
})();
