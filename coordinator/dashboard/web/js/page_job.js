'use strict';
// The dashboard's #/job/ID page: one job's facts, failure, curves and spec (on common.js).
(() => {
  const {DASH, h, isNumber, isMissing, plain, count, score, duration, shortId, badge, links, api,
    requireDygraph, zoomState, drawEpisodeLines, BASE_CHART_OPTIONS, routes} = Sprout;

  const JOB_COLORS = {train: '#6baed6', test: '#d62728', transfer: '#555555'};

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
        ['configuration', [sweeps.length ? h('a', {id: 'job-configuration', href: links.configuration(sweeps[0], job.configuration),
          className: 'mono', title: job.configuration}, shortId(job.configuration))
          : h('span', {className: 'mono', title: job.configuration}, shortId(job.configuration)),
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

  routes.job = id => (id ? new JobPage(id) : null);
})();
