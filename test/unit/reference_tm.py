"""Plain, readable Temporal Memory used only to check htm_core.temporal_memory step by step.

The rules are those of the NuPIC / BAMI Temporal Memory as documented in
htm_core/temporal_memory.py; every deterministic choice is spelled out the same way:

* segments are ordered by (cell, segment id); a new segment takes the most recently freed id
  (a LIFO stack), else the next unused id;
* synapses of a segment keep their creation order; the weakest one is the first with the
  smallest permanence;
* random draws come from SplitMix64 (same seed state as the fast TM), ``next() % n``;
* permanences are float32 and updated with float32 arithmetic, like the kernels.
"""
import numpy as np

MASK64 = (1 << 64) - 1
EPSILON = np.float32(1e-5)
ZERO = np.float32(0.0)
ONE = np.float32(1.0)


class SplitMix64:
    def __init__(self, state):
        self.state = int(state) & MASK64

    def next(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)

    def below(self, n):
        return self.next() % n


class Segment:
    def __init__(self, cell, last_used):
        self.cell = cell
        self.last_used = last_used
        self.synapses = []          # [presynaptic cell, float32 permanence], creation order


class ReferenceTM:
    def __init__(self, config, rng_state):
        self.cfg = config
        self.cpc = config.cells_per_column
        self.n_cells = config.column_count * config.cells_per_column
        self.rng = SplitMix64(rng_state)
        self.connected = np.float32(config.connected_permanence - 1e-5)
        self.inc = np.float32(config.permanence_increment)
        self.dec = np.float32(config.permanence_decrement)
        self.psd = np.float32(config.predicted_segment_decrement)
        self.init_perm = np.float32(config.initial_permanence)
        self.segments = {}          # id -> Segment
        self.free_ids = []
        self.next_id = 0
        self.iteration = 0
        self.active_cells = []
        self.winner_cells = []
        self.prev_ext_active = []
        self.prev_ext_winners = []
        self.active_segments = []
        self.matching_segments = []
        self.num_active_potential = {}
        self.anomaly = 0.0

    # ---------------------------------------------------------------- connections
    def segments_of(self, cell):
        return [s for s, seg in self.segments.items() if seg.cell == cell]

    def create_segment(self, cell):
        while len(self.segments_of(cell)) >= self.cfg.max_segments_per_cell:
            lru = min(self.segments_of(cell), key=lambda s: (self.segments[s].last_used, s))
            self.destroy_segment(lru)
        if self.free_ids:
            sid = self.free_ids.pop()
        else:
            sid = self.next_id
            self.next_id += 1
        self.segments[sid] = Segment(cell, self.iteration)
        return sid

    def destroy_segment(self, sid):
        del self.segments[sid]
        self.free_ids.append(sid)

    def reinforce(self, sid, prev_active, prev_winners, n_potential):
        """Learning on a segment that predicted its column: adapt it, then grow it towards
        max_new_synapse_count synapses to the previous winners."""
        self.adapt(sid, prev_active, self.inc, self.dec)
        n_grow = self.cfg.max_new_synapse_count - n_potential
        if n_grow > 0:
            self.grow(sid, n_grow, prev_winners)

    def adapt(self, sid, prev_active, inc, dec):
        seg = self.segments[sid]
        kept = []
        for pre, perm in seg.synapses:
            perm = perm + inc if pre in prev_active else perm - dec
            perm = min(perm, ONE)
            if perm >= EPSILON:
                kept.append([pre, np.float32(perm)])
        seg.synapses = kept
        if not seg.synapses:
            self.destroy_segment(sid)

    def grow(self, sid, n_desired, prev_winners):
        seg = self.segments[sid]
        present = {pre for pre, _ in seg.synapses}
        candidates = [c for c in prev_winners if c not in present]
        n_actual = min(n_desired, len(candidates))
        overrun = len(seg.synapses) + n_actual - self.cfg.max_synapses_per_segment
        for _ in range(max(overrun, 0)):
            weak = [k for k, (pre, _) in enumerate(seg.synapses) if pre not in prev_winners]
            if not weak:
                break
            k = min(weak, key=lambda j: (seg.synapses[j][1], j))
            del seg.synapses[k]
        n_actual = min(n_actual, self.cfg.max_synapses_per_segment - len(seg.synapses))
        for _ in range(n_actual):
            j = self.rng.below(len(candidates))
            seg.synapses.append([candidates.pop(j), self.init_perm])

    def least_used_cell(self, column, rng):
        cells = range(column * self.cpc, (column + 1) * self.cpc)
        counts = {c: len(self.segments_of(c)) for c in cells}
        fewest = min(counts.values())
        tied = [c for c in cells if counts[c] == fewest]
        return tied[0] if len(tied) == 1 else tied[rng.below(len(tied))]

    # ---------------------------------------------------------------------- step
    def compute(self, active_columns, learn=True, ext_active=(), ext_winners=None):
        ext_winners = list(ext_active) if ext_winners is None else list(ext_winners)
        rng = self.rng if learn else SplitMix64(self.rng.state)
        prev_active = set(self.active_cells) | set(self.prev_ext_active)
        prev_winners = sorted(self.winner_cells) + sorted(self.prev_ext_winners)
        prev_winner_set = set(prev_winners)
        predicted_cols = {self.segments[s].cell // self.cpc for s in self.active_segments}
        active_columns = sorted(int(c) for c in active_columns)
        n_cols = len(active_columns)
        self.anomaly = 0.0 if n_cols == 0 else \
            1.0 - sum(c in predicted_cols for c in active_columns) / n_cols

        def col_of(s):
            return self.segments[s].cell // self.cpc
        active_by_col, matching_by_col = {}, {}
        for s in self.active_segments:
            active_by_col.setdefault(col_of(s), []).append(s)
        for s in self.matching_segments:
            matching_by_col.setdefault(col_of(s), []).append(s)
        npot = self.num_active_potential
        active_cells, winner_cells = [], []
        for col in sorted(set(active_columns) | set(active_by_col) | set(matching_by_col)):
            if col in active_columns:
                if col in active_by_col:
                    for s in active_by_col[col]:
                        cell = self.segments[s].cell
                        if cell not in active_cells:
                            active_cells.append(cell)
                            winner_cells.append(cell)
                        if learn:
                            self.reinforce(s, prev_active, prev_winners, npot[s])
                else:
                    active_cells += list(range(col * self.cpc, (col + 1) * self.cpc))
                    matching = matching_by_col.get(col, [])
                    if matching:
                        best = max(matching, key=lambda s: npot[s])   # first of the maxima
                        winner = self.segments[best].cell
                        if learn:
                            self.reinforce(best, prev_active, prev_winners, npot[best])
                    else:
                        winner = self.least_used_cell(col, rng)
                        if learn and prev_winners:
                            s = self.create_segment(winner)
                            self.grow(s, min(self.cfg.max_new_synapse_count, len(prev_winners)),
                                      prev_winners)
                    winner_cells.append(winner)
            elif learn and self.psd > 0:
                for s in matching_by_col.get(col, []):
                    if s in self.segments:
                        self.adapt(s, prev_active, -self.psd, ZERO)
        del prev_winner_set
        self.active_cells = active_cells
        self.winner_cells = winner_cells
        self.prev_ext_active = [self.n_cells + int(i) for i in ext_active]
        self.prev_ext_winners = [self.n_cells + int(i) for i in ext_winners]

        # segment activity predicting the next step
        presyn = set(active_cells) | set(self.prev_ext_active)
        self.num_active_potential = {}
        active, matching = [], []
        for s, seg in self.segments.items():
            n_pot = sum(pre in presyn for pre, _ in seg.synapses)
            n_conn = sum(pre in presyn and perm >= self.connected for pre, perm in seg.synapses)
            self.num_active_potential[s] = n_pot
            if n_conn >= self.cfg.activation_threshold:
                active.append(s)
            if n_pot >= self.cfg.min_threshold:
                matching.append(s)
        order = lambda s: (self.segments[s].cell, s)   # noqa: E731
        self.active_segments = sorted(active, key=order)
        self.matching_segments = sorted(matching, key=order)
        if learn:
            for s in self.active_segments:
                self.segments[s].last_used = self.iteration
            self.iteration += 1

    def reset(self):
        self.active_cells, self.winner_cells = [], []
        self.prev_ext_active, self.prev_ext_winners = [], []
        self.active_segments, self.matching_segments = [], []
        self.anomaly = 0.0

    @property
    def predictive_cells(self):
        return sorted({self.segments[s].cell for s in self.active_segments})

    def num_synapses(self):
        return sum(len(seg.synapses) for seg in self.segments.values())
