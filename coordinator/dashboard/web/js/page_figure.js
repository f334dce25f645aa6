'use strict';
// The dashboard's #/figure/NAME?view=paper|episode&configs=...&smooth=W&clip=Q&bands=auto|all|none page: one chart
// per env × algorithm (the figures `sprout figure` writes), each the median and quartile band of its
// configurations' curves over a shared episode range, drawn by dygraphs (on common.js). The legends come from the
// API (report::label_series, as the CLI labels its figures); smoothing, the y clip and the bands are the page's
// own and live in the URL, so a link reproduces the view.
(() => {
  const {h, td, headRow, escapeHtml, isNumber, isMissing, pad2, plain, count, score, shortId, links, api,
    requireDygraph, zoomState, drawEpisodeLines, BASE_CHART_OPTIONS, routes, downloadTableCsv,
    quantile7} = Sprout;

  const FILL_ALPHA = 0.15;       // a band of a chart with at most BANDS_AT_ONCE series
  const LIGHT_FILL_ALPHA = 0.07; // with more, when every band is drawn
  const BANDS_AT_ONCE = 3;       // more bands than this: by default only the highlighted series' band
  // Twenty colours that stay distinct as lines and as pale quartile bands; further series get generated hues.
  const PALETTE = [
    '#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f',
    '#393b79', '#637939', '#e6ab02', '#843c39', '#7b4173', '#00a087', '#f0027f', '#a6761d', '#6baed6', '#000000',
  ];
  const VIEWS = {paper: 'best so far (paper)', episode: 'per episode'};
  const BANDS = {auto: 'bands: auto', all: 'all', none: 'none'};
  const CLIPS = [0, 0.01, 0.02, 0.05, 0.1];  // y range from this quantile to 1 - it of the values shown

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
  // fillAlpha (0: no band), several times faster.
  function quartileBandPlotter(e) {
    const alpha = e.dygraph.getNumericOption('fillAlpha', e.setName);
    if (!(alpha > 0)) return;
    const ctx = e.drawingContext, area = e.plotArea, points = e.points;
    const [r, g, b] = rgbOf(e.color);
    const y = (edge, middle) => area.h * (Number.isNaN(edge) ? middle : edge) + area.y;
    ctx.fillStyle = `rgba(${r},${g},${b},${alpha})`;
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

  // TensorBoard's smoothing: an exponential moving average with weight w, debiased by 1 - w^n so that the first
  // points are not pulled towards 0; missing values stay missing and do not count.
  function smoothed(values, weight) {
    if (!values || !(weight > 0)) return values || [];
    let last = 0, n = 0;
    return values.map(v => {
      if (!isNumber(v)) return v;
      last = last * weight + (1 - weight) * v;
      n++;
      return last / (1 - Math.pow(weight, n));
    });
  }

  // One row per episode: [episode, [q1, median, q3] or null per series], as dygraphs' customBars wants.
  function figureRows(series, episodes) {
    const length = Math.max(isNumber(episodes) ? episodes : 0, ...series.map(s => s.median.length));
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
    const median = s.median[e];
    if (!isNumber(median)) return null;
    const q1 = s.q1[e], q3 = s.q3[e];
    return [isNumber(q1) ? q1 : median, median, isNumber(q3) ? q3 : median];
  }

  // What a legend entry's tooltip says: the whole configuration.
  function configurationText(s) {
    const lines = [s.legend, `block: ${plain(s.block)}`, `label: ${plain(s.label)}`];
    if (s.plan) lines.push(`plan: ${s.plan}`);
    lines.push(`method: ${plain(s.method)} · ${plain(s.env)} · ${plain(s.algorithm)}`,
      `${count(s.episodes)} episodes · configuration: ${s.id}`);
    const r = s.runs || {};
    lines.push(`runs: ${count(s.n)} used (${count(r.completed)} completed, ${count(r.diverged)} diverged), ` +
      `${count(r.running)} running, ${count(r.pending)} pending, ${count(r.failed)} failed`);
    for (const t of s.transfers || [])
      if (isNumber(t.median)) lines.push(`T${t.transfer}: median episode ${t.median} (reached by ${count(t.reached)})`);
    return lines.join('\n');
  }

  // One chart of the page: a figure of the API (one env × algorithm) and its legend.
  class Chart {
    constructor(page, figure, series) {
      this.page = page;
      this.figure = figure;
      this.series = series;  // the listed ones: n > 0
      this.colors = series.map((_, i) => colorAt(i));
      this.hover = -1;       // the highlighted series (legend or chart), -1 for none
      this.chart = null;
      this.transferLabels = [];
      this.legend = h('ul', {className: 'legend', dataset: {figure: figure.name}});
      this.container = h('div', {className: 'chart chart-multiple'});
      this.readout = h('span', {className: 'readout muted'});
      const file = format => h('a', {href: page.downloadHref(format, figure.name), download: `${figure.name}.${format}`,
        dataset: {download: format}}, format.toUpperCase());
      this.root = h('div', {className: 'figure-chart', dataset: {figure: figure.name}},
        h('div', {className: 'figure-chart-head'}, h('h2', {}, plain(figure.title)),
          h('span', {className: 'downloads muted'}, 'download ', file('csv'), ' · ', file('svg'), ' · ', file('png')),
          this.readout),
        h('div', {className: 'figure-layout'}, this.container, h('div', {className: 'legend-column'}, this.legend)));
      this.legendItems = [];
    }

    // The bands drawn: each series' fillAlpha under the page's band setting.
    bandOptions() {
      const mode = this.page.bands, crowded = this.series.length > BANDS_AT_ONCE;
      const out = {};
      this.series.forEach((s, i) => {
        let alpha = 0;
        if (mode === 'all') alpha = crowded ? LIGHT_FILL_ALPHA : FILL_ALPHA;
        else if (mode === 'auto') alpha = !crowded || this.hover === i ? FILL_ALPHA : 0;
        out[`s${i}`] = {fillAlpha: alpha};
      });
      return out;
    }

    draw(episodes, yLabel) {
      const weight = this.page.smooth;
      this.curves = this.series.map(s => ({median: smoothed(s.median, weight), q1: smoothed(s.q1, weight),
        q3: smoothed(s.q3, weight)}));
      this.rows = figureRows(this.curves, episodes);
      this.transfers = this.series.map(s => (s.transfers || []).filter(t => isNumber(t.median)));
      this.renderLegend();
      const options = {
        file: this.rows,
        labels: ['episode', ...this.series.map((_, i) => `s${i}`)],
        colors: this.colors,
        visibility: this.series.map(s => !this.page.hidden.has(s.id)),
        ylabel: escapeHtml(yLabel || ''),
        series: this.bandOptions(),
      };
      const clip = this.clipRange();
      if (this.chart) {
        const zoom = zoomState(this.chart);
        if (clip && !this.chart.isZoomed('y')) zoom.valueRange = clip;
        if (!clip && !this.chart.isZoomed('y')) zoom.valueRange = null;
        this.chart.updateOptions({...options, ...zoom});
      } else {
        this.chart = new Dygraph(this.container, this.rows, {
          ...BASE_CHART_OPTIONS, ...options,
          customBars: true,
          fillAlpha: FILL_ALPHA,
          valueRange: clip,
          plotter: [quartileBandPlotter, Dygraph.Plotters.linePlotter],
          // The series nearest the pointer is named to highlightCallback (its band shown when bands are 'auto').
          highlightSeriesOpts: {strokeWidth: 2.5},
          highlightSeriesBackgroundAlpha: 1,
          underlayCallback: (ctx, area, chart) => this.drawTransfers(ctx, area, chart),
          highlightCallback: (event, x, points, row, name) => this.showValues(row, name),
          unhighlightCallback: () => this.showValues(null, null),
          zoomCallback: (min, max) => this.page.shareX(this, [min, max]),
        });
      }
    }

    // The y range between the page's clip quantiles of the medians and quartiles shown, with a little margin.
    clipRange() {
      const q = this.page.clip;
      if (!(q > 0)) return null;
      const values = [];
      this.curves.forEach((c, i) => {
        if (this.page.hidden.has(this.series[i].id)) return;
        for (const key of ['median', 'q1', 'q3']) for (const v of c[key]) if (isNumber(v)) values.push(v);
      });
      if (values.length < 2) return null;
      values.sort((a, b) => a - b);
      const lo = quantile7(values, q), hi = quantile7(values, 1 - q);
      const margin = (hi - lo) * 0.05 || Math.abs(hi) * 0.05 || 1;
      return [lo - margin, hi + margin];
    }

    // Dashed lines at each transfer's median episode, labelled T1, T2, ... in the series' colour; labels of several
    // series at one place are stacked.
    drawTransfers(ctx, area, chart) {
      this.transferLabels.length = 0;  // the array the test hook holds
      const stacked = new Map();
      this.series.forEach((s, i) => {
        if (this.page.hidden.has(s.id)) return;
        drawEpisodeLines(ctx, area, chart, this.transfers[i].map(t => t.median), this.colors[i]);
        ctx.save();
        ctx.fillStyle = this.colors[i];
        ctx.font = 'bold 11px sans-serif';
        for (const t of this.transfers[i]) {
          const x = Math.round(chart.toDomXCoord(t.median));
          if (x < area.x || x > area.x + area.w) continue;
          const slot = Math.round(x / 20);
          const level = stacked.get(slot) || 0;
          stacked.set(slot, level + 1);
          const text = `T${t.transfer}`;
          ctx.fillText(text, x + 3, area.y + 12 + 12 * level);
          this.transferLabels.push({text, color: this.colors[i], id: s.id, episode: t.median});
        }
        ctx.restore();
      });
    }

    renderLegend() {
      this.legendItems = this.series.map((s, i) => {
        const value = h('span', {className: 'value'});
        const swatch = h('span', {className: 'swatch'});
        swatch.style.backgroundColor = this.colors[i];
        const item = h('li', {dataset: {series: `s${i}`, configuration: s.id}, title: configurationText(s),
          className: this.page.hidden.has(s.id) ? 'off' : undefined,
          on: {mouseenter: () => this.highlight(i), mouseleave: () => this.highlight(-1)}},
          h('button', {type: 'button', on: {click: () => this.page.toggleSeries(s.id)}},
            swatch, h('span', {className: 'legend-text'}, plain(s.legend)), value));
        return {item, value};
      });
      this.legend.replaceChildren(...this.legendItems.map(entry => entry.item));
    }

    highlight(i) {
      if (i === this.hover) return;
      this.hover = i;
      this.legendItems.forEach((entry, k) => entry.item.classList.toggle('hot', k === i));
      if (this.chart && this.page.bands === 'auto' && this.series.length > BANDS_AT_ONCE)
        this.chart.updateOptions({series: this.bandOptions()});
    }

    // Our legend doubles as the hover readout: median [q1, q3] of each series at the hovered episode.
    showValues(row, name) {
      const values = row === null ? null : this.rows[row];
      this.readout.textContent = values ? `episode ${values[0]}` : '';
      this.legendItems.forEach((entry, i) => {
        const point = values ? values[i + 1] : null;
        entry.value.textContent = point ? `${score(point[1])} [${score(point[0])}, ${score(point[2])}]` : '';
      });
      this.highlight(name ? Number(String(name).slice(1)) : -1);
    }

    destroy() {
      if (this.chart) this.chart.destroy();
      this.chart = null;
    }
  }

  class FigurePage {
    constructor(sweep, query) {
      this.name = 'figure';
      this.nav = 'sweeps';
      this.title = `${sweep} figure`;
      this.sweep = sweep;
      this.view = query.get('view') === 'episode' ? 'episode' : 'paper';
      this.configs = (query.get('configs') || '').split(',').map(s => s.trim()).filter(Boolean);
      const smooth = Number(query.get('smooth'));
      this.smooth = isNumber(smooth) && smooth > 0 && smooth < 1 ? Math.round(smooth * 100) / 100 : 0;
      const clip = Number(query.get('clip'));
      this.clip = CLIPS.includes(clip) ? clip : 0;
      this.bands = Object.hasOwn(BANDS, query.get('bands') || '') ? query.get('bands') : 'auto';
      this.version = undefined;
      this.data = null;
      this.charts = [];
      this.hidden = new Set();  // ids of series the user switched off in a legend
      this.message = h('p', {className: 'muted chart-message', hidden: true});
      this.unlisted = h('p', {className: 'muted unlisted', hidden: true});
      this.container = h('div', {id: 'figure', className: 'figure-charts'});
      this.table = h('table', {id: 'figure-series', className: 'grid'});
      this.smoothInput = h('input', {type: 'range', id: 'smooth', min: '0', max: '0.99', step: '0.01',
        value: String(this.smooth), on: {input: () => this.setSmooth(Number(this.smoothInput.value))}});
      this.smoothText = h('span', {className: 'control-value'});
      const setClip = () => this.setState({clip: Number(this.clipSelect.value)});
      this.clipSelect = h('select', {id: 'clip', on: {change: setClip}},
        CLIPS.map(q => h('option', {value: String(q), selected: q === this.clip},
          q ? `${q * 100} % – ${100 - q * 100} %` : 'all values')));
      this.bandsSelect = h('select', {id: 'bands', on: {change: () => this.setState({bands: this.bandsSelect.value})}},
        Object.entries(BANDS).map(([key, text]) => h('option', {value: key, selected: key === this.bands},
          key === 'auto' ? `all up to ${BANDS_AT_ONCE}, else the highlighted one` : text)));
      this.showSmooth();
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'},
          h('h1', {}, h('a', {href: '#/', className: 'crumb'}, 'Sweeps'), ' / ',
            h('a', {href: links.sweep(sweep), className: 'crumb'}, sweep), ' / figure'),
          this.viewToggle()),
        h('div', {className: 'figure-controls'},
          h('label', {}, 'smoothing ', this.smoothInput, this.smoothText),
          h('label', {}, 'y range ', this.clipSelect),
          h('label', {}, 'quartile bands ', this.bandsSelect)),
        this.message, this.container, this.unlisted,
        h('p', {className: 'hint muted'}, 'One chart per env × algorithm, over the same episodes. Drag to zoom, ',
          'shift-drag to pan, double-click to reset. Dashed lines T1, T2, …: the median episode of each transfer. ',
          'Hover a legend entry for its whole configuration; click it to hide the series.'),
        h('div', {className: 'table-head'}, h('h2', {}, 'Series shown'),
          h('button', {type: 'button', id: 'series-csv', className: 'button',
            on: {click: () => downloadTableCsv(this.table, `${this.sweep}-series.csv`)}}, 'CSV')),
        this.table);
    }

    viewToggle() {
      return h('div', {className: 'toggle', role: 'group', 'aria-label': 'view'},
        Object.entries(VIEWS).map(([view, text]) => h('a', {
          href: this.href({view}), className: view === this.view ? 'active' : undefined,
          dataset: {view}, 'aria-current': view === this.view ? 'true' : undefined}, text)));
    }

    // The page's URL with `changes` applied: the view state a link reproduces.
    href(changes = {}) {
      const state = {view: this.view, smooth: this.smooth, clip: this.clip, bands: this.bands, ...changes};
      let out = links.figure(this.sweep, state.view, this.configs);
      if (state.smooth > 0) out += `&smooth=${state.smooth}`;
      if (state.clip > 0) out += `&clip=${state.clip}`;
      if (state.bands !== 'auto') out += `&bands=${encodeURIComponent(state.bands)}`;
      return out;
    }

    downloadHref(format, figure) {
      const params = {sweep: this.sweep, view: this.view, figure};
      if (this.configs.length) params.configs = this.configs.join(',');
      return `api/figure.${format}?${new URLSearchParams(params)}`;
    }

    // A control changed: the URL follows (without a new history entry or a reload), then the charts.
    setState(changes) {
      Object.assign(this, changes);
      history.replaceState(null, '', this.href());
      this.root.querySelectorAll('.toggle a[data-view]').forEach(a => { a.href = this.href({view: a.dataset.view}); });
      if (this.data) this.draw(this.data);
    }

    setSmooth(weight) {
      this.smooth = Math.round(weight * 100) / 100;
      this.showSmooth();
      this.setState({});
    }

    showSmooth() {
      this.smoothText.textContent = this.smooth > 0 ? this.smooth.toFixed(2) : 'off';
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
      this.data = data;
      this.draw(data);
    }

    draw(data) {
      const started = performance.now();
      const series = data.series || [];
      const figures = data.figures || [];
      const listed = figures.map(f => f.series.map(i => series[i]).filter(s => s.n > 0));
      const unlisted = series.filter(s => !(s.n > 0));
      // Charts are rebuilt only when the set of figures or their series changes; otherwise updated in place.
      const shape = JSON.stringify(figures.map((f, k) => [f.name, listed[k].map(s => s.id)]));
      if (shape !== this.shape) {
        this.charts.forEach(c => c.destroy());
        this.charts = figures.map((f, k) => new Chart(this, f, listed[k])).filter(c => c.series.length);
        this.container.replaceChildren(...this.charts.map(c => c.root));
        this.shape = shape;
      } else {
        this.charts.forEach(c => { c.series = listed[figures.findIndex(f => f.name === c.figure.name)]; });
      }
      this.unlisted.hidden = !unlisted.length;
      this.unlisted.textContent = unlisted.length ? `Not listed, no finished run yet: ` +
        unlisted.map(s => `${s.legend.replace(/ \(n = 0\)$/, '')} (${shortId(s.id)})`).join('; ') : '';
      const empty = !this.charts.some(c => c.series.some(s => s.median.some(isNumber)));
      this.message.hidden = !empty;
      this.message.textContent = series.length ? 'No run of these configurations has a test return yet.'
        : 'No configuration to show.';
      this.container.hidden = empty;
      if (!empty) this.charts.forEach(c => c.draw(data.episodes, data.y_label));
      this.renderTable(series);
      this.expose(started);
    }

    renderTable(series) {
      const titles = ['chart', 'series', 'block', 'axis values', 'configuration', 'runs', 'transfers (median episode)'];
      const titleOf = s => ((this.data.figures || [])[s.figure] || {}).title;
      const transfers = s => (s.transfers || []).filter(t => isNumber(t.median))
        .map(t => `T${t.transfer} ${t.median}`).join(', ');
      const rows = series.map(s => h('tr', {dataset: {configuration: s.id}},
        td(plain(titleOf(s))), td(plain(s.legend)), td(plain(s.block)), td(plain(s.label)),
        td(s.id, {className: 'mono'}), td(count(s.n), {num: true}), td(plain(transfers(s)))));
      this.table.replaceChildren(headRow(titles, ['runs']), h('tbody', {}, rows));
    }

    // A zoom in x applies to every chart: they share one episode range.
    shareX(source, range) {
      const zoomed = source.chart && source.chart.isZoomed('x');
      for (const c of this.charts)
        if (c !== source && c.chart) c.chart.updateOptions({dateWindow: zoomed ? range : null});
    }

    toggleSeries(id) {
      if (this.hidden.has(id)) this.hidden.delete(id); else this.hidden.add(id);
      if (this.data) this.draw(this.data);
    }

    // For the automated browser tests: what was drawn, with which colours and labels.
    expose(started) {
      const charts = this.charts.map(c => ({
        name: c.figure.name, title: c.figure.title, env: c.figure.env, algorithm: c.figure.algorithm,
        series: c.series.map((s, i) => ({id: s.id, color: c.colors[i], legend: s.legend})),
        transferLabels: c.transferLabels, chart: c.chart,
        get bands() { return c.series.map((_, i) => (c.chart ? c.chart.getNumericOption('fillAlpha', `s${i}`) : 0)); },
        get highlighted() { return c.hover; },
      }));
      window.sproutFigure = {
        series: charts.flatMap(c => c.series), charts, fillAlpha: FILL_ALPHA,
        smooth: this.smooth, clip: this.clip, bands: this.bands,
        chart: charts.length ? charts[0].chart : null,
        drawMs: performance.now() - started,
      };
    }

    destroy() {
      this.charts.forEach(c => c.destroy());
      this.charts = [];
      window.sproutFigure = undefined;
    }
  }

  routes.figure = (name, query) => (name ? new FigurePage(name, query) : null);
})();
