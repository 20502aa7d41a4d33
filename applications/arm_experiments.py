"""arm_experiments: the arm paper's experiments on the simulated Myorobotics arm, one report.

    arm_experiments [--bags bags] [--out reports/arm] [--fields FIELDS.yaml] [--seed 2]
                    [--parts pose,recall,lifts,expectation,reaction] [--learn-seconds 120]

1. ``pose`` (Figs 4-6): the guided handshake ellipse run live over DDS in the lockstep sim
   (``sim_bridge`` + ``arm_guide`` + ``arm_htm`` + ``bag_record``, each its own process), with
   a world and guide seed (``--seed``) that neither the field search nor any tuning saw; the
   node learns online and predicts the elbow 1..10 steps ahead from the fields of
   ``--fields`` (the winner ``arm_field_search`` wrote).  Per repetition of the ellipse: the
   10-step error of the raw, eq. (1) and eq. (2) predictions; the repetitions until the
   filtered prediction stays within 10 % of the motion's range; the spikes of the filtered
   predictions relative to the raw one; the error per horizon beside two baselines run on
   the same recorded stream (persistence; a linear AR model fitted online).
2. ``recall`` (Fig. 7): the experimenter's sine setpoint of ``biceps_longus``, learned online
   from its efference copy (the setpoint the muscle reports) over the taught part of
   ``bags/arm_sine_setpoint``; then live, learning off, the sine for ``--recall-lead-seconds``
   and from there the node's 1-step prediction as the setpoint (closed loop through the sim).
   Steps of fluent continuation before the first step that leaves the sine's dynamics, and
   the runs that follow the pattern again later (re-entries); and, the loop closed
   in-process, the same for takeovers at eight phases of the sine, for both TMs.
3. ``lifts`` (Fig. 8): single lifts with random pauses, without (``bags/arm_lifts``) and with
   the preceding knob turn (``bags/arm_stimulus_lifts``), learned online for the same time
   (``--learn-seconds``); the 10-step error of the biceps motor position at motion onset and
   over the lift in the last 30 s of learning, and the anomaly at the onsets.
4. ``expectation`` (Fig. 10): the stimulus model of 3, learning off, over the recording's test
   phase (knob turns alone, strengths 1.0, 0.5, 1.0; the arm not moved): the lift each
   stimulus makes the model predict, and what it predicts without a stimulus.
5. ``reaction`` (Fig. 11): a model of the motor position, stimulus and elbow learned on the
   stimulus recording's teach phase drives the biceps from its 10-step prediction (recall;
   ``--reaction-step``) while the guide turns the knob alone, live over DDS in a world of
   another seed: the executed elbow lift per stimulus (full and weak) and without one.

Everything goes to ``OUT/report.md`` (each figure beside the paper's), PNG figures and
``OUT/results.json`` (stable keys); the last line printed is that JSON's path.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
import time

import numpy as np

from sensorimotor_common.atomic import write_json
from sensorimotor_common.cli import entry_point

from arm_conditioning import analysis as an
from arm_conditioning.filters import MEDIAN_DELAY_STEPS
from arm_conditioning.model import CONTROL_PERIOD, ArmHTM, ArmModelConfig, FieldEncoding

__all__ = ['PAPER', 'PARTS', 'main']

PARTS = ('pose', 'recall', 'lifts', 'expectation', 'reaction')
PAPER = {
    'pose_repetitions_until_within_10pct': 4, 'pose_spike_ratio_below': 0.20,
    'pose_fields': ['elbow.position', 'biceps_brevis.force'],
    'recall_fluent_steps': 40, 'lifts_learning_seconds_without': 150.0,
    'lifts_learning_seconds_with': 120.0, 'recall_input_bits': 396, 'conditioning_bits': 272,
}
HORIZON = 10
ELBOW = 'elbow.position'
MOTOR = 'biceps_longus.motor_position'
SETPOINT = 'biceps_longus.setpoint'
KNOB = 'stimulus_knob.position'


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _label(ax, title: str, ylabel: str = None, loc: str = 'upper left'):
    """A time axis's labels, title and legend, as every figure here sets them."""
    ax.set_xlabel('time (s)')
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8, loc=loc)


def _knob_twin(ax, t, knob, alpha: float = 0.6, label: str = None):
    """The knob angle on a second y axis of ``ax``."""
    ax2 = ax.twinx()
    ax2.plot(t, knob, color='tab:brown', alpha=alpha, label=label)
    ax2.set_ylabel('knob (rad)')


def _save(plt, fig, path: Path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)





def _field(name: str, values: np.ndarray, n: int, pad: float = 0.1) -> FieldEncoding:
    from applications.arm_field_search import field_range
    lo, hi = field_range(values, pad)
    return FieldEncoding(name, lo, hi, n=n)


