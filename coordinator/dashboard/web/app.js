'use strict';
// The Sprout dashboard: a single-page front-end over the read-only JSON API of `sprout serve` (../API.md).
// Every value from the API may contain markup, so the DOM is built with createElement/textContent only; dygraphs
// renders its labels as HTML, so it gets neutral series names (s0, s1, ...) and our own legend shows the real ones.
(() => {
  const POLL_MS = 2000;
  const MAX_FIGURE_CONFIGS = 100;  // /api/figure's limit on configs
  const FILL_ALPHA = 0.15;
  const DASH = '—';
  const TOKEN_MESSAGE = 'this dashboard needs its access token: open the URL that `sprout serve` printed';
  // Twenty colours that stay distinct as lines and as pale quartile bands; further series get generated hues.
  const PALETTE = [
    '#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f',
    '#393b79', '#637939', '#e6ab02', '#843c39', '#7b4173', '#00a087', '#f0027f', '#a6761d', '#6baed6', '#000000',
  ];
  const JOB_COLORS = {train: '#6baed6', test: '#d62728', transfer: '#555555'};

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

  function td(content, {num = false, field, title, className} = {}) {
    const classes = [num ? 'num' : '', className || ''].join(' ').trim();
    return h('td', {className: classes || undefined, dataset: field ? {field} : undefined, title}, content);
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
  const pad2 = n => String(n).padStart(2, '0');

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

  function createPage({parts, query}) {
    const [kind, arg] = parts;
    if (!kind) return new SweepsPage();
    if (kind === 'workers') return new WorkersPage();
    if (kind === 'sweep' && arg) return new ConfigurationsPage(arg);
    if (kind === 'figure' && arg) return new FigurePage(arg, query);
    if (kind === 'job' && arg) return new JobPage(arg);
    return new NotFoundPage();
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

  /* ---------- #/ : the sweeps ---------- */

  const COUNT_FIELDS = ['total', 'pending', 'running', 'done', 'failed', 'diverged', 'cancelled'];
  // Progress bar segments, in drawing order.
  const PROGRESS_PARTS = ['done', 'diverged', 'failed', 'cancelled', 'running'];

  class SweepsPage {
    constructor() {
      this.name = 'sweeps';
      this.nav = 'sweeps';
      this.title = 'Sweeps';
      this.version = undefined;
      this.throughput = h('span', {id: 'throughput'}, DASH);
      this.eta = h('span', {id: 'eta'}, DASH);
      this.source = h('span', {className: 'muted'});
      this.table = h('div', {className: 'scroll'}, h('p', {className: 'muted'}, 'loading…'));
      this.failures = h('div');
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'}, h('h1', {}, 'Sweeps'),
          h('p', {className: 'summary'}, 'throughput ', h('strong', {}, this.throughput), ' jobs/h · ETA ',
            h('strong', {}, this.eta), ' ', this.source)),
        this.table, this.failures);
    }

    async refresh(signal) {
      const data = await api('sweeps', null, signal);
      // Throughput and ETA move with the clock, not with the version.
      this.throughput.textContent = isNumber(data.throughput_per_h) ? data.throughput_per_h.toFixed(1) : DASH;
      this.eta.textContent = duration(data.eta_s);
      this.source.textContent = data.live ? '' : '(no coordinator: from the results stored in the last hour)';
      if (data.version === this.version) return;
      this.version = data.version;
      const sweeps = data.sweeps || [];
      this.table.replaceChildren(...sweepsTable(sweeps));
      this.failures.replaceChildren(...sweeps.filter(s => s.failures && s.failures.length).map(failuresSection));
    }
  }

  function sweepsTable(sweeps) {
    const head = h('tr', {},
      h('th', {}, 'Sweep'), h('th', {}, 'State'), h('th', {className: 'num'}, 'Priority'),
      h('th', {className: 'progress-col'}, 'Progress'),
      COUNT_FIELDS.map(f => h('th', {className: 'num'}, f[0].toUpperCase() + f.slice(1))),
      h('th', {}, 'Rungs (finished/jobs)'));
    const rows = sweeps.length ? sweeps.map(sweepRow) : emptyRow(11, 'No sweeps in the database yet.');
    return [h('table', {id: 'sweeps', className: 'grid'}, h('thead', {}, head), h('tbody', {}, rows)), progressKey()];
  }

  function progressKey() {
    return h('p', {className: 'key muted'}, PROGRESS_PARTS.map(part =>
      h('span', {}, h('span', {className: `key-swatch segment-${part}`}), part)));
  }

  function sweepRow(s) {
    const about = [s.description, isNumber(s.created) ? `created ${dateTime(s.created)}` : ''].filter(Boolean).join(' · ');
    return h('tr', {dataset: {sweep: s.name}},
      td([h('a', {href: links.sweep(s.name), className: 'strong'}, s.name), about ? h('div', {className: 'muted small'}, about) : null],
        {className: 'name'}),
      td(badge(s.state)),
      td(count(s.priority), {num: true}),
      td(progressBar(s)),
      COUNT_FIELDS.map(f => td(count(s[f]), {num: true, field: f})),
      td(rungList(s.rungs), {field: 'rungs'}));
  }

  function progressBar(s) {
    const total = s.total || 0;
    const bar = h('div', {className: 'bar'});
    for (const part of PROGRESS_PARTS) {
      const n = s[part] || 0;
      if (!n || !total) continue;
      const segment = h('span', {className: `segment segment-${part}`, title: `${n} ${part}`});
      segment.style.width = `${(100 * n) / total}%`;  // CSSOM: allowed by the CSP, unlike a style attribute
      bar.append(segment);
    }
    const finished = total - (s.pending || 0) - (s.running || 0);
    const percent = total ? Math.floor((100 * finished) / total) : 0;
    return h('div', {className: 'progress', title: `${finished} of ${total} finished`}, bar,
      h('span', {className: 'percent'}, `${percent}%`));
  }

  function rungList(rungs) {
    if (!Array.isArray(rungs) || !rungs.length) return '';
    return rungs.map(r => h('span', {className: 'rung', dataset: {rung: r.rung},
      title: `rung ${r.rung}: ${r.finished} of ${r.jobs} jobs finished`}, `r${r.rung} ${r.finished}/${r.jobs}`));
  }

  function failuresSection(s) {
    const shown = s.failures.length;
    const total = isNumber(s.failures_total) ? s.failures_total : shown;
    return h('section', {className: 'failures', dataset: {sweep: s.name}},
      h('h2', {}, 'Failures of ', h('a', {href: links.sweep(s.name)}, s.name),
        h('span', {className: 'muted'}, total > shown ? ` (the newest ${shown} of ${total})` : ` (${total})`)),
      h('div', {className: 'scroll'}, h('table', {className: 'grid failures-table'},
        headRow(['Job', 'Seed', 'Block', 'Label', 'State', 'Attempts', 'Error class', 'Message'], ['Seed', 'Attempts']),
        h('tbody', {}, s.failures.map(failureRow)))));
  }

  function failureRow(f) {
    const state = f.state === 'diverged' && isNumber(f.diverged_episode) ? `diverged at episode ${f.diverged_episode}` : f.state;
    return h('tr', {dataset: {job: f.job_id}},
      td(jobLink(f.job_id), {field: 'job'}),
      td(count(f.seed), {num: true, field: 'seed'}),
      td(plain(f.block), {field: 'block'}),
      td(plain(f.label), {field: 'label'}),
      td(plain(state), {field: 'state', className: 'nowrap'}),
      td(count(f.attempts), {num: true, field: 'attempts'}),
      td(plain(f.error_class), {field: 'error_class', className: 'mono'}),
      td(h('pre', {className: 'message'}, f.message ?? ''), {field: 'message'}));
  }

  /* ---------- #/workers ---------- */

  class WorkersPage {
    constructor() {
      this.name = 'workers';
      this.nav = 'workers';
      this.title = 'Workers';
      this.notice = h('p', {className: 'notice', hidden: true}, 'no coordinator: the workers the database last knew');
      this.table = h('div', {className: 'scroll'}, h('p', {className: 'muted'}, 'loading…'));
      this.root = h('section', {className: 'page'}, h('div', {className: 'page-head'}, h('h1', {}, 'Workers')),
        this.notice, this.table);
    }

    // Always redrawn: last_seen_s changes every second whatever the version says.
    async refresh(signal) {
      const data = await api('workers', null, signal);
      this.notice.hidden = Boolean(data.live);
      this.table.replaceChildren(workersTable(data.workers || [], Boolean(data.live)));
    }
  }

  function workersTable(workers, live) {
    const titles = ['Worker', 'Host', 'PID', 'Slots', 'Slurm', 'Node', 'Container', 'Running jobs', 'Last seen', 'Draining'];
    if (!live) titles.push('State');
    const rows = workers.length ? workers.map(w => workerRow(w, live))
      : emptyRow(titles.length, live ? 'No worker is connected.' : 'The database knows no workers.');
    return h('table', {id: 'workers', className: 'grid'}, headRow(titles, ['PID', 'Slots', 'Last seen']), h('tbody', {}, rows));
  }

  function workerRow(w, live) {
    const running = w.running || [];
    return h('tr', {dataset: {worker: w.worker_id}, className: w.draining ? 'draining' : undefined},
      td(plain(w.worker_id), {className: 'mono', field: 'worker_id'}),
      td(plain(w.host), {field: 'host'}),
      td(count(w.pid), {num: true, field: 'pid'}),
      td(count(w.slots), {num: true, field: 'slots'}),
      td(plain(w.slurm), {field: 'slurm'}),
      td(plain(w.node), {field: 'node'}),
      td(plain(w.container), {field: 'container'}),
      td(running.length ? running.map(runningJob) : DASH, {field: 'running'}),
      td(ago(w.last_seen_s), {num: true, field: 'last_seen'}),
      td(w.draining ? 'yes' : 'no', {field: 'draining'}),
      live ? null : td(badge(w.state), {field: 'state'}));
  }

  function runningJob(r) {
    const progress = isNumber(r.episode) && isNumber(r.total) && r.total > 0
      ? h('progress', {max: r.total, value: Math.min(r.episode, r.total)}) : null;
    const stage = r.stage === null || r.stage === undefined || r.stage === '' ? '' : ` · stage ${plain(r.stage)}`;
    return h('div', {className: 'running-job', dataset: {job: r.job_id}},
      jobLink(r.job_id), ' ', progress, ` ${count(r.episode)}/${count(r.total)}${stage}`);
  }

  /* ---------- #/sweep/NAME : its configurations ---------- */

  // `sort` gives the value to sort by (default: the field), `show` the text (default: the field as text), `hint` a
  // tooltip.
  const CONFIG_COLUMNS = [
    {key: 'id', title: 'Id', show: c => shortId(c.id), hint: c => c.id, className: 'mono'},
    {key: 'block', title: 'Block'},
    {key: 'label', title: 'Label'},
    {key: 'plan', title: 'Plan', className: 'nowrap'},
    {key: 'method', title: 'Method', className: 'nowrap'},
    {key: 'episodes', title: 'Episodes', num: true},
    {key: 'runs', title: 'Runs', num: true, sort: c => c.done, show: c => `${count(c.done)}/${count(c.seeds)}`},
    {key: 'running', title: 'Running', num: true},
    {key: 'failed', title: 'Failed', num: true},
    {key: 'diverged', title: 'Diverged', num: true},
    {key: 'final', title: 'Final', num: true, show: c => score(c.final)},
    {key: 'max', title: 'Max', num: true, show: c => score(c.max),
      hint: c => (isNumber(c.max_episode) ? `at episode ${c.max_episode}` : undefined)},
    {key: 'area', title: 'Area', num: true, show: c => score(c.area)},
    {key: 'final_policy', title: 'Final policy', num: true, show: c => score(c.final_policy),
      hint: () => 'median over runs of the mean test return over their last 10 % of episodes'},
    {key: 'rung', title: 'Rung', num: true, search: true,
      hint: c => (isNumber(c.rung_episodes)
        ? `${c.rung_episodes} episodes` + (isNumber(c.race) ? `, stage-wise race ${c.race}` : '') : undefined)},
    {key: 'search_state', title: 'Search', search: true, badge: true},
  ];

  const isMissing = v => v === null || v === undefined || (typeof v === 'number' && Number.isNaN(v));

  // Numbers numerically, text naturally ("run 2" before "run 10"); missing values last in both directions.
  function sortedBy(rows, valueOf, direction) {
    const compare = (a, b) => (typeof a === 'number' && typeof b === 'number' ? a - b
      : String(a).localeCompare(String(b), undefined, {numeric: true}));
    return rows.map((row, index) => ({row, index, value: valueOf(row)}))
      .sort((x, y) => {
        const xMissing = isMissing(x.value), yMissing = isMissing(y.value);
        if (xMissing || yMissing) return xMissing === yMissing ? x.index - y.index : (xMissing ? 1 : -1);
        return direction * compare(x.value, y.value) || x.index - y.index;
      })
      .map(entry => entry.row);
  }

  class ConfigurationsPage {
    constructor(sweep) {
      this.name = 'configurations';
      this.nav = 'sweeps';
      this.title = sweep;
      this.sweep = sweep;
      this.version = undefined;
      this.data = null;
      this.sort = {key: null, direction: 1};
      this.picked = this.loadPicks();
      this.compare = h('a', {id: 'compare', className: 'button', href: links.figure(sweep, 'paper')}, 'Compare in a figure');
      this.pickedNote = h('span', {className: 'muted'});
      this.summary = h('span', {className: 'muted'});
      this.table = h('div', {className: 'scroll'}, h('p', {className: 'muted'}, 'loading…'));
      this.search = h('div');
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'},
          h('h1', {}, h('a', {href: '#/', className: 'crumb'}, 'Sweeps'), ' / ', sweep),
          h('p', {className: 'summary'}, this.summary, ' ', this.compare, ' ', this.pickedNote)),
        this.table, this.search);
    }

    async refresh(signal) {
      const data = await api('configurations', {sweep: this.sweep}, signal);
      const search = data.search ? await api('search', {sweep: this.sweep}, signal) : null;
      const version = `${data.version}/${search ? search.version : ''}`;
      if (version === this.version) return;
      this.version = version;
      this.data = data;
      this.renderConfigurations();
      this.search.replaceChildren(search ? searchSection(search) : '');
    }

    columns() {
      return CONFIG_COLUMNS.filter(c => !c.search || this.data.search);
    }

    renderConfigurations() {
      const configurations = this.data.configurations || [];
      const ids = new Set(configurations.map(c => c.id));
      for (const id of this.picked) if (!ids.has(id)) this.picked.delete(id);
      this.summary.textContent = `${configurations.length} configurations${this.data.search ? ' · a successive-halving search' : ''} ·`;
      const columns = this.columns();
      this.selectAll = h('input', {type: 'checkbox', 'aria-label': 'pick all configurations',
        on: {change: () => this.pickAll(this.selectAll.checked)}});
      const header = h('tr', {}, h('th', {className: 'pick'}, this.selectAll),
        columns.map(col => this.sortableHeader(col)));
      this.tbody = h('tbody');
      this.table.replaceChildren(h('table', {id: 'configurations', className: 'grid sortable'},
        h('thead', {}, header), this.tbody));
      this.renderRows();
    }

    sortableHeader(col) {
      const sorted = this.sort.key === col.key;
      return h('th', {className: col.num ? 'num' : undefined, dataset: {sort: col.key},
        'aria-sort': sorted ? (this.sort.direction > 0 ? 'ascending' : 'descending') : 'none',
        on: {click: () => this.sortBy(col.key)}},
        h('button', {type: 'button', className: 'sort'}, col.title));
    }

    sortBy(key) {
      this.sort = {key, direction: this.sort.key === key ? -this.sort.direction : 1};
      this.renderConfigurations();
    }

    renderRows() {
      const columns = this.columns();
      let rows = this.data.configurations || [];
      const col = columns.find(c => c.key === this.sort.key);
      if (col) rows = sortedBy(rows, col.sort || (c => c[col.key]), this.sort.direction);
      this.tbody.replaceChildren(...(rows.length ? rows.map(c => this.configurationRow(c, columns))
        : [emptyRow(columns.length + 1, 'This sweep has no configurations.')]));
      this.updateCompare();
    }

    configurationRow(c, columns) {
      const checkbox = h('input', {type: 'checkbox', checked: this.picked.has(c.id), 'aria-label': 'pick',
        on: {change: () => this.pick(c.id, checkbox.checked)}});
      return h('tr', {dataset: {configuration: c.id}},
        h('td', {className: 'pick'}, checkbox),
        columns.map(col => this.configurationCell(c, col)));
    }

    configurationCell(c, col) {
      if (col.badge) return td(isMissing(c[col.key]) ? DASH : badge(c[col.key]), {field: col.key});
      const text = col.show ? col.show(c) : plain(c[col.key]);
      if (col.key === 'label') {
        const link = h('a', {href: links.figure(this.sweep, 'paper', [c.id]), title: `${plain(c.env)} · ${plain(c.algorithm)}`}, text);
        return td(link, {field: col.key});
      }
      return td(text, {num: col.num, field: col.key, title: col.hint ? col.hint(c) : undefined, className: col.className});
    }

    pick(id, on) {
      if (on) this.picked.add(id); else this.picked.delete(id);
      this.savePicks();
      this.updateCompare();
    }

    pickAll(on) {
      this.picked = new Set(on ? (this.data.configurations || []).map(c => c.id) : []);
      this.savePicks();
      this.renderRows();
    }

    updateCompare() {
      const all = (this.data.configurations || []).length;
      const picked = [...this.picked];
      this.compare.href = links.figure(this.sweep, 'paper', picked);
      this.pickedNote.textContent = !picked.length ? `all ${all} (pick some to compare fewer)`
        : picked.length > MAX_FIGURE_CONFIGS ? `${picked.length} picked: a figure takes at most ${MAX_FIGURE_CONFIGS}`
        : `${picked.length} picked`;
      this.selectAll.checked = all > 0 && picked.length === all;
      this.selectAll.indeterminate = picked.length > 0 && picked.length < all;
    }

    // Picks survive a trip to the figure and back.
    loadPicks() {
      try {
        return new Set(JSON.parse(sessionStorage.getItem('sprout.picks.' + this.sweep)) || []);
      } catch {
        return new Set();
      }
    }

    savePicks() {
      try {
        sessionStorage.setItem('sprout.picks.' + this.sweep, JSON.stringify([...this.picked]));
      } catch { /* storage unavailable: picks last for this page only */ }
    }
  }

  // " · seeds per rung 3, 3, 6" when a block grows its seeds (the first such block's).
  function seedsPerRung(blocks) {
    const growing = (blocks || []).find(b => Array.isArray(b.seeds));
    return growing ? ` · seeds per rung ${growing.seeds.join(', ')}` : '';
  }

  function searchSection(search) {
    const rungs = search.rungs || [];
    const titles = ['Block', 'Label', 'State', 'Rung', 'Episodes', 'Seeds', ...rungs.map((budget, k) => `Score r${k} (${budget} ep)`), 'Configuration'];
    const numeric = titles.filter(t => t === 'Rung' || t === 'Episodes' || t === 'Seeds' || t.startsWith('Score'));
    const configurations = search.configurations || [];
    const rows = configurations.length ? configurations.map(c => h('tr', {dataset: {configuration: c.configuration}},
      td(plain(c.block), {field: 'block'}),
      td(plain(c.label), {field: 'label'}),
      td(badge(c.state), {field: 'state'}),
      td(count(c.rung), {num: true, field: 'rung'}),
      td(count(c.episodes), {num: true, field: 'episodes'}),
      td(count(c.seeds), {num: true, field: 'seeds'}),
      rungs.map((_, k) => td(score((c.scores || [])[k]), {num: true, field: `score${k}`})),
      td(shortId(c.configuration), {className: 'mono', title: c.configuration, field: 'configuration'})))
      : emptyRow(titles.length, 'No configuration has entered the search yet.');
    return h('section', {className: 'search'},
      h('h2', {}, 'Search standings'),
      h('p', {className: 'muted'}, `successive halving over rungs of ${rungs.join(', ')} episodes · keeps ${plain(search.keep)} per rung · score: ${plain(search.score)}` +
        seedsPerRung(search.blocks)),
      h('div', {className: 'scroll'}, h('table', {id: 'search', className: 'grid'}, headRow(titles, numeric), h('tbody', {}, rows))));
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

  /* ---------- #/figure/NAME?view=paper|episode&configs=... ---------- */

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

  /* ---------- #/job/ID ---------- */

  class JobPage {
    constructor(id) {
      this.name = 'job';
      this.nav = 'sweeps';
      this.title = `job ${shortId(id)}`;
      this.id = id;
      this.version = undefined;
      this.chart = null;
      this.job = null;
      this.heading = h('span', {className: 'mono'}, id);
      this.facts = h('div', {}, h('p', {className: 'muted'}, 'loading…'));
      this.failure = h('div');
      this.readout = h('span', {className: 'readout muted'});
      this.curveMessage = h('p', {className: 'muted', hidden: true}, 'No learning episode recorded yet.');
      this.container = h('div', {id: 'job-chart', className: 'chart chart-small'});
      this.spec = h('pre', {id: 'spec', className: 'spec'});
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'}, h('h1', {}, 'Job ', this.heading)),
        this.facts, this.failure,
        h('h2', {}, 'Curves'),
        h('ul', {className: 'legend legend-inline'}, this.legendEntry('train', 'train return'),
          this.legendEntry('test', 'test return (discounted, mean of its test episodes)'),
          this.legendEntry('transfer', 'transfer', true)),
        this.curveMessage, this.container,
        h('p', {className: 'hint muted'}, 'Drag to zoom, double-click to reset. ', this.readout),
        h('h2', {}, 'Spec'), this.spec);
    }

    legendEntry(key, text, dashed = false) {
      const swatch = h('span', {className: dashed ? 'swatch dashed' : 'swatch'});
      if (dashed) swatch.style.borderColor = JOB_COLORS[key]; else swatch.style.backgroundColor = JOB_COLORS[key];
      return h('li', {}, swatch, h('span', {className: 'legend-text'}, text));
    }

    async refresh(signal) {
      const job = await api('job', {id: this.id}, signal);
      this.job = job;
      // The lease's episode and expiry move between versions: the facts are always redrawn.
      this.heading.textContent = job.job_id || this.id;
      this.facts.replaceChildren(jobFacts(job));
      if (job.version === this.version) return;
      this.version = job.version;
      this.failure.replaceChildren(job.failure ? failureBox(job.failure) : '');
      const spec = JSON.stringify(job.spec ?? null, null, 2);
      if (this.spec.textContent !== spec) this.spec.textContent = spec;
      requireDygraph();
      this.drawCurves(job);
    }

    drawCurves(job) {
      const curve = job.curve || {};
      const train = curve.train || [], test = curve.test || [];
      const length = Math.max(train.length, test.length);
      this.rows = Array.from({length}, (_, e) => [e, isNumber(train[e]) ? train[e] : null, isNumber(test[e]) ? test[e] : null]);
      this.transfers = (job.transfers || []).filter(isNumber);
      const empty = !this.rows.some(r => r[1] !== null || r[2] !== null);
      this.curveMessage.hidden = !empty;
      this.container.classList.toggle('is-empty', empty);
      if (empty) return;
      if (this.chart) {
        this.chart.updateOptions({file: this.rows, ...zoomState(this.chart)});
        return;
      }
      this.chart = new Dygraph(this.container, this.rows, {
        ...BASE_CHART_OPTIONS,
        labels: ['episode', 'train', 'test'],
        colors: [JOB_COLORS.train, JOB_COLORS.test],
        ylabel: 'return',
        connectSeparatedPoints: true,  // test returns exist only on the episodes that ran tests
        underlayCallback: (ctx, area, chart) => drawEpisodeLines(ctx, area, chart, this.transfers, JOB_COLORS.transfer),
        highlightCallback: (event, x, points, row) => this.showValues(row),
        unhighlightCallback: () => this.showValues(null),
      });
    }

    showValues(row) {
      const values = row === null ? null : this.rows[row];
      if (!values) {
        this.readout.textContent = '';
        return;
      }
      const stage = ((this.job && this.job.curve && this.job.curve.stage) || [])[values[0]];
      this.readout.textContent = `episode ${values[0]}${isMissing(stage) ? '' : ` (stage ${plain(stage)})`}: ` +
        `train ${score(values[1])}, test ${score(values[2])}`;
    }

    destroy() {
      if (this.chart) this.chart.destroy();
      this.chart = null;
    }
  }

  // A definition list from [term, value] pairs; values are nodes or text.
  function factList(pairs) {
    return h('dl', {className: 'facts'}, pairs.filter(Boolean).map(([term, value, field]) =>
      [h('dt', {}, term), h('dd', {dataset: field ? {field} : undefined}, value)]));
  }

  function jobFacts(job) {
    const sweeps = job.sweeps || [];
    const result = job.result, lease = job.lease;
    const figures = sweeps.map(name => h('a', {href: links.figure(name, 'paper', [job.configuration])}, name));
    const resumed = result && Array.isArray(result.resumed_from) && result.resumed_from.length
      ? result.resumed_from.map(plain).join(', ') : 'no';
    return h('div', {className: 'fact-columns'},
      factList([
        ['state', badge(job.state), 'state'],
        ['seed', count(job.seed), 'seed'],
        ['attempts', count(job.attempts), 'attempts'],
        ['priority', count(job.priority), 'priority'],
        ['sweeps', sweeps.length ? sweeps.map((name, i) => [i ? ', ' : '', h('a', {href: links.sweep(name)}, name)]) : DASH, 'sweeps'],
        ['block', plain(job.block), 'block'],
        ['label', plain(job.label), 'label'],
        ['configuration', [h('span', {className: 'mono', title: job.configuration}, shortId(job.configuration)),
          figures.length ? [' · figure in ', figures.map((a, i) => [i ? ', ' : '', a])] : ''], 'configuration'],
      ]),
      h('div', {className: 'fact-stack'}, factList(result ? [
        ['result', 'stored', 'result'],
        ['build', h('span', {className: 'mono'}, plain(result.build_id)), 'build_id'],
        ['worker', h('span', {className: 'mono'}, plain(result.worker_id)), 'worker_id'],
        ['wall time', duration(result.wall_s), 'wall_s'],
        ['resumed from', resumed, 'resumed_from'],
      ] : [['result', 'none yet', 'result']]),
      factList(lease ? [
        ['lease', 'running', 'lease'],
        ['worker', h('span', {className: 'mono'}, plain(lease.worker_id)), 'lease_worker'],
        ['episode', `${count(lease.episode)}/${count(lease.total)}`, 'lease_episode'],
        ['expires in', duration(lease.expires_in_s), 'lease_expires'],
      ] : [['lease', 'none', 'lease']])));
  }

  function failureBox(failure) {
    return h('section', {className: 'failure-box'},
      h('h2', {}, 'Failure'),
      factList([
        ['error class', h('span', {className: 'mono'}, plain(failure.error_class)), 'error_class'],
        isNumber(failure.diverged_episode) ? ['diverged at episode', String(failure.diverged_episode), 'diverged_episode'] : null,
      ]),
      h('pre', {id: 'failure-message', className: 'message'}, failure.message ?? ''));
  }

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

  /* ---------- start ---------- */

  dropDygraphLegend();
  window.addEventListener('hashchange', startRoute);
  startRoute();
})();
