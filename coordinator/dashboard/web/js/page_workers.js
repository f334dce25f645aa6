'use strict';
// The dashboard's #/workers page: the workers and the jobs they run (on common.js).
(() => {
  const {DASH, h, td, headRow, emptyRow, isNumber, plain, count, ago, badge, jobLink, api, routes, withCsv} = Sprout;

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
    return withCsv(h('table', {id: 'workers', className: 'grid'}, headRow(titles, ['PID', 'Slots', 'Last seen']),
      h('tbody', {}, rows)), 'workers.csv');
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

  routes.workers = () => new WorkersPage();
})();