# ---- live graphs ---------------------------------------------------------------------------
class LiveRun:
    """One live lockstep graph: recorder, arm_htm (managed: configured and activated before
    the guide and the bridge start), arm_guide, sim_bridge, each a process
    (:func:`applications.arm_htm_graph.htm_graph`, the graph ``launch/arm_htm.launch.py``
    launches)."""

    def __init__(self, name: str, out: Path, scenario: str, seed: int, duration: float,
                 htm: dict, guide: dict = None, log=print):
        self.name, self.out, self.log = name, out, log
        self.bag = out / f'{name}_bag'
        self.scenario, self.seed, self.duration = scenario, seed, duration
        self.htm, self.guide = dict(htm), dict(guide or {})

    def warm_up(self):
        """Compile (or load from numba's cache) the kernels of the node's model in this
        process first, so that the node starts in seconds (it runs the same code)."""
        if self.htm.get('model_file'):
            model = ArmHTM.load(self.htm['model_file'])
        else:
            model = ArmHTM(ArmModelConfig.read(self.htm['fields_file']))
        record = {f.name: 0.5 * (f.minval + f.maxval) for f in model.config.fields}
        model.step(record)
        model.step(record, learn=False)

    def run(self, timeout: float = 900.0) -> Path:
        """Run the graph until the sim's duration is reached; the bag's path."""
        import shutil
        self.warm_up()
        from sensorimotor_common.process_graph import ProcessGraph
        from applications.arm_htm_graph import htm_graph
        if self.bag.exists():
            shutil.rmtree(self.bag)
        logs = self.out / f'{self.name}_logs'
        graph = ProcessGraph(logs)
        t0 = time.monotonic()
        try:
            for spec in htm_graph(self.bag, self.scenario, self.seed, self.duration, self.htm,
                                  self.guide):
                # arm_htm's configure compiles the kernels (warm from warm_up: seconds)
                graph.start(spec, ready_timeout=300.0 if spec.managed else 60.0)
            self.log(f'  {self.name}: {self.scenario}, seed {self.seed}, '
                     f'{self.duration:.0f} s of sim time through DDS ...')
            graph.wait_success('sim_bridge', timeout=timeout, watch=('bag_recorder', 'arm_htm'))
            time.sleep(0.5)                   # the last messages reach the recorder
        finally:
            graph.stop_uninterrupted()
        self.wall = time.monotonic() - t0
        self.node_summary = graph.nodes['arm_htm'].summary_line('arm_htm stopped:')
        self.log(f'  {self.name}: {self.wall:.0f} s wall; arm_htm: {self.node_summary}')
        return self.bag

    def recording(self, timeout: float = 900.0):
        """Run the graph (:meth:`run`) and read its bag: an :class:`ArmRecording` of every step, or
        ValueError when the recording misses a step the bridge published, or arm_htm did not
        predict every step (its figures would then come from another run than the seed's)."""
        from arm_conditioning.dataset import ArmRecording
        rec = ArmRecording.from_bag(self.run(timeout))
        expected = int(math.ceil(self.duration / CONTROL_PERIOD - 1e-6)) + 1
        step_ns = int(round(CONTROL_PERIOD * 1e9))
        if len(rec.stamps_ns) != expected or rec.stamps_ns[0] != 0 or \
                np.any(np.diff(rec.stamps_ns) != step_ns):
            raise ValueError(
                f'{self.bag} holds {len(rec.stamps_ns)} of the {expected} steps the bridge '
                f'published (from {rec.stamps_ns[0] * 1e-9:.2f} s, {rec.dropped} incomplete): '
                'the recorder missed part of the run')
        missed = 0 if rec.predictions is None else int((~rec.predictions['answered']).sum())
        if missed:
            raise ValueError(f'{self.bag}: arm_htm predicted {len(rec) - missed} of the '
                             f'{len(rec)} steps (it missed an observation): the run is not the '
                             "seed's")
        return rec


