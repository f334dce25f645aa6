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
      this.liveNote = h('p', {id: 'live-note', className: 'hint muted', hidden: true});
      this.gait = h('div', {id: 'gait'});
      this.container = h('div', {id: 'job-chart', className: 'chart chart-small'});
      this.spec = h('pre', {id: 'spec', className: 'spec'});
      this.root = h('section', {className: 'page'},
        h('div', {className: 'page-head'}, h('h1', {}, 'Job ', this.heading)),
        this.facts, this.failure,
        h('h2', {}, 'Curves'),
        h('ul', {className: 'legend legend-inline'}, this.legendEntry('train', 'train return'),
          this.legendEntry('test', 'test return (discounted, mean of its test episodes)'),
          this.legendEntry('transfer', 'transfer', true)),
        this.curveMessage, this.liveNote, this.container,
        h('p', {className: 'hint muted'}, 'Drag to zoom, double-click to reset. ', this.readout),
        this.gait,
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
      this.drawGait(job);
      requireDygraph();
      this.drawCurves(job);
    }

    drawCurves(job) {
      const curve = job.curve || {};
      const train = curve.train || [], test = curve.test || [];
      const length = Math.max(train.length, test.length);
      const value = v => (isNumber(v) ? v : null);
      this.rows = Array.from({length}, (_, e) => [e, value(train[e]), value(test[e])]);
      const stages = curve.stage || [];
      this.stageOf = e => stages[e];
      this.transfers = (job.transfers || []).filter(isNumber);
      // A running job has no stored curve yet: its heartbeats' points (undiscounted) until its result comes.
      const live = !length && job.live && (job.live.episode || []).length ? job.live : null;
      if (live) {
        this.rows = live.episode.map((e, i) => [e, value(live.train[i]), value(live.test[i])]);
        const at = new Map(live.episode.map((e, i) => [e, live.stage[i]]));
        this.stageOf = e => at.get(e);
      }
      this.liveNote.hidden = !live;
      this.liveNote.textContent = live ? `Live, from the worker's heartbeats: ${count(live.episode.length)} points ` +
        '(undiscounted returns of the last learning and test episode before each); the stored curve replaces them ' +
        'when the job\'s result arrives.' : '';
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
      const stage = this.stageOf ? this.stageOf(values[0]) : undefined;
      this.readout.textContent = `episode ${values[0]}${isMissing(stage) ? '' : ` (stage ${plain(stage)})`}: ` +
        `train ${score(values[1])}, test ${score(values[2])}`;
    }

    // The saved actor's rollout, drawn by sprout-worker on the server (GET api/job/gait.svg), for a job with a result.
    drawGait(job) {
      if (!job.result) {
        this.gait.replaceChildren();
        return;
      }
      if (this.gait.dataset.job === job.job_id) return;
      this.gait.dataset.job = job.job_id;
      const image = h('img', {id: 'gait-image', className: 'gait', alt: 'gait strip of the saved actor'});
      const status = h('span', {className: 'muted'});
      const show = policy => {
        for (const b of buttons) b.classList.toggle('active', b.dataset.policy === policy);
        status.textContent = ' drawing…';
        image.src = 'api/job/gait.svg?' + new URLSearchParams({id: job.job_id, policy}).toString();
      };
      image.addEventListener('load', () => { status.textContent = ''; });
      image.addEventListener('error', () => {
        status.textContent = ' the strip could not be drawn (see the server log)';
      });
      const buttons = [['best', 'best policy'], ['final', 'final policy']].map(([policy, text]) =>
        h('button', {type: 'button', dataset: {policy}, on: {click: () => show(policy)}}, text));
      this.gait.replaceChildren(h('h2', {}, 'Gait'),
        h('p', {className: 'hint muted'}, 'One rollout of the saved actor, side view, as ',
          h('span', {className: 'mono'}, 'sprout env render --db DB --job ID'), ' draws it.'),
        h('p', {}, h('span', {className: 'toggle gait-toggle', role: 'group', 'aria-label': 'policy'}, buttons),
          status),
        image);
      show('best');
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
        ['attempts charged', attemptsText(job.attempts), 'attempts'],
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

  // jobs.attempts counts what was charged (expired leases and failures), not the runs: 0 is a clean record.
  function attemptsText(attempts) {
    if (!isNumber(attempts)) return DASH;
    if (attempts === 0) return 'none (no lease expired, no failure)';
    return `${count(attempts)} (expired leases and failures)`;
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
