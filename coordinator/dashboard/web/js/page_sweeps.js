'use strict';
// The dashboard's #/ page: the sweeps, their progress and their newest failures (on common.js).
(() => {
  const {DASH, h, td, headRow, emptyRow, isNumber, plain, count, duration, dateTime, badge, links, jobLink,
    api, routes, withCsv} = Sprout;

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
      h('th', {}, 'Rungs (finished/jobs)'),
      h('th', {className: 'num', title: 'jobs per hour, from its results stored in the last hour'}, 'Jobs/h'),
      h('th', {className: 'num'}, 'ETA'));
    const rows = sweeps.length ? sweeps.map(sweepRow) : emptyRow(13, 'No sweeps in the database yet.');
    return [withCsv(h('table', {id: 'sweeps', className: 'grid'}, h('thead', {}, head), h('tbody', {}, rows)), 'sweeps.csv'),
      progressKey()];
  }

  function progressKey() {
    return h('p', {className: 'key muted'}, PROGRESS_PARTS.map(part =>
      h('span', {}, h('span', {className: `key-swatch segment-${part}`}), part)));
  }

  function sweepRow(s) {
    const about = [s.description, isNumber(s.created) ? `created ${dateTime(s.created)}` : ''].filter(Boolean).join(' · ');
    return h('tr', {dataset: {sweep: s.name}},
      td([h('a', {href: links.sweep(s.name), className: 'strong'}, s.name), about ? h('div', {className: 'muted small'}, about) : null],
        {className: 'name', csv: s.name}),
      td(badge(s.state)),
      td(count(s.priority), {num: true}),
      td(progressBar(s)),
      COUNT_FIELDS.map(f => td(count(s[f]), {num: true, field: f})),
      td(rungList(s.rungs), {field: 'rungs'}),
      td(isNumber(s.throughput_per_h) && s.throughput_per_h > 0 ? s.throughput_per_h.toFixed(1) : DASH,
        {num: true, field: 'throughput', title: 'from its results stored in the last hour'}),
      td(sweepEta(s), {num: true, field: 'eta', className: 'nowrap'}));
  }

  // A sweep with nothing left to run is finished (or cancelled); else its ETA at its own rate, unknown without one.
  function sweepEta(s) {
    if ((s.pending || 0) + (s.running || 0) === 0) return s.state === 'cancelled' ? DASH : 'finished';
    return duration(s.eta_s);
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
      h('div', {className: 'scroll'}, withCsv(h('table', {className: 'grid failures-table'},
        headRow(['Job', 'Seed', 'Block', 'Label', 'State', 'Attempts', 'Error class', 'Message'], ['Seed', 'Attempts']),
        h('tbody', {}, s.failures.map(failureRow))), `${s.name}-failures.csv`)));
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

  routes[''] = () => new SweepsPage();
})();
