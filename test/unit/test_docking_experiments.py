"""Docking experiments (seed 001 Tables 3-4): statistics and one in-process closed-loop trial."""
import numpy as np
import pytest

from docking_predictor.agent import AgentMeta, DockingAgent
from docking_predictor.params import ElmanParams
from sim_bridge import docking_experiments as X


def test_wilson_interval_known_values():
    lo, hi = X.wilson_interval(16, 25)          # the paper's Table 3 without prediction
    assert (lo, hi) == (pytest.approx(0.4452, abs=1e-3), pytest.approx(0.7975, abs=1e-3))
    assert X.wilson_interval(0, 20)[0] == 0.0
    assert X.wilson_interval(20, 20)[1] == 1.0


def test_summarise_uses_successful_trials_and_sample_variance():
    rows = [{'seed': 1, 'success': True, 'outcome': 'docked', 'time_to_dock': 3.0},
            {'seed': 2, 'success': True, 'outcome': 'docked', 'time_to_dock': 5.0},
            {'seed': 3, 'success': False, 'outcome': 'lost', 'time_to_dock': None}]
    s = X.summarise(rows)
    assert (s['trials'], s['success']) == (3, 2)
    assert s['rate'] == pytest.approx(2 / 3)
    assert s['mean_time'] == pytest.approx(4.0) and s['variance'] == pytest.approx(2.0)
    assert s['outcomes'] == {'docked': 2, 'lost': 1}


def test_an_agent_trial_runs_in_process_and_logs_every_step():
    meta = AgentMeta(ranges=((30.0, 140.0), (-0.3, 0.3), (-400.0, 400.0)), horizon_steps=1.6)
    agent = DockingAgent.create(meta, ElmanParams.recommended(n_hidden=8), seed=0)
    agent.cacla.w_actor[2] = -5.0      # never grasps: walks straight ahead until it ends
    cid, world = X.make_world('lan')
    try:
        r = X.run_agent_trial(world, agent, seed=7000, predictive=True, time_limit_s=9.0)
    finally:
        X.close_world(cid, world)
    assert not r['success'] and r['outcome'] in ('collision', 'lost', 'time_limit')
    log = np.asarray(r['log'], dtype=np.float64)
    # one row per decision; a 'lost' trial ends on a decision that is not executed
    assert log.shape[1] == 10 and len(log) == r['steps'] + (r['outcome'] == 'lost')
    traj = np.asarray(r['trajectory'])
    assert traj[-1, 1] < traj[0, 1]          # it walked towards the shelf
