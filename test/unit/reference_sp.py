"""Plain dense-matrix Spatial Pooler used only to check htm_core.spatial_pooler step by step.

It starts from the fast SP's initial potential pools, permanences and tie-break ranks (their
drawing is tested separately) and repeats every rule of htm_core/spatial_pooler.py with numpy on
a (columns x inputs) permanence matrix, in float32 like the kernels.  With ``nupic_exact``:
connected at permanence >= the threshold exactly, float32 duty cycles and their minima, and
(global inhibition, stimulus threshold 0) zero-overlap columns eligible, as nupic.core 0.4.10.
"""
import itertools
import math

import numpy as np


class ReferenceSP:
    def __init__(self, sp):
        cfg = sp.config
        self.cfg = cfg
        self.C = cfg.num_columns
        self.N = cfg.input_size
        self.dims = tuple(cfg.column_dimensions)
        self.potential = np.zeros((self.C, self.N), bool)
        self.perm = np.zeros((self.C, self.N), np.float32)
        for c in range(self.C):
            pot, perm = sp.permanences(c)
            self.potential[c, pot] = True
            self.perm[c, pot] = perm
        state = sp.get_state()
        self.rank = state['tie_rank'].copy()
        self.exact = cfg.nupic_exact
        self.thr = np.float32(np.float32(cfg.syn_perm_connected) - (0.0 if self.exact else 1e-6))
        self.trim = np.float32(cfg.syn_perm_active_inc / 2.0)
        self.inc = np.float32(cfg.syn_perm_active_inc)
        self.dec = np.float32(cfg.syn_perm_inactive_dec)
        self.below = np.float32(cfg.syn_perm_below_stimulus_inc)
        self.odc = np.zeros(self.C)
        self.adc = np.zeros(self.C)
        self.min_odc = np.zeros(self.C)
        self.min_adc = np.zeros(self.C)
        self.bf = np.ones(self.C)
        self.iteration = 0
        self.radius = sp.inhibition_radius

    # ------------------------------------------------------------------ topology
    def neighbours(self, c):
        """Columns within the inhibition radius of c (hypercube, wrap or clip), c excluded."""
        coord = np.unravel_index(c, self.dims)
        ranges = []
        for x, d in zip(coord, self.dims):
            if self.cfg.wrap_around:
                if 2 * self.radius + 1 >= d:
                    ranges.append(range(d))
                else:
                    ranges.append([(x + o) % d for o in range(-self.radius, self.radius + 1)])
            else:
                ranges.append(range(max(0, x - self.radius), min(d - 1, x + self.radius) + 1))
        out = [int(np.ravel_multi_index(p, self.dims)) for p in itertools.product(*ranges)]
        return [n for n in out if n != c]

    def use_global(self):
        return self.cfg.global_inhibition or self.radius > max(self.dims)

    def density(self):
        if self.cfg.local_area_density > 0:
            return self.cfg.local_area_density
        area = int(np.prod([min(d, 2 * self.radius + 1) for d in self.dims]))
        return min(self.cfg.num_active_columns_per_inh_area / min(self.C, area), 0.5)

    # ---------------------------------------------------------------------- step
    def update_column(self, c, delta, raise_perm):
        pot = self.potential[c]
        p = self.perm[c, pot] + delta[pot]
        if raise_perm:
            p = np.clip(p, np.float32(0), np.float32(1))
            while np.count_nonzero(p >= self.thr) < self.cfg.stimulus_threshold:
                p = p + self.below
        p[p < self.trim] = 0
        self.perm[c, pot] = np.clip(p, np.float32(0), np.float32(1))

    def compute(self, active_input, learn=True):
        cfg = self.cfg
        x = np.zeros(self.N, bool)
        x[active_input] = True
        connected = self.potential & (self.perm >= self.thr)
        overlaps = connected[:, x].sum(axis=1)
        eligible = (overlaps > 0) & (overlaps >= cfg.stimulus_threshold)
        if self.exact and self.use_global():
            eligible = overlaps >= cfg.stimulus_threshold
        score = np.where(eligible, self.bf * overlaps if learn else overlaps.astype(float), 0.0)
        if learn:
            self.iteration += 1
        if self.use_global():
            k = cfg.num_active_columns_per_inh_area or int(cfg.local_area_density * self.C)
            ranked = sorted(np.flatnonzero(eligible), key=lambda c: (score[c], self.rank[c]),
                            reverse=True)
            active = np.sort(np.array(ranked[:k], dtype=np.int64))
        else:
            density = self.density()
            active = []
            for c in np.flatnonzero(eligible):
                hood = self.neighbours(c)
                desired = int(0.5 + density * (len(hood) + 1))
                bigger = sum(eligible[n] and (score[n], self.rank[n]) > (score[c], self.rank[c])
                             for n in hood)
                if bigger < desired:
                    active.append(c)
            active = np.array(active, dtype=np.int64)
        self.overlaps, self.score = overlaps, score
        if not learn:
            return active
        delta = np.where(x, self.inc, -self.dec).astype(np.float32)
        for c in active:
            self.update_column(c, delta, True)
        period = float(min(cfg.duty_cycle_period, self.iteration))
        decay, weight = (period - 1.0) / period, 1.0 / period
        is_active = np.zeros(self.C, bool)
        is_active[active] = True
        if self.exact:
            f32 = np.float32
            p, pm1 = f32(period), f32(period - 1.0)
            self.odc = ((self.odc.astype(f32) * pm1 + (overlaps > 0).astype(f32)) / p
                        ).astype(np.float64)
            self.adc = ((self.adc.astype(f32) * pm1 + is_active.astype(f32)) / p
                        ).astype(np.float64)
        else:
            self.odc = self.odc * decay + np.where(overlaps > 0, weight, 0.0)
            self.adc = self.adc * decay + np.where(is_active, weight, 0.0)
        bump = np.full(self.N, self.below, np.float32)
        for c in np.flatnonzero(self.odc < self.min_odc):
            self.update_column(c, bump, False)
        if cfg.boost_mode == 'linear':
            m = self.min_adc
            with np.errstate(divide='ignore', invalid='ignore'):
                lin = cfg.max_boost + (1.0 - cfg.max_boost) * self.adc / m
            self.bf = np.where((m > 0) & (self.adc < m), lin, 1.0)
        elif cfg.boost_mode == 'exponential' and cfg.boost_strength > 0:
            if cfg.global_inhibition:
                target = np.full(self.C, self.density())
            else:
                target = np.array([np.mean(self.adc[[c] + self.neighbours(c)])
                                   for c in range(self.C)])
            # the scalar libm exp, as the kernel's: numpy's vectorised exp may differ in
            # the last bit on some CPUs, and the boosted scores are compared for ties
            self.bf = np.array([math.exp(v) for v in (target - self.adc) * cfg.boost_strength])
        if self.iteration % cfg.update_period == 0:
            self.update_radius()
            self.update_min_duty_cycles()
        return active

    def update_radius(self):
        if self.cfg.global_inhibition:
            self.radius = max(self.dims)
            return
        connected = self.potential & (self.perm >= self.thr)
        spans = [np.ptp(np.flatnonzero(row)) + 1 if row.any() else 0 for row in connected]
        diameter = np.mean(spans) * self.C / self.N
        side = diameter ** (1.0 / len(self.dims)) if diameter > 0 else 0.0
        self.radius = int(max(1.0, (side - 1.0) / 2.0) + 0.5)

    def update_min_duty_cycles(self):
        cfg = self.cfg
        for minimum, duty, pct in ((self.min_odc, self.odc, cfg.min_pct_overlap_duty_cycles),
                                   (self.min_adc, self.adc, cfg.min_pct_active_duty_cycles)):
            if not self.use_global():    # the largest duty cycle in each neighbourhood
                for c in range(self.C):
                    minimum[c] = duty[[c] + self.neighbours(c)].max() * pct
            elif self.exact:             # float32 arithmetic, as nupic.core
                minimum[:] = np.float32(np.float32(pct) * np.float32(duty.max()))
            else:
                minimum[:] = pct * duty.max()
