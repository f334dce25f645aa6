'use strict';
// The dashboard's #/sweep/NAME page: a sweep's configurations, sortable and pickable for a figure, and a
// halving search's standings (on common.js).
(() => {
  const {DASH, h, td, headRow, emptyRow, isNumber, isMissing, plain, count, score, shortId, badge, links,
    api, routes} = Sprout;

  const MAX_FIGURE_CONFIGS = 100;  // /api/figure's limit on configs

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

  routes.sweep = name => (name ? new ConfigurationsPage(name) : null);
})();
