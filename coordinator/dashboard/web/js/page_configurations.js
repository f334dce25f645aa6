'use strict';
// The dashboard's #/sweep/NAME page, the runs browser: a sweep's configurations with a column per axis it varies,
// sortable, filterable, grouped with the quartiles of a score per group, pickable for a figure and downloadable as
// CSV; a parallel-coordinates view of them; a halving search's ranked standings and its rung plot. And the
// #/configuration/ID?sweep=NAME page: one configuration, its axes and its runs (seeds) with their jobs (on common.js).
(() => {
  const {DASH, h, td, headRow, emptyRow, isNumber, isMissing, plain, count, score, shortId, badge, links, jobLink,
    api, routes, downloadCsv, withCsv, quantile7} = Sprout;

  const MAX_FIGURE_CONFIGS = 100;  // /api/figure's limit on configs
  const SVG = 'http://www.w3.org/2000/svg';

  // Short titles of the axes a sweep commonly varies; any other axis is titled by its key's last part.
  const AXIS_TITLES = {'development.pi_plus': 'π+', 'development.trigger.sm': 'sm', 'development.trigger.wi': 'wi',
    'algorithm.name': 'algorithm', 'transfer.method': 'method', 'env.name': 'env'};
  const axisTitle = key => AXIS_TITLES[key] || key.split('.').slice(-2).join('.');

  // The scores a configuration has (API.md /api/configurations), for the group-by and the parallel coordinates.
  const SCORES = [
    {key: 'final', title: 'Final'}, {key: 'max', title: 'Max'}, {key: 'area', title: 'Area'},
    {key: 'final_policy', title: 'Final policy'}, {key: 'score', title: 'Search score', search: true},
  ];

  // `value` gives the value to sort, filter, group and download (default: the field), `show` the text (default: the
  // value as text), `hint` a tooltip.
  function columnsOf(data) {
    const axes = (data.axes || []).map(key => ({key: 'axis:' + key, title: axisTitle(key), hint: () => key,
      value: c => (c.axes || {})[key], show: c => plain((c.axes || {})[key]), className: 'nowrap', axis: key}));
    const search = !!data.search;
    return [
      {key: 'id', title: 'Id', show: c => shortId(c.id), hint: c => c.id, className: 'mono', link: true},
      {key: 'block', title: 'Block'},
      ...(axes.length ? axes : [{key: 'label', title: 'Label'}]),
      search && {key: 'rank', title: 'Rank', num: true, hint: c => (isNumber(c.tied_with) ? `tied with rank ${c.tied_with}` : undefined)},
      search && {key: 'search_state', title: 'Search', badge: true},
      search && {key: 'rung', title: 'Rung', num: true,
        hint: c => (isNumber(c.rung_episodes) ? `${c.rung_episodes} episodes` + (isNumber(c.race) ? `, stage-wise race ${c.race}` : '') : undefined)},
      search && {key: 'score', title: 'Search score', num: true, show: c => score(c.score),
        hint: () => 'the score at the highest rung completed, as the search ranks'},
      {key: 'episodes', title: 'Episodes', num: true},
      {key: 'runs', title: 'Runs', num: true, value: c => c.done, show: c => `${count(c.done)}/${count(c.seeds)}`},
      {key: 'running', title: 'Running', num: true},
      {key: 'failed', title: 'Failed', num: true},
      {key: 'diverged', title: 'Diverged', num: true},
      {key: 'final', title: 'Final', num: true, show: c => score(c.final)},
      {key: 'max', title: 'Max', num: true, show: c => score(c.max),
        hint: c => (isNumber(c.max_episode) ? `at episode ${c.max_episode}` : undefined)},
      {key: 'area', title: 'Area', num: true, show: c => score(c.area)},
      {key: 'final_policy', title: 'Final policy', num: true, show: c => score(c.final_policy),
        hint: () => 'median over runs of the mean test return over their last 10 % of episodes'},
    ].filter(Boolean);
  }

  const valueOf = col => col.value || (c => c[col.key]);
  const textOf = (col, c) => (col.show ? col.show(c) : plain(valueOf(col)(c)));

  // Numbers numerically, text naturally ("run 2" before "run 10"); missing values last in both directions.
  function sortedBy(rows, value, direction) {
    const compare = (a, b) => (typeof a === 'number' && typeof b === 'number' ? a - b
      : String(a).localeCompare(String(b), undefined, {numeric: true}));
    return rows.map((row, index) => ({row, index, value: value(row)}))
      .sort((x, y) => {
        const xMissing = isMissing(x.value), yMissing = isMissing(y.value);
        if (xMissing || yMissing) return xMissing === yMissing ? x.index - y.index : (xMissing ? 1 : -1);
        return direction * compare(x.value, y.value) || x.index - y.index;
      })
      .map(entry => entry.row);
  }

  function quartiles(values) {
    const sorted = values.filter(isNumber).sort((a, b) => a - b);
    if (!sorted.length) return {n: 0, median: null, q1: null, q3: null};
    return {n: sorted.length, median: quantile7(sorted, 0.5), q1: quantile7(sorted, 0.25), q3: quantile7(sorted, 0.75)};
  }

  function svg(tag, attrs, ...children) {
    const node = document.createElementNS(SVG, tag);
    for (const [key, value] of Object.entries(attrs || {})) if (value !== undefined && value !== null) node.setAttribute(key, value);
    for (const child of children.flat()) if (child) node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    return node;
  }

  // A scale of an axis's values onto [0, 1]: numbers linearly, anything else as evenly spaced categories.
  function axisScale(values) {
    const present = values.filter(v => !isMissing(v));
    if (present.length && present.every(isNumber)) {
      const lo = Math.min(...present), hi = Math.max(...present);
      const ticks = [...new Set(present)].sort((a, b) => a - b);
      return {numeric: true, at: v => (isNumber(v) ? (hi > lo ? (v - lo) / (hi - lo) : 0.5) : null),
        ticks: ticks.length <= 8 ? ticks : [lo, (lo + hi) / 2, hi], label: v => score(v)};
    }
    const categories = [...new Set(present.map(v => plain(v)))].sort((a, b) => a.localeCompare(b, undefined, {numeric: true}));
    const index = new Map(categories.map((c, i) => [c, i]));
    return {numeric: false, ticks: categories, label: v => plain(v),
      at: v => (isMissing(v) ? null : categories.length > 1 ? index.get(plain(v)) / (categories.length - 1) : 0.5)};
  }

  class ConfigurationsPage {
    constructor(sweep) {
      this.name = 'configurations';
      this.nav = 'sweeps';
      this.title = sweep;
      this.sweep = sweep;
      this.version = undefined;
      this.data = null;
      this.searchData = null;
      this.sort = {key: null, direction: 1};
      this.filterText = '';
      this.groupKey = '';
      this.scoreKey = '';
      this.brushes = new Map();  // parallel-coordinates axis index -> [lo, hi] in [0, 1] (0 at the bottom)
      this.picked = this.loadPicks();
      this.compare = h('a', {id: 'compare', className: 'button', href: links.figure(sweep, 'paper')}, 'Compare in a figure');
      this.pickedNote = h('span', {className: 'muted'});
      this.summary = h('span', {className: 'muted'});
      this.filter = h('input', {id: 'runs-filter', type: 'search', placeholder: 'filter: text, or column=value',
        'aria-label': 'filter the configurations', on: {input: () => { this.filterText = this.filter.value; this.renderRows(); }}});
      this.groupSelect = h('select', {id: 'group-by', 'aria-label': 'group by',
        on: {change: () => { this.groupKey = this.groupSelect.value; this.renderRows(); }}});
      this.scoreSelect = h('select', {id: 'score-by', 'aria-label': 'score',
        on: {change: () => { this.scoreKey = this.scoreSelect.value; this.renderRows(); }}});
      this.csvButton = h('button', {id: 'runs-csv', type: 'button', className: 'button', on: {click: () => this.downloadCsv()}},
        'Download CSV');
      this.shownNote = h('span', {id: 'runs-shown', className: 'muted'});
      this.table = h('div', {className: 'scroll'}, h('p', {className: 'muted'}, 'loading…'));
      this.groups = h('div', {id: 'groups-box'});
      this.parallel = h('div', {id: 'parallel', className: 'svg-plot'});
      this.search = h('div');
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'},
          h('h1', {}, h('a', {href: '#/', className: 'crumb'}, 'Sweeps'), ' / ', sweep),
          h('p', {className: 'summary'}, this.summary, ' ', this.compare, ' ', this.pickedNote)),
        h('div', {className: 'toolbar'}, this.filter, h('label', {}, 'group by ', this.groupSelect),
          h('label', {}, 'score ', this.scoreSelect), this.csvButton, this.shownNote),
        this.table, this.groups,
        h('h2', {}, 'Parallel coordinates'),
        h('p', {className: 'hint muted'}, 'One line per configuration across its axes and the score. Drag along an axis to ' +
          'keep the lines (and rows) through that range; click the axis to clear it.'),
        this.parallel, this.search);
    }

    async refresh(signal) {
      const data = await api('configurations', {sweep: this.sweep}, signal);
      const search = data.search ? await api('search', {sweep: this.sweep}, signal) : null;
      const version = `${data.version}/${search ? search.version : ''}`;
      if (version === this.version) return;
      this.version = version;
      this.data = data;
      this.searchData = search;
      this.renderConfigurations();
      this.search.replaceChildren(search ? searchSection(search, this.sweep) : '');
    }

    columns() {
      return columnsOf(this.data);
    }

    renderConfigurations() {
      const configurations = this.data.configurations || [];
      const ids = new Set(configurations.map(c => c.id));
      for (const id of this.picked) if (!ids.has(id)) this.picked.delete(id);
      const axes = this.data.axes || [];
      this.summary.textContent = `${configurations.length} configurations` +
        (axes.length ? ` over ${axes.map(axisTitle).join(', ')}` : '') +
        `${this.data.search ? ' · a successive-halving search' : ''} ·`;
      const columns = this.columns();
      this.fillSelects(columns);
      this.selectAll = h('input', {type: 'checkbox', 'aria-label': 'pick all configurations',
        on: {change: () => this.pickAll(this.selectAll.checked)}});
      const header = h('tr', {}, h('th', {className: 'pick'}, this.selectAll),
        columns.map(col => this.sortableHeader(col)));
      this.tbody = h('tbody');
      this.table.replaceChildren(h('table', {id: 'configurations', className: 'grid sortable'},
        h('thead', {}, header), this.tbody));
      this.renderRows();
    }

    fillSelects(columns) {
      const groupable = columns.filter(c => c.axis || ['block', 'search_state', 'rung'].includes(c.key));
      if (!groupable.some(c => c.key === this.groupKey)) this.groupKey = '';
      this.groupSelect.replaceChildren(h('option', {value: ''}, 'none'),
        ...groupable.map(c => h('option', {value: c.key, selected: c.key === this.groupKey}, c.title)));
      const scores = SCORES.filter(s => !s.search || this.data.search);
      if (!scores.some(s => s.key === this.scoreKey)) this.scoreKey = this.data.search ? 'score' : 'final';
      this.scoreSelect.replaceChildren(...scores.map(s => h('option', {value: s.key, selected: s.key === this.scoreKey}, s.title)));
    }

    sortableHeader(col) {
      const sorted = this.sort.key === col.key;
      return h('th', {className: col.num ? 'num' : undefined, dataset: {sort: col.key}, title: col.axis,
        'aria-sort': sorted ? (this.sort.direction > 0 ? 'ascending' : 'descending') : 'none',
        on: {click: () => this.sortBy(col.key)}},
        h('button', {type: 'button', className: 'sort'}, col.title));
    }

    sortBy(key) {
      this.sort = {key, direction: this.sort.key === key ? -this.sort.direction : 1};
      this.renderConfigurations();
    }

    // The rows that pass the text filter and the parallel-coordinates brushes, in the sort order.
    shownRows() {
      const columns = this.columns();
      let rows = this.data.configurations || [];
      const needle = this.filterText.trim().toLowerCase();
      // "COLUMN=VALUE" (a column's title, key or axis key) keeps the rows with exactly that text there; any other
      // text, the rows with it in any column.
      const pair = needle.match(/^([^=]+?)\s*=\s*(.*)$/);
      const named = pair && columns.find(col => [col.title, col.key, col.axis].some(n => n && n.toLowerCase() === pair[1]));
      if (named) rows = rows.filter(c => textOf(named, c).toLowerCase() === pair[2]);
      else if (needle) rows = rows.filter(c => columns.some(col => textOf(col, c).toLowerCase().includes(needle) ||
        (col.key === 'id' && String(c.id).includes(needle))));
      if (this.brushes.size) {
        const dims = this.dimensions();
        rows = rows.filter(c => [...this.brushes].every(([i, [lo, hi]]) => {
          const at = dims[i] ? dims[i].scale.at(dims[i].value(c)) : null;
          return at !== null && at >= lo - 1e-9 && at <= hi + 1e-9;
        }));
      }
      const col = columns.find(c => c.key === this.sort.key);
      if (col) rows = sortedBy(rows, valueOf(col), this.sort.direction);
      return rows;
    }

    renderRows() {
      const columns = this.columns();
      const all = this.data.configurations || [];
      const rows = this.shownRows();
      this.tbody.replaceChildren(...(rows.length ? rows.map(c => this.configurationRow(c, columns))
        : [emptyRow(columns.length + 1, all.length ? 'No configuration matches the filter.' : 'This sweep has no configurations.')]));
      this.shownNote.textContent = rows.length === all.length ? `${all.length} rows` : `${rows.length} of ${all.length} rows`;
      this.renderGroups(rows, columns);
      this.renderParallel(rows);
      this.updateCompare();
    }

    configurationRow(c, columns) {
      const checkbox = h('input', {type: 'checkbox', checked: this.picked.has(c.id), 'aria-label': 'pick',
        on: {change: () => this.pick(c.id, checkbox.checked)}});
      const tied = isNumber(c.tied_with);
      return h('tr', {dataset: {configuration: c.id}, className: [c.search_state === 'finished' ? 'winner' : '',
        tied ? 'tied' : ''].join(' ').trim() || undefined},
        h('td', {className: 'pick'}, checkbox),
        columns.map(col => this.configurationCell(c, col)));
    }

    configurationCell(c, col) {
      if (col.badge) return td(isMissing(c[col.key]) ? DASH : badge(c[col.key]), {field: col.key});
      const text = textOf(col, c);
      if (col.link) {
        const link = h('a', {href: links.configuration(this.sweep, c.id), className: 'mono',
          title: `${c.id} · ${plain(c.label)}`}, text);
        return td(link, {field: col.key});
      }
      if (col.key === 'rank' && isNumber(c.tied_with)) return td([text, tieMark(c, this.data.configurations)], {num: true, field: col.key});
      return td(text, {num: col.num, field: col.key, title: col.hint ? col.hint(c) : undefined, className: col.className});
    }

    scoreColumn() {
      return this.columns().find(c => c.key === this.scoreKey) || this.columns().find(c => c.key === 'final');
    }

    // The median and quartiles of the chosen score per value of the group-by column, over the rows shown.
    renderGroups(rows, columns) {
      const col = columns.find(c => c.key === this.groupKey);
      if (!col) {
        this.groups.replaceChildren();
        return;
      }
      const scoreCol = this.scoreColumn();
      const groups = new Map();
      for (const c of rows) {
        const key = textOf(col, c);
        if (!groups.has(key)) groups.set(key, {value: valueOf(col)(c), values: []});
        groups.get(key).values.push(valueOf(scoreCol)(c));
      }
      const entries = sortedBy([...groups].map(([key, g]) => ({key, value: g.value, n: g.values.length, q: quartiles(g.values)})),
        g => g.q.median, -1);
      this.groupRows = entries;
      const numeric = ['Configurations', 'Scored', 'Median', 'Q1', 'Q3'];
      this.groups.replaceChildren(h('h2', {}, `By ${col.title}: ${scoreCol.title.toLowerCase()} per group`),
        withCsv(h('table', {id: 'groups', className: 'grid'}, headRow([col.title, ...numeric], numeric),
          h('tbody', {}, entries.map(g => h('tr', {dataset: {group: g.key}},
            td(g.key, {field: 'group'}), td(count(g.n), {num: true, field: 'n'}), td(count(g.q.n), {num: true, field: 'scored'}),
            td(score(g.q.median), {num: true, field: 'median'}), td(score(g.q.q1), {num: true, field: 'q1'}),
            td(score(g.q.q3), {num: true, field: 'q3'}))))), `${this.sweep}-by-${col.key}.csv`));
    }

    // The axes of the parallel coordinates: the sweep's varied axes, then the chosen score.
    dimensions() {
      const all = this.data.configurations || [];
      const scoreCol = this.scoreColumn();
      const dims = (this.data.axes || []).map(key => ({title: axisTitle(key), key, value: c => (c.axes || {})[key]}));
      dims.push({title: scoreCol.title, key: scoreCol.key, value: valueOf(scoreCol), score: true});
      for (const d of dims) d.scale = axisScale(all.map(d.value));
      return dims;
    }

    renderParallel(rows) {
      const all = this.data.configurations || [];
      const dims = this.dimensions();
      const width = Math.max(900, 170 * dims.length), height = 300, top = 24, bottom = 28, left = 150, right = 60;
      const x = i => left + (dims.length > 1 ? (i * (width - left - right)) / (dims.length - 1) : (width - left - right) / 2);
      const y = at => top + (1 - at) * (height - top - bottom);
      const shown = new Set(rows.map(c => c.id));
      const plot = svg('svg', {id: 'parallel-svg', viewBox: `0 0 ${width} ${height}`, width, height, role: 'img',
        'aria-label': 'parallel coordinates of the configurations'});
      const lines = svg('g', {class: 'pc-lines'});
      for (const c of all) {
        const points = [];
        dims.forEach((d, i) => {
          const at = d.scale.at(d.value(c));
          if (at !== null) points.push(`${x(i).toFixed(1)},${y(at).toFixed(1)}`);
        });
        if (points.length < 2) continue;
        const classes = ['pc-line', shown.has(c.id) ? '' : 'pc-out', c.search_state === 'stopped' ? 'pc-stopped' : '',
          c.search_state === 'finished' ? 'pc-winner' : ''].filter(Boolean).join(' ');
        lines.append(svg('polyline', {points: points.join(' '), class: classes, 'data-configuration': c.id},
          svg('title', {}, `${c.id.slice(0, 10)} ${plain(c.label)}`)));
      }
      plot.append(lines);
      dims.forEach((d, i) => {
        const g = svg('g', {class: 'pc-axis', 'data-axis': d.key});
        g.append(svg('line', {x1: x(i), x2: x(i), y1: y(1), y2: y(0)}));
        g.append(svg('text', {x: x(i), y: top - 8, class: 'pc-title'}, d.title));
        for (const t of d.scale.ticks) {
          const at = d.scale.at(t);
          const label = d.scale.label(t);
          g.append(svg('text', {x: x(i) - 6, y: y(at) + 3, class: 'pc-tick'}, label.length > 24 ? '…' + label.slice(-23) : label,
            svg('title', {}, label)));
        }
        const brush = this.brushes.get(i);
        if (brush) g.append(svg('rect', {class: 'pc-brush', x: x(i) - 8, width: 16, y: y(brush[1]), height: Math.max(2, y(brush[0]) - y(brush[1]))}));
        // The hit area for brushing: drag to select a range, click to clear.
        const hit = svg('rect', {class: 'pc-hit', x: x(i) - 12, width: 24, y: y(1) - 4, height: y(0) - y(1) + 8});
        hit.addEventListener('pointerdown', event => this.startBrush(event, i, plot, height, top, bottom));
        g.append(hit);
        plot.append(g);
      });
      this.parallel.replaceChildren(plot);
    }

    startBrush(event, index, plot, height, top, bottom) {
      event.preventDefault();
      const toAt = clientY => {
        const box = plot.getBoundingClientRect();
        const py = ((clientY - box.top) / box.height) * height;
        return Math.min(1, Math.max(0, 1 - (py - top) / (height - top - bottom)));
      };
      const start = toAt(event.clientY);
      let end = start;
      const move = e => { end = toAt(e.clientY); };
      const up = () => {
        window.removeEventListener('pointermove', move);
        window.removeEventListener('pointerup', up);
        if (Math.abs(end - start) < 0.02) this.brushes.delete(index);
        else {
          // Within 2 % of an end is the end: a drag from the top keeps the highest value.
          const lo = Math.min(start, end), hi = Math.max(start, end);
          this.brushes.set(index, [lo < 0.02 ? 0 : lo, hi > 0.98 ? 1 : hi]);
        }
        this.renderRows();
      };
      window.addEventListener('pointermove', move);
      window.addEventListener('pointerup', up);
    }

    downloadCsv() {
      const columns = this.columns();
      const rows = this.shownRows();
      const header = columns.map(col => (col.axis ? col.axis : col.key === 'runs' ? 'done' : col.key));
      const csvColumns = columns.map(col => (col.key === 'runs' ? {value: c => c.done} : col));
      const extra = ['seeds', 'tied_with', 'at_rung'];
      window.sproutRunsCsv = downloadCsv(`${this.sweep}-configurations.csv`, [...header, ...extra],
        rows.map(c => [...csvColumns.map(col => valueOf(col)(c)), c.seeds, c.tied_with, c.at_rung]));
    }

    pick(id, on) {
      if (on) this.picked.add(id); else this.picked.delete(id);
      this.savePicks();
      this.updateCompare();
    }

    pickAll(on) {
      this.picked = new Set(on ? this.shownRows().map(c => c.id) : []);
      this.savePicks();
      this.renderRows();
    }

    // The figure's configurations: a search's at their highest rung (their longest curves), by default the
    // finished ones; any other sweep's picked ones, by default all.
    updateCompare() {
      const configurations = this.data.configurations || [];
      const all = configurations.length;
      const picked = [...this.picked];
      const atRung = new Map(configurations.map(c => [c.id, c.at_rung || c.id]));
      const finished = configurations.filter(c => c.search_state === 'finished');
      const shown = picked.length ? picked : this.data.search ? finished.map(c => c.id) : [];
      this.compare.href = links.figure(this.sweep, 'paper', shown.map(id => atRung.get(id) || id));
      this.pickedNote.textContent = picked.length > MAX_FIGURE_CONFIGS ? `${picked.length} picked: a figure takes at most ${MAX_FIGURE_CONFIGS}`
        : picked.length ? `${picked.length} picked` + (this.data.search ? ', each at its highest rung' : '')
        : this.data.search ? `the ${finished.length} finished, at their last rung (pick some to compare others)`
        : `all ${all} (pick some to compare fewer)`;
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

  // The standings as /api/search ranks them (search::rank_standings, `sprout query search`'s ranking): sortable,
  // the finished (the search's winners) highlighted, exact ties flagged with the rank they tie.
  const STANDING_COLUMNS = [
    {key: 'rank', title: 'Rank', num: true},
    {key: 'block', title: 'Block'},
    {key: 'label', title: 'Label'},
    {key: 'state', title: 'State', badge: true},
    {key: 'rung', title: 'Rung', num: true},
    {key: 'episodes', title: 'Episodes', num: true},
    {key: 'seeds', title: 'Seeds', num: true},
  ];

  function searchSection(search, sweep) {
    const rungs = search.rungs || [];
    const columns = [...STANDING_COLUMNS, ...rungs.map((budget, k) => ({key: `score${k}`, title: `Score r${k} (${budget} ep)`,
      num: true, value: c => (c.scores || [])[k], show: c => score((c.scores || [])[k])})),
    {key: 'configuration', title: 'Configuration'}];
    const configurations = search.configurations || [];
    const sort = {key: 'rank', direction: 1};
    const table = h('table', {id: 'search', className: 'grid sortable'});
    const ties = configurations.filter(c => isNumber(c.tied_with)).length;
    const render = () => {
      const col = columns.find(c => c.key === sort.key);
      const rows = sortedBy(configurations, col.value || (c => c[col.key]), sort.direction);
      const head = h('tr', {}, columns.map(c => h('th', {className: c.num ? 'num' : undefined, dataset: {sort: c.key},
        'aria-sort': sort.key === c.key ? (sort.direction > 0 ? 'ascending' : 'descending') : 'none',
        on: {click: () => { sort.direction = sort.key === c.key ? -sort.direction : 1; sort.key = c.key; render(); }}},
      h('button', {type: 'button', className: 'sort'}, c.title))));
      const body = rows.length ? rows.map(c => standingRow(c, columns, sweep, configurations))
        : emptyRow(columns.length, 'No configuration has entered the search yet.');
      table.replaceChildren(h('thead', {}, head), h('tbody', {}, body));
    };
    render();
    return h('section', {className: 'search'},
      h('h2', {}, 'Search standings'),
      h('p', {className: 'muted'}, `successive halving over rungs of ${rungs.join(', ')} episodes · keeps ${plain(search.keep)} per rung · score: ${plain(search.score)}` +
        seedsPerRung(search.blocks) + ` · ranked as \`sprout query search\` ranks: the higher rung completed first, then its score` +
        (ties ? ` · ${ties} configurations tie exactly with another ("tie a–b": the ranks that share the score)` : '')),
      h('div', {className: 'scroll'}, withCsv(table, 'standings.csv')),
      h('h2', {}, 'Rung plot'),
      h('p', {className: 'hint muted'}, 'Each configuration\'s score at each rung it completed; the stopped ones dimmed, the finished ones bold.'),
      rungPlot(search));
  }

  // "tie" after a rank that ties exactly with others (tied_with: the first rank of the score), naming their ranks.
  function tieMark(c, all) {
    const ranks = (all || []).filter(o => o.tied_with === c.tied_with).map(o => o.rank).filter(isNumber);
    const range = ranks.length ? `${Math.min(...ranks)}–${Math.max(...ranks)}` : String(c.tied_with);
    return h('span', {className: 'tie', title: `tied exactly: ranks ${range} have the same score`}, `tie ${range}`);
  }

  function standingRow(c, columns, sweep, configurations) {
    const tied = isNumber(c.tied_with);
    return h('tr', {dataset: {configuration: c.configuration}, className: [c.state === 'finished' ? 'winner' : '',
      tied ? 'tied' : ''].join(' ').trim() || undefined},
    columns.map(col => {
      if (col.badge) return td(badge(c[col.key]), {field: col.key});
      if (col.key === 'rank') return td([count(c.rank), tied ? tieMark(c, configurations) : ''], {num: true, field: 'rank'});
      if (col.key === 'configuration')
        return td(h('a', {href: links.configuration(sweep, c.configuration), className: 'mono', title: c.configuration},
          shortId(c.configuration)), {field: 'configuration'});
      const text = col.show ? col.show(c) : plain(c[col.key]);
      return td(text, {num: col.num, field: col.key});
    }));
  }

  // Each configuration's score per rung (as Optuna's intermediate values plot): one polyline per configuration.
  function rungPlot(search) {
    const rungs = search.rungs || [];
    const configurations = (search.configurations || []).filter(c => (c.scores || []).some(isNumber));
    const values = configurations.flatMap(c => c.scores.filter(isNumber));
    const width = 640, height = 280, left = 56, right = 44, top = 12, bottom = 36;
    const plot = svg('svg', {id: 'rung-plot', viewBox: `0 0 ${width} ${height}`, width, height, role: 'img',
      'aria-label': 'score per rung of each configuration'});
    if (!values.length || !rungs.length) {
      plot.append(svg('text', {x: width / 2, y: height / 2, class: 'pc-title'}, 'no rung completed yet'));
      return h('div', {className: 'svg-plot'}, plot);
    }
    let lo = Math.min(...values), hi = Math.max(...values);
    if (hi === lo) { lo -= 1; hi += 1; }
    const x = k => left + (rungs.length > 1 ? (k * (width - left - right)) / (rungs.length - 1) : (width - left - right) / 2);
    const y = v => top + ((hi - v) / (hi - lo)) * (height - top - bottom);
    const axes = svg('g', {class: 'rp-axes'});
    axes.append(svg('line', {x1: left, x2: width - right, y1: y(lo), y2: y(lo)}));
    axes.append(svg('line', {x1: left, x2: left, y1: y(hi), y2: y(lo)}));
    rungs.forEach((budget, k) => axes.append(svg('text', {x: x(k), y: height - bottom + 16, class: 'pc-title'}, `r${k} (${budget} ep)`)));
    for (const v of [lo, (lo + hi) / 2, hi]) axes.append(svg('text', {x: left - 6, y: y(v) + 3, class: 'pc-tick'}, score(v)));
    axes.append(svg('text', {x: 12, y: top + (height - top - bottom) / 2, class: 'pc-title',
      transform: `rotate(-90 12 ${top + (height - top - bottom) / 2})`}, plain(search.score)));
    plot.append(axes);
    const lines = svg('g', {class: 'rp-lines'});
    // The stopped first, so that the others are drawn over them.
    const order = [...configurations].sort((a, b) => (a.state === 'stopped' ? 0 : 1) - (b.state === 'stopped' ? 0 : 1));
    for (const c of order) {
      const points = c.scores.map((v, k) => (isNumber(v) ? `${x(k).toFixed(1)},${y(v).toFixed(1)}` : null)).filter(Boolean);
      const cls = `rp-line rp-${c.state}`;
      const line = svg(points.length > 1 ? 'polyline' : 'circle', points.length > 1 ? {points: points.join(' '), class: cls}
        : {cx: points[0].split(',')[0], cy: points[0].split(',')[1], r: 2.5, class: cls});
      line.setAttribute('data-configuration', c.configuration);
      line.append(svg('title', {}, `#${c.rank} ${plain(c.label)}: ${c.scores.map(score).join(' → ')}`));
      lines.append(line);
    }
    plot.append(lines);
    return h('div', {className: 'svg-plot'}, plot);
  }

  /* ---------- #/configuration/ID?sweep=NAME ---------- */

  class ConfigurationPage {
    constructor(id, sweep) {
      this.name = 'configuration';
      this.nav = 'sweeps';
      this.title = `configuration ${shortId(id)}`;
      this.id = id;
      this.sweep = sweep;
      this.version = undefined;
      this.heading = h('span', {className: 'mono'}, id);
      this.body = h('div', {}, h('p', {className: 'muted'}, 'loading…'));
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'}, h('h1', {}, h('a', {href: '#/', className: 'crumb'}, 'Sweeps'), ' / ',
          h('a', {href: links.sweep(sweep), className: 'crumb'}, sweep), ' / configuration ', this.heading)),
        this.body);
    }

    async refresh(signal) {
      const c = await api('configuration', {sweep: this.sweep, id: this.id}, signal);
      if (c.version === this.version) return;
      this.version = c.version;
      this.heading.textContent = c.id;
      const s = c.search;
      const rungs = c.rungs || [];
      const top = rungs.length ? rungs[rungs.length - 1] : null;
      const axes = Object.entries(c.axes || {}).filter(([key]) => key !== 'plan');  // the plan has its own line
      const facts = [
        ['block', plain(c.block)], ['label', plain(c.label)], ['env', plain(c.env)], ['algorithm', plain(c.algorithm)],
        ['method', plain(c.method)], ['plan', plain(c.plan)],
        ...axes.map(([key, value]) => [h('span', {title: key}, axisTitle(key)), plain(value), 'axis:' + key]),
        s && ['search', [badge(s.search_state), ` rank ${count(s.rank)}`,
          isNumber(s.tied_with) ? h('span', {className: 'tie'}, ` (tied exactly with rank ${s.tied_with})`) : '',
          ` · rung ${count(s.rung)} (${count(s.rung_episodes)} episodes) · scores ${(s.scores || []).map(score).join(' → ') || DASH}`], 'search'],
        top && ['figure', h('a', {id: 'config-figure', href: links.figure(this.sweep, 'paper', [top.configuration])},
          `its runs' median curve${s ? ' at its highest rung' : ''}`)],
      ].filter(Boolean);
      this.body.replaceChildren(
        h('dl', {className: 'facts'}, facts.map(([term, value, field]) => [h('dt', {}, term), h('dd', {dataset: field ? {field} : undefined}, value)])),
        ...rungs.map(r => rungSection(r, !!s)),
        h('h2', {}, 'Spec (without its seed)'), h('pre', {className: 'spec'}, JSON.stringify(c.spec ?? null, null, 2)));
    }
  }

  // One rung's (or a plain configuration's) runs, each seed with its job.
  function rungSection(r, isSearch) {
    const titles = ['Job', 'Seed', 'State', 'Final policy'];
    return h('section', {className: 'rung-runs', dataset: {configuration: r.configuration}},
      h('h2', {}, isSearch ? `Rung ${r.rung}: ${count(r.episodes)} episodes` : `Runs: ${count(r.episodes)} episodes`,
        h('span', {className: 'muted'}, ` · configuration `, h('span', {className: 'mono', title: r.configuration}, shortId(r.configuration)),
          ` · ${count(r.done)}/${count(r.seeds)} done · final ${score(r.final)} · final policy ${score(r.final_policy)}`)),
      withCsv(h('table', {className: 'grid runs'}, headRow(titles, ['Seed', 'Final policy']),
        h('tbody', {}, (r.runs || []).map(run => h('tr', {dataset: {job: run.job_id}},
          td(jobLink(run.job_id), {field: 'job'}), td(count(run.seed), {num: true, field: 'seed'}),
          td(badge(run.state), {field: 'state'}), td(score(run.final_policy), {num: true, field: 'final_policy'}))))),
        `${r.configuration}-runs.csv`));
  }

  routes.sweep = name => (name ? new ConfigurationsPage(name) : null);
  routes.configuration = (id, query) => (id && query.get('sweep') ? new ConfigurationPage(id, query.get('sweep')) : null);
})();
