'use strict';
// The Sprout dashboard: a single-page front-end over the read-only JSON API of `sprout serve` (API.md). This file
// is what every page shares (building the DOM, formatting, the API, routing and polling, the chart helpers); each
// page_*.js after it in index.html defines one page and adds its route to Sprout.routes.
// Every value from the API may contain markup, so the DOM is built with createElement/textContent only; dygraphs
// renders its labels as HTML, so it gets neutral series names (s0, s1, ...) and our own legend shows the real ones.
const Sprout = (() => {
  const POLL_MS = 2000;
  const DASH = '—';
  const TOKEN_MESSAGE = 'this dashboard needs its access token: open the URL that `sprout serve` printed';

  /* ---------- DOM helpers ---------- */

  // Creates an element. `props` are element properties (className, href, title, ...), `dataset` entries, `on`
  // listeners, or attributes (aria-*); children are nodes or values shown as text (never parsed as HTML).
  function h(tag, props, ...children) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(props || {})) {
      if (value === undefined || value === null || value === false) continue;
      if (key === 'dataset') Object.assign(node.dataset, value);
      else if (key === 'on') for (const [type, fn] of Object.entries(value)) node.addEventListener(type, fn);
      else if (key.includes('-')) node.setAttribute(key, value);
      else node[key] = value;
    }
    appendChildren(node, children);
    return node;
  }

  function appendChildren(node, children) {
    for (const child of children.flat(Infinity)) {
      if (child === null || child === undefined || child === false) continue;
      node.append(child instanceof Node ? child : String(child));  // a string becomes a Text node
    }
  }

  // `csv`: the cell's value in a CSV of its table, when its text says more (tableCsv).
  function td(content, {num = false, field, title, className, csv} = {}) {
    const classes = [num ? 'num' : '', className || ''].join(' ').trim();
    const dataset = {...(field ? {field} : {}), ...(csv !== undefined ? {csv} : {})};
    return h('td', {className: classes || undefined, dataset: Object.keys(dataset).length ? dataset : undefined, title},
      content);
  }

  function headRow(titles, numeric = []) {
    return h('thead', {}, h('tr', {}, titles.map(t => h('th', {className: numeric.includes(t) ? 'num' : undefined}, t))));
  }

  // A row spanning the whole table, for "nothing yet" messages.
  function emptyRow(columns, message) {
    return h('tr', {className: 'empty'}, h('td', {colSpan: columns}, message));
  }

  // dygraphs sets its axis labels with innerHTML: API text given to it goes through here.
  function escapeHtml(value) {
    return String(value).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;')
      .replace(/"/g, '&quot;').replace(/'/g, '&#39;');
  }

  /* ---------- formatting ---------- */

  const isNumber = v => typeof v === 'number' && Number.isFinite(v);
  const isMissing = v => v === null || v === undefined || (typeof v === 'number' && Number.isNaN(v));
  const pad2 = n => String(n).padStart(2, '0');

  // The type-7 quantile of sorted numbers (linear between order statistics), as report::quantile7 computes the
  // figures' bands.
  function quantile7(sorted, p) {
    const at = (sorted.length - 1) * p, lo = Math.floor(at), hi = Math.min(lo + 1, sorted.length - 1);
    return sorted[lo] + (at - lo) * (sorted[hi] - sorted[lo]);
  }

  function clock(date) {
    return `${pad2(date.getHours())}:${pad2(date.getMinutes())}:${pad2(date.getSeconds())}`;
  }

  function plain(value) {
    if (value === null || value === undefined || value === '') return DASH;
    return typeof value === 'object' ? JSON.stringify(value) : String(value);
  }

  function count(value) {
    return isNumber(value) ? String(value) : DASH;
  }

  // Three significant digits without ever rounding away integer digits: 12345 -> "12345", 12.345 -> "12.3".
  function score(value) {
    if (!isNumber(value)) return DASH;
    if (value === 0) return '0';
    const integerDigits = Math.floor(Math.log10(Math.abs(value))) + 1;
    return value.toFixed(Math.min(10, Math.max(0, 3 - integerDigits)));
  }

  function duration(seconds) {
    if (!isNumber(seconds) || seconds < 0) return 'unknown';
    if (seconds < 60) return `${Math.round(seconds)} s`;
    const minutes = Math.round(seconds / 60);
    if (minutes < 60) return `${minutes} min`;
    const hours = Math.floor(minutes / 60);
    if (hours < 48) return `${hours} h ${pad2(minutes % 60)} min`;
    return `${Math.floor(hours / 24)} d ${hours % 24} h`;
  }

  function ago(seconds) {
    if (!isNumber(seconds)) return DASH;
    return seconds < 60 ? `${Math.max(0, seconds).toFixed(1)} s ago` : `${duration(seconds)} ago`;
  }

  function dateTime(unixSeconds) {
    if (!isNumber(unixSeconds)) return DASH;
    const d = new Date(unixSeconds * 1000);
    return `${d.getFullYear()}-${pad2(d.getMonth() + 1)}-${pad2(d.getDate())} ${pad2(d.getHours())}:${pad2(d.getMinutes())}`;
  }

  // Ids are long hex strings: the first 10 digits identify a job or configuration in practice.
  function shortId(id) {
    const s = String(id ?? '');
    return s.length > 10 ? s.slice(0, 10) + '…' : s;
  }

  function badge(state) {
    return h('span', {className: `badge state-${String(state || 'unknown').replace(/[^a-z]/gi, '')}`}, plain(state));
  }

  /* ---------- links (data goes through encodeURIComponent) ---------- */

  const links = {
    sweep: name => '#/sweep/' + encodeURIComponent(name),
    job: id => '#/job/' + encodeURIComponent(id),
    configuration: (sweep, id) => '#/configuration/' + encodeURIComponent(id) + '?sweep=' + encodeURIComponent(sweep),
    figure(name, view, configs) {
      let href = '#/figure/' + encodeURIComponent(name) + '?view=' + encodeURIComponent(view);
      if (configs && configs.length) href += '&configs=' + configs.map(encodeURIComponent).join(',');
      return href;
    },
  };

  function jobLink(id) {
    return h('a', {href: links.job(id), title: id, className: 'mono'}, shortId(id));
  }

  /* ---------- the API ---------- */

  class ApiError extends Error {
    constructor(message, status) {
      super(message);
      this.status = status;
    }
  }

  async function api(endpoint, params, signal) {
    const query = new URLSearchParams(params || {}).toString();
    const url = 'api/' + endpoint + (query ? '?' + query : '');
    let response;
    try {
      response = await fetch(url, {signal, cache: 'no-store', credentials: 'same-origin',
        headers: {Accept: 'application/json'}});
    } catch (err) {
      if (err.name === 'AbortError') throw err;
      throw new ApiError(`cannot reach the dashboard server (${err.message})`, 0);
    }
    if (response.status === 401) throw new ApiError(TOKEN_MESSAGE, 401);
    let body = null;
    try {
      body = await response.json();
    } catch (err) {
      if (err.name === 'AbortError') throw err;
    }
    if (!response.ok) {
      const reason = body && body.error ? body.error : `${response.status} ${response.statusText}`;
      throw new ApiError(`/api/${endpoint}: ${reason}`, response.status);
    }
    if (!body || typeof body !== 'object') throw new ApiError(`/api/${endpoint}: the answer is not JSON`, response.status);
    return body;
  }

  /* ---------- page lifecycle: routing, polling, status markers ---------- */

  const current = {page: null, token: 0, timer: 0, abort: null};

  function parseRoute(hash) {
    const raw = hash.replace(/^#/, '');
    const cut = raw.indexOf('?');
    const path = cut < 0 ? raw : raw.slice(0, cut);
    const parts = path.split('/').filter(Boolean).map(part => {
      try { return decodeURIComponent(part); } catch { return part; }
    });
    return {parts, query: new URLSearchParams(cut < 0 ? '' : raw.slice(cut + 1))};
  }

  // The pages by the first part of the route ('' for #/), each added by its page file: a function of the route's
  // argument and query that answers a page, or null when the route is incomplete (#/job/ without an id).
  const routes = Object.create(null);

  function createPage({parts, query}) {
    const [kind = '', arg] = parts;
    const make = routes[kind];
    return (make && make(arg, query)) || new NotFoundPage();
  }

  function startRoute() {
    stopPolling();
    if (current.page && current.page.destroy) current.page.destroy();
    const page = createPage(parseRoute(location.hash));
    current.page = page;
    const body = document.body;
    delete body.dataset.ready;  // the test waits for the new page's first render
    delete body.dataset.generation;
    body.dataset.page = page.name;
    for (const link of document.querySelectorAll('[data-nav]')) link.classList.toggle('active', link.dataset.nav === page.nav);
    document.title = `${page.title} · Sprout`;
    document.getElementById('page').replaceChildren(page.root);
    hideError();
    poll(++current.token);
  }

  function stopPolling() {
    current.token++;
    clearTimeout(current.timer);
    if (current.abort) current.abort.abort();
  }

  // One refresh, then the next one POLL_MS after it ends: requests never overlap, and a route change stops the chain.
  async function poll(token) {
    current.abort = new AbortController();
    try {
      await current.page.refresh(current.abort.signal);
      if (token !== current.token) return;
      showMissing(null);
      markRefreshed();
      hideError();
    } catch (err) {
      if (token !== current.token || err.name === 'AbortError') return;
      showError(err);
      if (err.status === 400 || err.status === 404) showMissing(err.message);
    }
    if (token === current.token && !current.page.once) current.timer = setTimeout(() => poll(token), POLL_MS);
  }

  function markRefreshed() {
    const body = document.body;
    body.dataset.generation = String((Number(body.dataset.generation) || 0) + 1);
    body.dataset.ready = '1';
    const updated = document.getElementById('updated');
    updated.textContent = 'updated ' + clock(new Date());
    updated.classList.remove('stale');
  }

  // A 404 or 400 is a definite answer (no such sweep or job): the page says so and counts as rendered.
  function showMissing(message) {
    const root = current.page.root;
    let note = root.querySelector(':scope > .missing');
    if (!message) {
      if (note) note.remove();
      return;
    }
    if (!note) root.prepend(note = h('p', {className: 'notice missing'}));
    note.textContent = message;
    document.body.dataset.ready = '1';
  }

  function showError(err) {
    const banner = document.getElementById('error');
    const message = err instanceof ApiError ? err.message : `the page failed: ${err && err.message}`;
    banner.textContent = err && err.status === 401 ? message : `${message} — retrying every ${POLL_MS / 1000} s`;
    banner.hidden = false;
    document.getElementById('updated').classList.add('stale');
    if (!(err instanceof ApiError)) console.error(err);
  }

  function hideError() {
    document.getElementById('error').hidden = true;
  }

  /* ---------- charts (dygraphs) ---------- */

  function requireDygraph() {
    if (typeof Dygraph === 'undefined') throw new Error('the chart library (lib/dygraph.min.js) did not load');
  }

  // dygraphs' own legend renders labels as HTML and sets a style attribute (which the CSP refuses); ours replaces it.
  function dropDygraphLegend() {
    if (typeof Dygraph === 'undefined' || !Dygraph.PLUGINS || !Dygraph.Plugins) return;
    const index = Dygraph.PLUGINS.indexOf(Dygraph.Plugins.Legend);
    if (index >= 0) Dygraph.PLUGINS.splice(index, 1);
  }

  // The user's zoom, to carry over a data update (dygraphs forgets a y zoom when new data arrive).
  function zoomState(chart) {
    return {dateWindow: chart.isZoomed('x') ? chart.xAxisRange() : null,
      valueRange: chart.isZoomed('y') ? chart.yAxisRange() : null};
  }

  // Dashed vertical lines at the given episodes, in the plot area.
  function drawEpisodeLines(ctx, area, chart, episodes, color) {
    ctx.save();
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.25;
    ctx.setLineDash([5, 4]);
    ctx.beginPath();
    for (const episode of episodes) {
      const x = Math.round(chart.toDomXCoord(episode)) + 0.5;
      if (x < area.x || x > area.x + area.w) continue;
      ctx.moveTo(x, area.y);
      ctx.lineTo(x, area.y + area.h);
    }
    ctx.stroke();
    ctx.restore();
  }

  const BASE_CHART_OPTIONS = {
    xlabel: 'learning episode',
    axisLabelFontSize: 11,
    gridLineColor: '#e4e7eb',
    axisLineColor: '#9aa3ad',
    strokeWidth: 1.5,
    highlightCircleSize: 3,
    animatedZooms: false,
  };

  /* ---------- anything else ---------- */

  class NotFoundPage {
    constructor() {
      this.name = 'not-found';
      this.nav = null;
      this.title = 'No such page';
      this.once = true;  // nothing to poll
      this.root = h('section', {className: 'page'}, h('h1', {}, 'No such page'),
        h('p', {}, 'Try the ', h('a', {href: '#/'}, 'sweeps'), ' or the ', h('a', {href: '#/workers'}, 'workers'), '.'));
    }

    async refresh() {}
  }

  /* ---------- table CSV download ---------- */

  // CSV text of `rows` (arrays of values; null and undefined as empty fields) under `header`: RFC 4180, a field
  // quoted when it holds a quote, a comma or a line end, CRLF line ends.
  function csvText(header, rows) {
    const field = v => {
      const s = v === null || v === undefined ? '' : String(v);
      return /[",\r\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
    };
    return [header, ...rows].map(row => row.map(field).join(',')).join('\r\n') + '\r\n';
  }

  // Saves `text` as FILENAME through a Blob: nothing leaves the browser.
  function saveText(filename, text) {
    const url = URL.createObjectURL(new Blob([text], {type: 'text/csv'}));
    const link = h('a', {href: url, download: filename, hidden: true});
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 1000);
    return text;
  }

  // Saves rows under a header as FILENAME.csv; returns the text.
  function downloadCsv(filename, header, rows) { return saveText(filename, csvText(header, rows)); }

  // Any rendered table as CSV: one line per row of its head and body ("nothing yet" rows left out), each cell's
  // text as shown, or its data-csv attribute when set (a full id behind a shortened one).
  function tableCsv(table) {
    const rows = [...table.querySelectorAll('tr')].filter(row => !row.classList.contains('empty'))
      .map(row => [...row.cells].map(cell => (cell.dataset.csv ?? cell.textContent).replace(/\s+/g, ' ').trim()));
    return rows.length ? csvText(rows[0], rows.slice(1)) : '';
  }

  function downloadTableCsv(table, filename) { return saveText(filename, tableCsv(table)); }

  // The table with a CSV button above it that saves the table as shown.
  function withCsv(table, filename) {
    const button = h('button', {type: 'button', className: 'button csv-button', title: 'download this table as CSV',
      on: {click: () => downloadTableCsv(table, filename)}}, 'CSV');
    return h('div', {className: 'csv-table'}, button, table);
  }

  /* ---------- start ---------- */

  // Deferred scripts run in order before DOMContentLoaded: by then every page file has added its route.
  document.addEventListener('DOMContentLoaded', () => {
    dropDygraphLegend();
    window.addEventListener('hashchange', startRoute);
    startRoute();
  });

  return {
    DASH, routes, h, td, headRow, emptyRow, escapeHtml, isNumber, isMissing, pad2, quantile7, plain, count, score,
    duration, ago, dateTime, shortId, badge, links, jobLink, api, requireDygraph, zoomState, drawEpisodeLines,
    BASE_CHART_OPTIONS, downloadCsv, tableCsv, downloadTableCsv, withCsv,
  };
})();