# ---- 1. pose prediction ----------------------------------------------------------------------
def part_pose(opts, out: Path, log) -> tuple:
    fields_file = Path(opts.fields)
    config = ArmModelConfig.read(fields_file)
    if config.predicted_field != ELBOW:
        raise ValueError(f'{fields_file} predicts {config.predicted_field}, not {ELBOW}')
    run = LiveRun('pose', out, 'handshake', opts.seed, opts.pose_seconds,
                  {'fields_file': str(fields_file.resolve()), 'learn': True}, log=log)
    rec = run.recording()
    if rec.predictions is None:
        raise ValueError('the live run recorded no predictions')
    x = rec.column(ELBOW)
    P = rec.predictions
    k = P['steps'].index(HORIZON)
    series = {'raw': an.at_target(P['raw'][:, k], HORIZON),
              'mean3': an.at_target(P['mean3'][:, k], HORIZON),
              'median5': an.median_at_target(P['median5'][:, k], HORIZON)}
    period = _dominant_period(x)
    starts = an.repetitions(x, max(10, int(0.6 * period)))
    rows = {name: an.repetition_errors(s, x, starts) for name, s in series.items()}
    until = {name: an.repetitions_until_within(r, mean_pct=10.0) for name, r in rows.items()}
    until_share = {name: an.repetitions_until_within(r, share=0.9)
                   for name, r in rows.items()}
    settled = slice(len(x) // 2, None)
    span = float(np.ptp(x[settled]))

    def err(s):
        e = np.abs(s[settled] - x[settled])
        return float(100 * np.nanmean(e) / span), float(np.nanmean(e <= 0.1 * span))
    base = an.baseline_predictions(x, P['steps'])
    horizons = []
    for j, h in enumerate(P['steps']):
        row = {'steps': h, 'ms': round(h * CONTROL_PERIOD * 1e3),
               'htm_raw_pct': err(an.at_target(P['raw'][:, j], h))[0]}
        if h > MEDIAN_DELAY_STEPS:
            row['htm_median5_pct'] = err(an.median_at_target(P['median5'][:, j], h))[0]
        for name, b in base.items():
            row[name.replace(' ', '_') + '_pct'] = err(an.at_target(b[:, j], h))[0]
        horizons.append(row)
    spikes = {name: an.spikes(s[settled], x[settled]) for name, s in series.items()}
    res = {
        'seed': opts.seed, 'fields_file': _shown_path(fields_file),
        'fields': [f.as_dict() for f in config.fields], 'steps': len(x),
        'period_steps': period, 'repetitions': int(len(starts) - 1),
        'repetitions_until_within_10pct': until,
        'repetitions_until_90pct_of_steps_within_10pct': until_share,
        'second_half_error_pct': {n: err(s)[0] for n, s in series.items()},
        'second_half_within_10pct_share': {n: err(s)[1] for n, s in series.items()},
        'spikes_second_half': spikes,
        'spike_ratio': {n: (spikes[n] / spikes['raw'] if spikes['raw'] else math.nan)
                        for n in ('mean3', 'median5')},
        'baselines_second_half_error_pct': {n: err(an.at_target(b[:, k], HORIZON))[0]
                                            for n, b in base.items()},
        'per_horizon': horizons, 'per_repetition': rows,
        'node': run.node_summary, 'wall_seconds': round(run.wall, 1)}
    _plot_pose(out, rec.times, x, series)
    return res, _pose_report(res)


def _shown_path(path: Path) -> str:
    """``config/NAME`` for one of the package's config files (installed or in the source
    tree), else the path as given."""
    parent = Path(path).resolve().parent
    if parent.name == 'config' and (parent.parent.name == 'sensorimotor_prediction'
                                    or (parent.parent / 'package.xml').is_file()):
        return f'config/{Path(path).name}'
    return str(path)


def _dominant_period(x: np.ndarray) -> float:
    """Steps of the strongest repetition of a motion (autocorrelation peak past 20 steps)."""
    y = np.asarray(x, float) - np.mean(x)
    n = min(len(y), 3000)
    ac = np.correlate(y[:n], y[:n], 'full')[n - 1:]
    lo = 20
    return float(lo + np.argmax(ac[lo:n // 2])) if n // 2 > lo else float(lo)


def _plot_pose(out: Path, t, x, series):
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(10, 6))
    end = min(len(t), int(30 / CONTROL_PERIOD))
    ax[0].plot(t[:end], np.degrees(x[:end]), color='tab:blue', label='elbow (actual)')
    ax[0].plot(t[:end], np.degrees(series['mean3'][:end]), color='tab:red',
               label='HTM 10-step prediction, eq. (1) mean (shifted to its target time)')
    ax[0].set_ylabel('elbow (deg)')
    ax[0].set_title('Fig. 5: elbow position and its filtered 10-step prediction')
    ax[0].legend(fontsize=8, loc='upper right')
    a = len(t) - int(15 / CONTROL_PERIOD)
    ax[1].plot(t[a:], np.degrees(series['raw'][a:]), color='0.6', label='raw prediction')
    ax[1].plot(t[a:], np.degrees(series['median5'][a:]), color='tab:red',
               label='eq. (2) median of five')
    ax[1].plot(t[a:], np.degrees(x[a:]), color='tab:blue', label='actual')
    _label(ax[1], 'Fig. 6: spikes of the raw prediction and the median filter', 'elbow (deg)',
           'upper right')
    _save(plt, fig, out / 'fig5_fig6_pose.png')


def _fmt(v, spec='.1f'):
    return 'n/a' if v is None or (isinstance(v, float) and not math.isfinite(v)) \
        else format(v, spec)


def _pose_report(r: dict) -> list:
    u = r['repetitions_until_within_10pct']
    us = r['repetitions_until_90pct_of_steps_within_10pct']
    e, s = r['second_half_error_pct'], r['spike_ratio']
    lines = ['## Pose prediction (Figs 4-6)', '',
             f'Handshake ellipse guided live (world and guide seed {r["seed"]}, not the '
             f'recording the field search ran on), {r["steps"]} steps of 20 ms, '
             f'{r["repetitions"]} repetitions of about {r["period_steps"] * 0.02:.1f} s; input '
             'fields ' + ', '.join(f'`{f["name"]}` ({f["n"]} bits)' for f in r['fields']) +
             f' from `{r["fields_file"]}`; the node learned online. '
             'A repetition is "within 10 %" when its mean absolute 10-step error is at most '
             '10 % of its range (the paper\'s "accuracy better than +-10 %"); stricter, in '
             'brackets: when 90 % of its steps are.', '',
             '| figure | paper | here |', '|---|---|---|',
             f'| repetitions until the filtered 10-step prediction stays within 10 % | about 4 '
             f'| eq. (1) mean: {_fmt(u["mean3"], "")} ({_fmt(us["mean3"], "")}), eq. (2) '
             f'median: {_fmt(u["median5"], "")} ({_fmt(us["median5"], "")}); raw: '
             f'{_fmt(u["raw"], "")} ({_fmt(us["raw"], "")}) |',
             f'| spikes of the median-filtered prediction relative to the raw one | under 20 % '
             f'| {_fmt(100 * s["median5"])} % (eq. (1): {_fmt(100 * s["mean3"])} %) |',
             f'| 10-step error, second half (% of range) | not given | raw {_fmt(e["raw"])}, '
             f'eq. (1) {_fmt(e["mean3"])}, eq. (2) {_fmt(e["median5"])} (a '
             f'{HORIZON - MEDIAN_DELAY_STEPS}-step forecast: known {MEDIAN_DELAY_STEPS} steps '
             'later) |', '',
             'Beside the HTM, on the same recorded stream: error per horizon, second half '
             '(% of the motion\'s range).', '',
             '| horizon | HTM raw | HTM eq. (2) | persistence | online AR(10) |',
             '|---|---|---|---|---|']
    for h in r['per_horizon']:
        lines.append(f'| {h["steps"]} ({h["ms"]} ms) | {_fmt(h["htm_raw_pct"])} | '
                     f'{_fmt(h.get("htm_median5_pct"))} | {_fmt(h["persistence_pct"])} | '
                     f'{_fmt(h["online_AR_pct"])} |')
    best = min(('HTM', e['raw']), *[(n, v) for n, v in
                                    r['baselines_second_half_error_pct'].items()],
               key=lambda nv: nv[1] if math.isfinite(nv[1]) else math.inf)
    lines += ['', f'At 10 steps the lowest error is that of **{best[0]}** '
              f'({_fmt(best[1])} %).', '', '![pose](fig5_fig6_pose.png)', '']
    return lines


# ---- 2. recall --------------------------------------------------------------------------------
RECALL_PHASES = 8          # takeovers at evenly spread phases of the sine (in-process table)


def _recall_runs(model_file: Path, y: np.ndarray, teach: int, period: float, tm: str,
                 steps: int = 300) -> list:
    """Fluent continuation and re-entries after a takeover at each of RECALL_PHASES phases:
    the learned model (a copy per takeover, learning off) fed its own 1-step prediction as
    the next setpoint, as in the closed loop (the muscle reports the setpoint it was sent)."""
    base = ArmHTM.load(model_file)
    sine = an.SineDynamics.fit(y[max(0, teach - int(4 * period)):teach], period)
    field = base.config.fields[0]
    rows = []
    for j in range(RECALL_PHASES):
        model = ArmHTM.load(model_file)
        if tm != base.config.tm:
            raise ValueError('a takeover model is of the saved TM kind')
        off = int(round(j * period / RECALL_PHASES))
        for i in range(teach, teach + off):            # the teacher's sine up to the takeover
            model.step({SETPOINT: float(y[i])}, learn=False)
        x, out = float(y[teach + off]), []
        for _ in range(steps):
            v = model.step({SETPOINT: x}, learn=False).value[0]
            if math.isfinite(v):
                x = min(max(float(v), field.minval), field.maxval)
            out.append(x)
        runs = an.pattern_runs(np.array(out), sine)
        fluent = runs[0][1] if runs and runs[0][0] <= 2 else 0
        rows.append({'phase_steps': off, 'fluent_steps': int(fluent),
                     'reentries': len([r for r in runs if r[0] > 2]),
                     'following_share': float(sum(n for _, n in runs) / steps)})
    return rows


def part_recall(opts, out: Path, log) -> tuple:
    from dataclasses import replace
    from arm_conditioning.dataset import ArmRecording
    bag = ArmRecording.from_bag(Path(opts.bags) / 'arm_sine_setpoint')
    y = bag.column(SETPOINT)
    taught = np.flatnonzero(np.abs(np.diff(y)) > 0)
    teach = int(taught[-1]) + 1 if taught.size else len(y)     # the sine's last command
    period = _dominant_period(y[:teach])
    field = _field(SETPOINT, y[:teach], n=PAPER['recall_input_bits'])
    config = ArmModelConfig(fields=(field,), predicted_field=SETPOINT)
    table = {}
    model_file = out / 'recall_model.npz'
    for tm in ('backtracking', 'plain'):
        model = ArmHTM(replace(config, tm=tm))
        log(f'  recall: {teach} steps of the sine in {bag.source} learned online ({tm} TM)')
        an.run_online(model, {SETPOINT: y}, learn=True, stop=teach)
        path = out / f'recall_model_{tm}.npz'
        model.save(path, overwrite=True)
        table[tm] = _recall_runs(path, y, teach, period, tm)
        if tm == config.tm:
            model.save(model_file, overwrite=True)
    lead = float(opts.recall_lead_seconds)
    run = LiveRun('recall', out, 'sine_setpoint', opts.seed, lead + opts.recall_seconds,
                  {'model_file': str(model_file), 'learn': False, 'recall_from': lead,
                   'recall_unit': 'biceps_longus', 'recall_step': 1,
                   'setpoint_min': field.minval, 'setpoint_max': field.maxval},
                  guide={'teach_until': lead}, log=log)
    rec = run.recording()
    yl = rec.column(SETPOINT)
    i0 = int(np.searchsorted(rec.times, lead - 1e-6))
    sine = an.SineDynamics.fit(yl[:i0], period) if i0 > period else \
        an.SineDynamics.fit(y[teach - int(4 * period):teach], period)
    runs = an.pattern_runs(yl[i0:], sine)
    fluent = runs[0][1] if runs and runs[0][0] <= 2 else 0
    reentries = [r for r in runs if r[0] > 2]
    summary = {tm: {'fluent_steps_median': float(np.median([r['fluent_steps'] for r in rows])),
                    'fluent_steps': [r['fluent_steps'] for r in rows],
                    'following_share_mean': float(np.mean([r['following_share']
                                                           for r in rows]))}
               for tm, rows in table.items()}
    res = {'seed': opts.seed, 'learned_steps': teach, 'learned_from': str(bag.source),
           'input_bits': field.n, 'tm': config.tm, 'sine_period_steps': period,
           'sine_amplitude_m': sine.amplitude, 'live': {
               'lead_in_seconds': lead, 'recall_seconds': opts.recall_seconds,
               'fluent_steps': int(fluent), 'reentries': len(reentries),
               'reentry_lengths': [int(n) for _, n in reentries],
               'following_share': float(sum(n for _, n in runs) / max(1, yl.size - i0)),
               'node': run.node_summary, 'wall_seconds': round(run.wall, 1)},
           'takeover_phases': table, 'takeover_summary': summary}
    _plot_recall(out, rec.times, yl, i0, rec)
    live = res['live']
    lines = ['## Synaptic motion recall (Fig. 7)', '',
             f'The experimenter\'s sine on the `biceps_longus` POSITION setpoint '
             f'({1e3 * sine.amplitude:.0f} mm, {period * CONTROL_PERIOD:.2f} s = {period:.0f} '
             f'steps), learned online from its efference copy (the setpoint the muscle '
             f'reports) over the {teach * CONTROL_PERIOD:.0f} s it was taught in '
             f'`{bag.source}` ({field.n} input bits, {config.tm} TM). Then, live over DDS '
             f'(world seed {opts.seed}), the sine ran {lead:g} s with learning off, and from '
             f'there the node\'s 1-step prediction was the setpoint (closed loop through the '
             f'sim) for {opts.recall_seconds:g} s. A step follows the pattern when the next '
             'setpoint lies within half the sine\'s largest one-step change of where the sine '
             'would go from the current value in the current direction.', '',
             '| figure | paper | here (live) |', '|---|---|---|',
             f'| fluent continuation before the first step off the pattern | about 40 steps '
             f'(half a period) | {live["fluent_steps"]} steps '
             f'({live["fluent_steps"] / period:.2f} periods) |',
             f'| later runs that follow the pattern again (re-entries) | "about 20, 10 and '
             f'less" steps | {live["reentries"]}: '
             f'{", ".join(str(n) for n in live["reentry_lengths"][:8]) or "none"} |',
             f'| share of the recall that follows the pattern | not given | '
             f'{100 * live["following_share"]:.0f} % |', '',
             f'One takeover depends on the phase it falls on. The same learned models, the loop '
             f'closed in-process, taken over at {RECALL_PHASES} phases of the sine '
             f'({300} recall steps each): fluent steps per takeover.', '',
             '| TM | fluent steps per takeover phase | median | share following |',
             '|---|---|---|---|']
    for tm, rows in table.items():
        lines.append(f'| {tm} | {", ".join(str(r["fluent_steps"]) for r in rows)} | '
                     f'{summary[tm]["fluent_steps_median"]:.0f} | '
                     f'{100 * summary[tm]["following_share_mean"]:.0f} % |')
    lines += ['', '![recall](fig7_recall.png)', '']
    return res, lines


def _plot_recall(out: Path, t, y, i0, rec):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 3.5))
    a = max(0, i0 - 200)
    b = min(len(t), i0 + 400)
    ax.plot(t[a:b], 1e3 * y[a:b], color='tab:red', label='biceps_longus setpoint (commanded)')
    if rec.predictions is not None:
        k = rec.predictions['steps'].index(1)
        p = an.at_target(rec.predictions['raw'][:, k], 1)
        ax.plot(t[a:b], 1e3 * p[a:b], color='tab:blue', linestyle='--',
                label='HTM 1-step prediction')
    ax.axvline(t[i0], color='black')
    _label(ax, 'Fig. 7: learning off and recall on at the black line', 'setpoint (mm)',
           'upper right')
    _save(plt, fig, out / 'fig7_recall.png')


# ---- 3. lifts --------------------------------------------------------------------------------
def _lift_model(rec, fields: list, learn_seconds: float) -> tuple:
    """A Table I model of the motor position over ``fields`` (ranges from the recording)."""
    config = ArmModelConfig(fields=tuple(_field(f, rec.column(f), PAPER['conditioning_bits'])
                                         for f in fields), predicted_field=MOTOR)
    return ArmHTM(config), int(round(learn_seconds / CONTROL_PERIOD))


def part_lifts(opts, out: Path, log) -> tuple:
    from arm_conditioning.dataset import ArmRecording
    learn = float(opts.learn_seconds)
    res, plots = {}, {}
    for key, bag, fields in (('without', 'arm_lifts', [MOTOR]),
                             ('with', 'arm_stimulus_lifts', [MOTOR, KNOB])):
        rec = ArmRecording.from_bag(Path(opts.bags) / bag)
        model, n = _lift_model(rec, fields, learn)
        n = min(n, len(rec))
        cols = {f: rec.column(f) for f in fields}
        log(f'  lifts {key} the stimulus: {n} steps of {bag} learned online ...')
        runout = an.run_online(model, cols, learn=True, stop=n)
        k = runout.horizon(HORIZON)
        x = rec.column(MOTOR)[:n]
        pred = an.at_target(runout.raw[:, k], HORIZON)
        onsets = an.motion_onsets(x)
        window = onsets[onsets >= n - int(30 / CONTROL_PERIOD)]
        window = window[window < n - 120]
        errs = an.lift_errors(pred, x, window)
        errs['anomaly_at_onset'] = float(np.nanmean([runout.anomaly[o - 5:o + 10].mean()
                                                     for o in window])) if len(window) \
            else math.nan
        errs.update({'bag': str(rec.source), 'fields': fields, 'learn_seconds': n * 0.02,
                     'lifts_learned': int(np.sum(onsets < n)),
                     'model_step_median_ms': float(1e3 * np.median(runout.step_seconds))})
        res[key] = errs
        plots[key] = (rec.times[:n], x, pred, rec.column(KNOB)[:n] if KNOB in fields
                      else None)
        if key == 'with':
            res['_model'] = model
    _plot_lifts(out, plots)
    w, s = res['without'], res['with']
    lines = ['## Non-periodic motion prediction (Fig. 8)', '',
             f'Single guided lifts with random pauses of 0-5 s, without and with the knob turn '
             f'before each lift, learned online for the same {learn:.0f} s (paper: 2.5 min '
             'without, 2 min with); the biceps_longus motor position predicted 10 steps '
             '(200 ms) ahead, errors in % of the motion\'s range over the lifts of the last '
             '30 s: at motion onset (the first 25 steps of each lift) and over the lift '
             '(120 steps).', '',
             '| | paper | without stimulus | with stimulus |', '|---|---|---|---|',
             f'| lifts learned | about 30 / 24 | {w["lifts_learned"]} | '
             f'{s["lifts_learned"]} |',
             f'| error at motion onset | "never adequately" / "quite accurately" | '
             f'{_fmt(w["onset_error_pct"])} % | {_fmt(s["onset_error_pct"])} % |',
             f'| error over the lift | "spiking all along" / "tracks the structure" | '
             f'{_fmt(w["lift_error_pct"])} % | {_fmt(s["lift_error_pct"])} % |',
             f'| raw anomaly at onset | high / (lower) | {_fmt(w["anomaly_at_onset"], ".2f")} '
             f'| {_fmt(s["anomaly_at_onset"], ".2f")} |', '',
             '![lifts](fig8_lifts.png)', '']
    return res, lines


def _plot_lifts(out: Path, plots: dict):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8), sharey=True)
    for ax, (key, (t, x, pred, knob)) in zip(axes, plots.items()):
        a = max(0, len(t) - int(20 / CONTROL_PERIOD))
        ax.plot(t[a:], 1e3 * x[a:], color='tab:blue', label='motor position')
        ax.plot(t[a:], 1e3 * pred[a:], color='tab:red', label='10-step prediction')
        if knob is not None:
            _knob_twin(ax, t[a:], knob[a:], label='knob (rad)')
        ax.set_title(f'{key} the stimulus')
        ax.set_xlabel('time (s)')
    axes[0].set_ylabel('biceps_longus motor (mm)')
    axes[0].legend(fontsize=8, loc='upper left')
    fig.suptitle('Fig. 8: lifts with random pauses, the last 20 s of learning')
    _save(plt, fig, out / 'fig8_lifts.png')


# ---- 4. expectation ---------------------------------------------------------------------------
def part_expectation(opts, out: Path, log, lifts: dict = None) -> tuple:
    from arm_conditioning.dataset import ArmRecording
    rec = ArmRecording.from_bag(Path(opts.bags) / 'arm_stimulus_lifts')
    learn = float(opts.learn_seconds)
    test_start = _test_start(rec)
    model = lifts.get('_model') if lifts else None
    n_learn = min(int(round(learn / CONTROL_PERIOD)), test_start)
    cols = {f: rec.column(f) for f in (MOTOR, KNOB)}
    if model is None:
        model, _ = _lift_model(rec, [MOTOR, KNOB], learn)
        an.run_online(model, cols, learn=True, stop=n_learn)
    if n_learn < test_start:        # the rest of the teach phase, still learning
        an.run_online(model, cols, learn=True, start=n_learn, stop=test_start)
    log(f'  expectation: learning off over the test phase ({len(rec) - test_start} steps)')
    runout = an.run_online(model, cols, learn=False, start=test_start)
    x = rec.column(MOTOR)
    rest = float(np.median(x[test_start:]))
    amplitude = _learned_lift_amplitude(x[:test_start])
    knob = rec.column(KNOB)[test_start:]
    stims = an.stimulus_onsets(knob)
    window = int(3.0 / CONTROL_PERIOD)
    peak = np.nanmax(runout.raw, axis=1) - rest        # highest predicted motor, any horizon
    rows = []
    for s in stims:
        strength = float(knob[s:s + 40].max())
        rows.append({'time_s': float(rec.times[test_start + s]),
                     'knob_peak_rad': strength,
                     'predicted_lift_m': float(np.nanmax(peak[s:s + window])),
                     'predicted_lift_share': float(np.nanmax(peak[s:s + window]) / amplitude),
                     'actual_lift_m': float(x[test_start + s:test_start + s + window].max()
                                            - rest)})
    quiet = _quiet_windows(len(knob), stims, window)
    none = float(max((np.nanmax(peak[a:b]) for a, b in quiet), default=math.nan))
    res = {'learned_lift_amplitude_m': amplitude, 'stimuli': rows,
           'no_stimulus_predicted_lift_m': none,
           'no_stimulus_predicted_lift_share': none / amplitude}
    _plot_expectation(out, rec.times[test_start:], x[test_start:], knob, runout, rest)
    lines = ['## Conditioned expectation (Fig. 10)', '',
             'The stimulus model of Fig. 8, learning off over the recording\'s test phase: '
             'the knob turned alone, the arm not moved. Predicted lift = the highest motor '
             'position the model predicts at any horizon within 3 s of the turn, above rest, '
             'and as a share of the lifts it learned.', '',
             '| stimulus (knob peak) | paper | predicted lift | share of the learned lift | '
             'actual motion |', '|---|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r["knob_peak_rad"]:.2f} rad | full / weaker lift predicted | '
                     f'{1e3 * r["predicted_lift_m"]:.1f} mm | '
                     f'{100 * r["predicted_lift_share"]:.0f} % | '
                     f'{1e3 * r["actual_lift_m"]:.1f} mm |')
    lines += [f'| none (quiet windows) | no lift | {1e3 * none:.1f} mm | '
              f'{100 * res["no_stimulus_predicted_lift_share"]:.0f} % | |', '',
              '![expectation](fig10_expectation.png)', '']
    return res, lines


def _test_start(rec) -> int:
    """First step of the guide's test phase: the hand lets go for good."""
    active = np.asarray(rec.hand_active, bool)
    if not active.any():
        raise ValueError(f'{rec.source}: no guided part (hand never active)')
    last = int(np.flatnonzero(active)[-1])
    return last + 1


def _learned_lift_amplitude(x: np.ndarray) -> float:
    onsets = an.motion_onsets(x)
    rest = float(np.percentile(x, 5))
    peaks = [x[o:o + 150].max() - rest for o in onsets]
    return float(np.median(peaks)) if peaks else float(np.ptp(x))


def _quiet_windows(n: int, stims, window: int) -> list:
    """Windows of ``window`` steps that start at least 3 s after any stimulus."""
    out, a = [], 0
    for s in list(stims) + [n + window]:
        start = a
        while start + window <= min(n, s):
            out.append((start, start + window))
            start += window
        a = s + window
    return out


def _plot_expectation(out, t, x, knob, runout, rest):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t, 1e3 * x, color='tab:blue', label='motor position (actual, not moved)')
    k = runout.horizon(HORIZON)
    ax.plot(t, 1e3 * an.at_target(runout.raw[:, k], HORIZON), color='tab:green',
            label='10-step prediction')
    _knob_twin(ax, t, knob)
    _label(ax, 'Fig. 10: learning off, the stimulus alone', 'biceps_longus motor (mm)')
    _save(plt, fig, out / 'fig10_expectation.png')


# ---- 5. reaction -----------------------------------------------------------------------------
def part_reaction(opts, out: Path, log) -> tuple:
    from arm_conditioning.dataset import ArmRecording
    src = ArmRecording.from_bag(Path(opts.bags) / 'arm_stimulus_lifts')
    test_start = _test_start(src)
    fields = [MOTOR, KNOB, ELBOW]
    config = ArmModelConfig(fields=tuple(_field(f, src.column(f), PAPER['conditioning_bits'])
                                         for f in fields), predicted_field=MOTOR)
    model = ArmHTM(config)
    log(f'  reaction: {test_start} steps of the teach phase learned online in-process ...')
    an.run_online(model, {f: src.column(f) for f in fields}, learn=True, stop=test_start)
    model_file = out / 'reaction_model.npz'
    model.save(model_file, overwrite=True)
    motor = config.fields[0]
    run = LiveRun('reaction', out, 'stimulus_lifts', opts.seed, opts.reaction_seconds,
                  {'model_file': str(model_file), 'learn': False, 'recall': True,
                   'recall_unit': 'biceps_longus', 'recall_step': int(opts.reaction_step),
                   'setpoint_min': motor.minval, 'setpoint_max': motor.maxval},
                  guide={'teach_until': 0.0}, log=log)
    rec = run.recording()
    elbow, knob, x = rec.column(ELBOW), rec.column(KNOB), rec.column(MOTOR)
    stims = an.stimulus_onsets(knob)
    window = int(3.0 / CONTROL_PERIOD)
    rows = []
    for s in stims:
        base = float(elbow[max(0, s - 5):s + 1].mean())
        rows.append({'time_s': float(rec.times[s]), 'knob_peak_rad': float(knob[s:s + 40].max()),
                     'elbow_lift_deg': float(np.degrees(elbow[s:s + window].max() - base)),
                     'motor_lift_m': float(x[s:s + window].max() - x[max(0, s - 5):s + 1].mean())})
    quiet = _quiet_windows(len(knob), stims, window)
    none = float(max((np.degrees(elbow[a:b].max() - elbow[a]) for a, b in quiet),
                     default=math.nan))
    res = {'seed': opts.seed, 'recall_step': int(opts.reaction_step),
           'fields': [f.as_dict() for f in config.fields], 'stimuli': rows,
           'no_stimulus_elbow_lift_deg': none, 'node': run.node_summary,
           'wall_seconds': round(run.wall, 1)}
    _plot_reaction(out, rec.times, elbow, knob, x)
    lines = ['## Conditioned reaction (Fig. 11)', '',
             f'A model of {", ".join(f"`{f}`" for f in fields)} (272 bits each) learned online '
             f'on the teach phase of `{src.source}`, then, live over DDS with learning off, its '
             f'{opts.reaction_step}-step prediction of the motor position is the '
             '`biceps_longus` POSITION setpoint while the guide turns the knob alone (world '
             f'seed {opts.seed}). Executed lift: the elbow\'s rise within 3 s of each turn.',
             '', '| stimulus (knob peak) | paper | elbow lift | motor wound in |',
             '|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r["knob_peak_rad"]:.2f} rad | arm lifts (weaker for a weaker '
                     f'stimulus) | {r["elbow_lift_deg"]:.1f} deg | '
                     f'{1e3 * r["motor_lift_m"]:.1f} mm |')
    lines += [f'| none (quiet windows) | no lift | {_fmt(none)} deg | |', '',
              '![reaction](fig11_reaction.png)', '']
    return res, lines


def _plot_reaction(out, t, elbow, knob, x):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t, np.degrees(elbow), color='tab:blue', label='elbow (deg)')
    ax.plot(t, 1e3 * x, color='tab:green', label='biceps_longus motor (mm)')
    _knob_twin(ax, t, knob, alpha=0.7)
    _label(ax, 'Fig. 11: the prediction drives the biceps; the knob turned alone')
    _save(plt, fig, out / 'fig11_reaction.png')


# ---- main ------------------------------------------------------------------------------------
@entry_point('arm_experiments')
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='arm_experiments',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--bags', default='bags', help='folder of the arm recordings')
    parser.add_argument('--out', default='reports/arm', help='report folder')
    parser.add_argument('--fields', default='', help='model config of the pose experiment '
                        '(default: config/arm_handshake_fields.yaml, the winner '
                        'arm_field_search wrote on bags/arm_handshake)')
    parser.add_argument('--seed', type=int, default=2, help='world and guide seed of the live '
                        'runs (the recordings are seed 1)')
    parser.add_argument('--parts', default=','.join(PARTS), help='comma-separated: ' +
                        ', '.join(PARTS))
    parser.add_argument('--learn-seconds', type=float, default=120.0,
                        help='learning time of the lift models (default 120)')
    parser.add_argument('--pose-seconds', type=float, default=60.0,
                        help='sim seconds of the live handshake (default 60: 30 repetitions)')
    parser.add_argument('--recall-lead-seconds', type=float, default=4.0,
                        help='live recall: seconds of the sine before the takeover')
    parser.add_argument('--recall-seconds', type=float, default=16.0)
    parser.add_argument('--reaction-seconds', type=float, default=30.0)
    parser.add_argument('--reaction-step', type=int, default=10, help='horizon of the '
                        'prediction the reaction commands (default 10, the paper\'s horizon: '
                        'the motor lags its setpoint)')
    opts = parser.parse_args(argv)
    if not opts.fields:
        from applications.corridor_graph import config_path
        opts.fields = config_path('arm_handshake_fields.yaml')
    parts = [p.strip() for p in opts.parts.split(',') if p.strip()]
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        parser.error(f'unknown parts {unknown}; known: {", ".join(PARTS)}')
    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    results, report = {'paper': PAPER}, ['# Arm conditioning: the experiments on the '
                                         'simulated Myorobotics arm', '']
    failed = []
    lifts = None
    for name in PARTS:
        if name not in parts:
            continue
        print(f'{name} ...', flush=True)
        t0 = time.monotonic()
        try:
            fn = {'pose': part_pose, 'recall': part_recall, 'lifts': part_lifts,
                  'expectation': part_expectation, 'reaction': part_reaction}[name]
            res, lines = (fn(opts, out, print, lifts) if name == 'expectation'
                          else fn(opts, out, print))
        except Exception as exc:  # noqa: BLE001 - one failed part must not hide the others
            failed.append(name)
            print(f'{name} failed: {exc}', file=sys.stderr, flush=True)
            results[name] = {'status': 'failed', 'error': str(exc)}
            report += [f'## {name}', '', f'Failed: {exc}', '']
            continue
        if name == 'lifts':
            lifts = res
            res = {k: v for k, v in res.items() if not k.startswith('_')}
        res['part_wall_seconds'] = round(time.monotonic() - t0, 1)
        results[name] = res
        report += lines
        print(f'{name} done in {res["part_wall_seconds"]:.0f} s', flush=True)
    (out / 'report.md').write_text('\n'.join(report) + '\n')
    write_json(out / 'results.json', results, str_keys=True)
    print('\n'.join(report))
    print(out / 'results.json')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
