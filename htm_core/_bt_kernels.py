"""Private numba kernels of :mod:`htm_core.backtracking_tm` (flat arrays only).

The rules are documented in ``backtracking_tm.py``; this file only implements them.  Nothing
here validates its arguments: :class:`htm_core.backtracking_tm.BacktrackingTM` owns every
array and checks inputs at its boundary.

Data layout
-----------
* Segments live in a pool of ``S`` slots.  ``segi[s]`` holds the integer fields of segment
  ``s`` (columns ``SG_*``), ``segdc[s]`` its positive-activation duty cycle (float64).
  A free pool slot has ``segi[s, SG_CELL] == -1``; free slots are kept on ``seg_free``.
* Synapse ``k`` of segment ``s`` is node ``s * M + k`` (``M`` = max synapses per segment):
  ``syn_src`` (presynaptic cell), ``syn_perm`` (float32).  The first ``segi[s, SG_N]`` nodes
  of a segment are in use (unordered).
* Every used node has an entry ``(node << 1) | connected`` in the block list of its
  presynaptic cell (blocks of ``BLOCK`` entries; ``prei`` rows: first block, last block,
  entries; ``blki`` rows: next block, previous block, free-block stack; ``syn_loc[node]`` =
  position of its entry; ``bctr`` = the block counters of :mod:`htm_core._kernels`), so the
  segments a set of cells reaches are found by walking contiguous blocks (forward
  propagation); the flag is rewritten when a permanence crosses ``connected_permanence``.
* A cell's segments: ``cell_slots[cell, j]`` = pool slot of its segment ``j`` or -1 (a
  released segment leaves a hole that the next new segment on that cell fills);
  ``cell_nslots[cell]`` = slots ever used (NuPIC's cell "size", holes included).
* Learning states hold at most one cell per column: ``lrn[row, col]`` = cell or -1.
"""
import numpy as np
from numba import njit

from htm_core._kernels import BLOCK, rng_below, _inv_append, _inv_remove
from htm_core.nupic_random import uint32_below

FLAGS = dict(cache=True, nogil=True, fastmath=False)

# integer parameters (ip)
# (P_M: synapse slots per segment in the pool; P_MAXSYN: maxSynapsesPerSegment; P_FREE: the
# synapse-freeing rule, FREE_FIXED or FREE_0410; P_MAXTOT: live segments of the whole model at
# most, 0 = no model-wide limit)
P_COLS, P_CPC, P_ACT, P_MIN, P_NEW, P_MAXSEG, P_M, P_VALID, P_PAM, P_INFBT, P_LRNBT, \
    P_MAXSEQ, P_MAXSYN, P_FREE, P_MAXTOT, P_SIZE = range(16)
FREE_FIXED, FREE_0410 = 0, 1
# float parameters (fp)
F_INIT, F_CONN, F_MAX, F_DEC, F_INC, F_SIZE = range(6)
# counters (ctr, int64)
C_IT, C_NFREE, C_HW, C_PAM, C_SEQLEN, C_NUPD, C_NTOUCH, C_MARK, C_NINFH, C_NLRNH, \
    C_NIACT, C_NPRED, C_NPRED1, C_NBT, C_NLBT, C_VISITS, C_NPROP, C_NGHOST, C_NSTALE, C_NCLAMP, \
    C_SIZE = range(21)
# segment integer fields (segi columns)
# (SG_GHOST: synapses of the segment missing from the presynaptic index, rule FREE_0410)
SG_CELL, SG_SLOT, SG_N, SG_LAST, SG_POS, SG_TOT, SG_DCIT, SG_GHOST, SG_SIZE = range(9)
# learning state rows
L_ACT, L_ACT1, L_PRED, L_PRED1 = range(4)
# update record fields (updi columns)
U_CELL, U_SEG, U_TIME, U_N = range(4)

DC_TIERS = np.array([0, 100, 320, 1000, 3200, 10000, 32000, 100000, 320000], np.int64)
DC_ALPHAS = np.array([0.0, 0.0032, 0.0010, 0.00032, 0.00010, 0.000032, 0.000010, 0.0000032,
                      0.0000010], np.float64)


# ---------------------------------------------------------------------------------------------
# Segment duty cycle (positive activations)
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def draw_below(rng, n):
    """Uniform integer in [0, n): SplitMix64 on ``rng[0]`` for a 1-word ``rng``; nupic.core's
    generator for its 33-word state (:mod:`htm_core.nupic_random`, held in uint64 words)."""
    if rng.shape[0] == 1:
        return rng_below(rng, n)
    return uint32_below(rng, n)


@njit(**FLAGS)
def duty_cycle(s, it, active, read_only, segi, segdc):
    """Positive-activation duty cycle of segment ``s`` at learning iteration ``it``: the
    plain ratio up to iteration 100, then an exponential average whose rate falls with the
    iteration tier; ``active`` adds this iteration's activation."""
    if it <= DC_TIERS[1]:
        dc = segi[s, SG_POS] / it
        if not read_only:
            segi[s, SG_DCIT] = it
            segdc[s] = dc
        return dc
    age = it - segi[s, SG_DCIT]
    if age == 0 and not active:
        return segdc[s]
    alpha = 0.0
    for t in range(DC_TIERS.size - 1, 0, -1):
        if it > DC_TIERS[t]:
            alpha = DC_ALPHAS[t]
            break
    dc = (1.0 - alpha) ** age * segdc[s]
    if active:
        dc += alpha
    if not read_only:
        segdc[s] = dc
        segi[s, SG_DCIT] = it
    return dc


# ---------------------------------------------------------------------------------------------
# Synapse and segment pool
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def _index_add(node, src, flag, syn_loc, blk_data, blki, prei, bctr):
    """Put synapse node ``node`` on presynaptic cell ``src``'s list (connected flag)."""
    _inv_append(src, node, flag, syn_loc, blk_data, blki[0], blki[1], blki[2], prei[0],
                prei[1], prei[2], bctr)


@njit(**FLAGS)
def _index_remove(node, src, syn_loc, blk_data, blki, prei, bctr):
    _inv_remove(src, node, syn_loc, blk_data, blki[0], blki[1], blki[2], prei[0], prei[1],
                prei[2], bctr)


@njit(**FLAGS)
def _set_flag(node, flag, syn_loc, blk_data):
    loc = syn_loc[node]
    if loc >= 0:                     # a ghost synapse (syn_loc -1) has no index entry
        blk_data[loc] = (node << 1) | flag


@njit(**FLAGS)
def _remove_synapse(s, k, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr):
    """Remove synapse k of segment s (the segment's last synapse takes its place)."""
    n = segi[s, SG_N]
    node = s * M + k
    if syn_loc[node] >= 0:
        _index_remove(node, syn_src[node], syn_loc, blk_data, blki, prei, bctr)
    else:                            # a ghost: in the segment only
        segi[s, SG_GHOST] -= 1
    last = s * M + n - 1
    if last != node:
        syn_src[node] = syn_src[last]
        syn_perm[node] = syn_perm[last]
        loc = syn_loc[last]
        syn_loc[node] = loc
        if loc >= 0:
            blk_data[loc] = (node << 1) | (blk_data[loc] & 1)
    segi[s, SG_N] = n - 1


@njit(**FLAGS)
def _add_synapse(s, src, perm, conn, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                 bctr):
    n = segi[s, SG_N]
    node = s * M + n
    syn_src[node] = src
    syn_perm[node] = perm
    _index_add(node, src, 1 if perm >= conn else 0, syn_loc, blk_data, blki, prei, bctr)
    segi[s, SG_N] = n + 1


@njit(**FLAGS)
def _release_segment(s, M, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr,
                     seg_free, cell_slots):
    while segi[s, SG_N] > 0:
        _remove_synapse(s, segi[s, SG_N] - 1, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                        prei, bctr)
    cell_slots[segi[s, SG_CELL], segi[s, SG_SLOT]] = -1
    segi[s, SG_CELL] = -1
    seg_free[ctr[C_NFREE]] = s
    ctr[C_NFREE] += 1


@njit(**FLAGS)
def _new_segment(cell, it, ctr, segi, segdc, seg_free, cell_slots, cell_nslots):
    """A pool slot for a new segment on ``cell`` (its first hole, else a new cell slot)."""
    if ctr[C_NFREE] > 0:
        ctr[C_NFREE] -= 1
        s = seg_free[ctr[C_NFREE]]
    else:
        s = ctr[C_HW]
        ctr[C_HW] += 1
    slot = -1
    for j in range(cell_nslots[cell]):
        if cell_slots[cell, j] < 0:
            slot = j
            break
    if slot < 0:
        slot = cell_nslots[cell]
        cell_nslots[cell] += 1
    cell_slots[cell, slot] = s
    segi[s, SG_CELL] = cell
    segi[s, SG_SLOT] = slot
    segi[s, SG_N] = 0
    segi[s, SG_LAST] = it
    segi[s, SG_POS] = 1
    segi[s, SG_TOT] = 1
    segi[s, SG_DCIT] = it
    segi[s, SG_GHOST] = 0
    segdc[s] = 1.0 / it
    return s


# ---------------------------------------------------------------------------------------------
# Forward propagation
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def propagate(cells, n_cells, conn, M, ctr, syn_perm, syn_loc, blk_data, blki, prei, bctr, act_all,
              act_conn, touched):
    """Count, per segment, the synapses from ``cells[:n_cells]`` (any permanence:
    ``act_all``; permanence >= ``conn``: ``act_conn``).  The segments counted are
    ``touched[:ctr[C_NTOUCH]]``; the previous counts are cleared first."""
    for i in range(ctr[C_NTOUCH]):
        s = touched[i]
        act_all[s] = 0
        act_conn[s] = 0
    nt = 0
    blk_next = blki[0]
    for i in range(n_cells):
        c = cells[i]
        left = prei[2, c]
        b = prei[0, c]
        while left > 0:
            m = BLOCK if left > BLOCK else left
            base = b * BLOCK
            for j in range(m):
                e = blk_data[base + j]
                s = (e >> 1) // M
                if act_all[s] == 0:
                    touched[nt] = s
                    nt += 1
                act_all[s] += 1
                act_conn[s] += e & 1
            ctr[C_VISITS] += m
            left -= m
            b = blk_next[b]
    ctr[C_NTOUCH] = nt
    ctr[C_NPROP] += 1


@njit(**FLAGS)
def _better(act, cell, slot, best_act, best_cell, best_slot):
    """NuPIC's tie order for best segments of a column: more active synapses, then the
    higher cell, then the lower segment slot of that cell."""
    if act != best_act:
        return act > best_act
    if cell != best_cell:
        return cell > best_cell
    return slot < best_slot


@njit(**FLAGS)
def best_segments(threshold, cpc, ctr, segi, act_all, touched, col_seg, col_act, cols_hit):
    """Per column, the best segment (``_better``) among the touched segments with at least
    ``threshold`` active synapses: ``col_seg[col]`` (or -1), ``col_act[col]``.  Returns the
    number of columns set, listed in ``cols_hit``; the caller resets them."""
    nh = 0
    for i in range(ctr[C_NTOUCH]):
        s = touched[i]
        a = act_all[s]
        if a < threshold:
            continue
        cell = segi[s, SG_CELL]
        col = cell // cpc
        b = col_seg[col]
        if b < 0:
            cols_hit[nh] = col
            nh += 1
            col_seg[col] = s
            col_act[col] = a
        elif _better(a, cell, segi[s, SG_SLOT], col_act[col], segi[b, SG_CELL],
                     segi[b, SG_SLOT]):
            col_seg[col] = s
            col_act[col] = a
    return nh


@njit(**FLAGS)
def _learn_cells(lrn_row, cells_buf):
    """The cells of a learning state, ascending (one per column at most)."""
    n = 0
    for c in range(lrn_row.size):
        if lrn_row[c] >= 0:
            cells_buf[n] = lrn_row[c]
            n += 1
    return n


# ---------------------------------------------------------------------------------------------
# Segment updates
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def compute_update(cell, s, lrn_row, grow, ip, ctr, rng, segi, syn_src, updi, upd_src,
                   cells_buf, cand_buf):
    """Queue an update of segment ``s`` (-1: a new segment) on ``cell``: the segment's
    synapses from the learning cells ``lrn_row``, plus (``grow``) new synapses to randomly
    chosen learning cells not yet on the segment, up to ``newSynapseCount`` in all.
    Returns False (nothing queued) when the update would be empty."""
    M = ip[P_M]
    cpc = ip[P_CPC]
    u = ctr[C_NUPD]
    n = 0
    if s >= 0:
        for k in range(segi[s, SG_N]):
            src = syn_src[s * M + k]
            if lrn_row[src // cpc] == src:
                upd_src[u, n] = src
                n += 1
    if grow:
        want = ip[P_NEW] - n
        if want > 0:
            nl = _learn_cells(lrn_row, cells_buf)
            nc = 0
            for i in range(nl):
                c = cells_buf[i]
                dup = False
                if s >= 0:
                    for k in range(segi[s, SG_N]):
                        if syn_src[s * M + k] == c:
                            dup = True
                            break
                if not dup:
                    cand_buf[nc] = c
                    nc += 1
            if nc <= want:
                for i in range(nc):
                    upd_src[u, n] = cand_buf[i]
                    n += 1
            elif want == 1:                    # Cells4's chooseCellsToLearnFrom: one draw
                upd_src[u, n] = cand_buf[draw_below(rng, nc)]
                n += 1
            else:                              # ... or selection sampling in cell order
                taken = 0
                for i in range(nc):
                    if draw_below(rng, nc - i) < want - taken:
                        upd_src[u, n] = cand_buf[i]
                        n += 1
                        taken += 1
                        if taken == want:
                            break
    if n == 0:
        return False
    upd_src[u, :n].sort()                # Cells4 keeps an update's cells sorted
    updi[u, U_CELL] = cell
    updi[u, U_SEG] = s
    updi[u, U_TIME] = ctr[C_IT]
    updi[u, U_N] = n
    ctr[C_NUPD] = u + 1
    return True


@njit(**FLAGS)
def _stale_free_case(s, u, upd, ip, fp, segi, syn_src, syn_perm, updi, upd_src, mark):
    """True when the update of existing segment ``s`` both removes synapses by the decrement
    (permanence <= 0) and has to free synapses for its new ones: the one case in which
    nupic.core 0.4.10 (rule FREE_0410) frees by segment positions taken before the removals."""
    M = ip[P_M]
    n0 = segi[s, SG_N]
    dec = fp[F_DEC]
    r = 0
    on_seg = 0
    for k in range(n0):
        node = s * M + k
        if mark[syn_src[node]] == upd:
            on_seg += 1
        elif np.float32(syn_perm[node] - dec) <= 0:
            r += 1
    if r == 0:
        return False
    n_new = updi[u, U_N] - on_seg
    return n0 - r + n_new - ip[P_MAXSYN] > 0


@njit(**FLAGS)
def _adapt_0410(s, u, upd, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                bctr, updi, upd_src, mark):
    """Update ``u`` on existing segment ``s`` by nupic.core 0.4.10's adaptSegment (the
    version behind NAB's shipped numenta results) in the case :func:`_stale_free_case`.

    On the segment's synapses in presynaptic-cell order: -dec to those outside the update,
    the ones at <= 0 removed (the rest close up, the positions past the new end keep their
    old entries), +inc to those in the update; then the synapses to free are chosen by the
    positions the synapses had *before* the removals (the weakest of the "inactive"
    positions, then "active" positions at permanence + max), reading whatever each position
    holds now.  A chosen position inside the segment frees the synapse there; one past its
    end frees nothing, but the presynaptic cell read there loses its index entry (0.4.10
    erased the forward link of every cell it listed as removed): if that cell still has a
    synapse on the segment, the synapse stays as a *ghost* (in the segment, invisible to
    forward propagation).  The new synapses are added in full, so the segment can exceed
    maxSynapsesPerSegment (up to the pool's ``P_M`` slots; more new synapses are dropped and
    counted in ``C_NCLAMP``)."""
    M = ip[P_M]
    n0 = segi[s, SG_N]
    dec = fp[F_DEC]
    inc = fp[F_INC]
    pmax = fp[F_MAX]
    conn = fp[F_CONN]
    init = fp[F_INIT]
    src0 = np.empty(n0, np.int32)
    perm0 = np.empty(n0, np.float32)
    gh0 = np.empty(n0, np.bool_)
    for k in range(n0):
        node = s * M + k
        src0[k] = syn_src[node]
        perm0[k] = syn_perm[node]
        gh0[k] = syn_loc[node] < 0
    order = np.argsort(src0)
    src0 = src0[order]
    perm0 = perm0[order]
    gh0 = gh0[order]
    in_u = np.empty(n0, np.bool_)
    for i in range(n0):
        in_u[i] = mark[src0[i]] == upd
        if not in_u[i]:
            perm0[i] = np.float32(perm0[i] - dec)
    # memory of the synapse array: the survivors close up, the tail keeps its entries
    msrc = src0.copy()
    mperm = perm0.copy()
    mgh = gh0.copy()
    n1 = 0
    for i in range(n0):
        if not in_u[i] and perm0[i] <= 0:
            continue
        msrc[n1] = src0[i]
        mperm[n1] = perm0[i]
        mgh[n1] = gh0[i]
        n1 += 1
    for p in range(n1):
        if mark[msrc[p]] == upd:
            mperm[p] = min(np.float32(mperm[p] + inc), pmax)
    ctr[C_MARK] += 2
    present = ctr[C_MARK] - 1        # update cells already on the segment
    freed = ctr[C_MARK]              # cells listed as removed by the freeing
    for i in range(n0):
        if in_u[i]:
            mark[src0[i]] = present
    n_new = 0
    for i in range(updi[u, U_N]):
        if mark[upd_src[u, i]] == upd:
            n_new += 1
    to_free = n1 + n_new - ip[P_MAXSYN]
    # candidates by the positions of before the removals, stable by permanence
    cidx = np.empty(n0, np.int64)
    cperm = np.empty(n0, np.float32)
    nc = 0
    for i in range(n0):
        if not in_u[i]:
            cidx[nc] = i
            cperm[nc] = mperm[i]
            nc += 1
    if nc < to_free:
        for i in range(n0):
            if in_u[i]:
                cidx[nc] = i
                cperm[nc] = np.float32(mperm[i] + pmax)
                nc += 1
    for a in range(1, nc):                       # stable insertion sort
        ci = cidx[a]
        cp = cperm[a]
        b = a - 1
        while b >= 0 and cperm[b] > cp:
            cidx[b + 1] = cidx[b]
            cperm[b + 1] = cperm[b]
            b -= 1
        cidx[b + 1] = ci
        cperm[b + 1] = cp
    if to_free > nc:
        to_free = nc
    gone = np.zeros(n0, np.bool_)
    for t in range(to_free):
        d = cidx[t]
        gone[d] = True
        mark[msrc[d]] = freed
        if d >= n1:
            ctr[C_NSTALE] += 1
    # rebuild the segment: survivors not freed (ghosts where their cell was listed), then
    # the new synapses
    while segi[s, SG_N] > 0:
        _remove_synapse(s, segi[s, SG_N] - 1, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                        prei, bctr)
    for p in range(n1):
        if p < n0 and gone[p]:
            continue
        src = msrc[p]
        ghost = mgh[p] or mark[src] == freed
        _add_synapse(s, src, mperm[p], conn, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                     prei, bctr)
        if ghost:
            node = s * M + segi[s, SG_N] - 1
            _index_remove(node, src, syn_loc, blk_data, blki, prei, bctr)
            syn_loc[node] = -1
            segi[s, SG_GHOST] += 1
            ctr[C_NGHOST] += 1
    for i in range(updi[u, U_N]):
        src = upd_src[u, i]
        if mark[src] == upd:
            if segi[s, SG_N] < M:
                _add_synapse(s, src, init, conn, M, segi, syn_src, syn_perm, syn_loc, blk_data,
                             blki, prei, bctr)
            else:
                ctr[C_NCLAMP] += 1
            mark[src] = present


@njit(**FLAGS)
def adapt_segment(u, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                  bctr, seg_free, cell_slots, cell_nslots, updi, upd_src, mark, tmp_f, tmp_i):
    """Apply queued update ``u``: on an existing segment, +inc to its synapses from the
    update's cells, -dec to the others (removed at permanence <= 0), the oldest-weakest
    synapses freed when the new ones would exceed the segment's maximum, and new synapses
    at the initial permanence; or create the segment with the update's cells."""
    M = ip[P_M]
    it = ctr[C_IT]
    cell = updi[u, U_CELL]
    s = updi[u, U_SEG]
    nu = updi[u, U_N]
    init = fp[F_INIT]
    if s < 0:
        s = _new_segment(cell, it, ctr, segi, segdc, seg_free, cell_slots, cell_nslots)
        for i in range(nu):
            _add_synapse(s, upd_src[u, i], init, fp[F_CONN], M, segi, syn_src, syn_perm, syn_loc,
                         blk_data, blki, prei, bctr)
        return
    if segi[s, SG_CELL] != cell or segi[s, SG_N] == 0:
        return                                   # released since the update was queued
    segi[s, SG_LAST] = it
    segi[s, SG_POS] += 1
    duty_cycle(s, it, True, False, segi, segdc)
    ctr[C_MARK] += 2
    upd = ctr[C_MARK] - 1           # mark of a cell in the update
    present = ctr[C_MARK]           # ... that already has a synapse on the segment
    for i in range(nu):
        mark[upd_src[u, i]] = upd
    if ip[P_FREE] == FREE_0410 and _stale_free_case(s, u, upd, ip, fp, segi, syn_src, syn_perm,
                                                    updi, upd_src, mark):
        _adapt_0410(s, u, upd, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                    prei, bctr, updi, upd_src, mark)
        if segi[s, SG_N] == 0:
            _release_segment(s, M, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                             bctr, seg_free, cell_slots)
        return
    dec = fp[F_DEC]
    inc = fp[F_INC]
    pmax = fp[F_MAX]
    conn = fp[F_CONN]
    # -dec to the synapses from cells outside the update (removed at <= 0)
    k = 0
    while k < segi[s, SG_N]:
        node = s * M + k
        if mark[syn_src[node]] != upd:
            p = np.float32(syn_perm[node] - dec)
            if p <= 0:
                _remove_synapse(s, k, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                                bctr)
                continue
            if (p >= conn) != (syn_perm[node] >= conn):
                _set_flag(node, 1 if p >= conn else 0, syn_loc, blk_data)
            syn_perm[node] = p
        k += 1
    # +inc to the synapses from the update's cells
    for k in range(segi[s, SG_N]):
        node = s * M + k
        src = syn_src[node]
        if mark[src] == upd:
            p = min(np.float32(syn_perm[node] + inc), pmax)
            if (p >= conn) != (syn_perm[node] >= conn):
                _set_flag(node, 1 if p >= conn else 0, syn_loc, blk_data)
            syn_perm[node] = p
            mark[src] = present
    n_new = 0
    for i in range(nu):
        if mark[upd_src[u, i]] == upd:
            n_new += 1
    # if the new synapses would exceed the maximum, free the weakest synapses from cells
    # outside the update first (ties in presynaptic-cell order), then (permanence + max)
    # the update's own
    n = segi[s, SG_N]
    excess = n + n_new - ip[P_MAXSYN]
    if excess > 0:
        nin = 0
        for k in range(n):
            if mark[syn_src[s * M + k]] != present:
                nin += 1
        m = 0
        for k in range(n):
            node = s * M + k
            if mark[syn_src[node]] != present:
                tmp_f[m] = syn_perm[node]
                tmp_i[m] = syn_src[node]
                m += 1
            elif nin < excess:
                tmp_f[m] = syn_perm[node] + pmax
                tmp_i[m] = syn_src[node]
                m += 1
        for r in range(excess):                  # selection of the `excess` smallest
            b = r
            for j in range(r + 1, m):
                if tmp_f[j] < tmp_f[b] or (tmp_f[j] == tmp_f[b] and tmp_i[j] < tmp_i[b]):
                    b = j
            tf = tmp_f[r]
            tmp_f[r] = tmp_f[b]
            tmp_f[b] = tf
            ti = tmp_i[r]
            tmp_i[r] = tmp_i[b]
            tmp_i[b] = ti
            src = tmp_i[r]
            for k in range(segi[s, SG_N]):
                if syn_src[s * M + k] == src:
                    _remove_synapse(s, k, M, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                                    prei, bctr)
                    break
    for i in range(nu):
        src = upd_src[u, i]
        if mark[src] == upd:
            _add_synapse(s, src, init, fp[F_CONN], M, segi, syn_src, syn_perm, syn_loc, blk_data,
                         blki, prei, bctr)
            mark[src] = present
    if segi[s, SG_N] == 0:
        _release_segment(s, M, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr,
                         seg_free, cell_slots)


@njit(**FLAGS)
def _drop_update(u, ctr, updi, upd_src):
    """Remove queued update u, keeping the queue order."""
    n = ctr[C_NUPD]
    for v in range(u, n - 1):
        updi[v] = updi[v + 1]
        upd_src[v] = upd_src[v + 1]
    ctr[C_NUPD] = n - 1


@njit(**FLAGS)
def process_updates(col_on, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                    prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src, mark, tmp_f,
                    tmp_i):
    """Apply the queued updates whose cell's column is on (``col_on``), in queue order,
    and drop them; the others are dropped unapplied (no pooling), as are expired ones."""
    cpc = ip[P_CPC]
    n = ctr[C_NUPD]
    ctr[C_NUPD] = n             # adapt_segment never queues
    for u in range(n):
        if ctr[C_IT] - updi[u, U_TIME] > ip[P_VALID]:
            continue
        if col_on[updi[u, U_CELL] // cpc]:
            adapt_segment(u, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                          prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src, mark,
                          tmp_f, tmp_i)
    ctr[C_NUPD] = 0


@njit(**FLAGS)
def _free_lowest_dc(col, ip, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                    bctr, seg_free, cell_slots, cell_nslots, updi, upd_src):
    """Release the segment of lowest duty cycle among the non-start cells of ``col`` (ties to
    the first found: cell order, then the cell's segment order) with its queued updates;
    its cell, or -1 when the column holds no segment."""
    cpc = ip[P_CPC]
    base = col * cpc
    best_s = -1
    best_dc = 1.0
    it = ctr[C_IT]
    for i in range(1, cpc):
        cell = base + i
        for j in range(cell_nslots[cell]):
            s = cell_slots[cell, j]
            if s >= 0 and segi[s, SG_N] > 0:
                dc = duty_cycle(s, it, False, False, segi, segdc)
                if best_s < 0 or dc < best_dc:
                    best_s = s
                    best_dc = dc
    if best_s < 0:
        return -1
    cell = segi[best_s, SG_CELL]
    u = 0
    while u < ctr[C_NUPD]:
        if updi[u, U_SEG] == best_s and updi[u, U_CELL] == cell:
            _drop_update(u, ctr, updi, upd_src)
        else:
            u += 1
    _release_segment(best_s, ip[P_M], ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                     bctr, seg_free, cell_slots)
    return cell


@njit(**FLAGS)
def _fullest_column(ip, ctr, segi, counts):
    """The column holding the most live segments (ties to the lower column); ``counts`` is
    scratch of at least one entry per column."""
    ncols = ip[P_COLS]
    cpc = ip[P_CPC]
    for c in range(ncols):
        counts[c] = 0
    for s in range(ctr[C_HW]):
        cell = segi[s, SG_CELL]
        if cell >= 0:
            counts[cell // cpc] += 1
    best = 0
    for c in range(1, ncols):
        if counts[c] > counts[best]:
            best = c
    return best


@njit(**FLAGS)
def cell_for_new_segment(col, ip, ctr, rng, segi, segdc, syn_src, syn_perm, syn_loc, blk_data,
                         blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src,
                         cand_buf):
    """A cell of ``col`` to grow a new segment on: a random one of the non-start cells
    (1 .. cpc-1) with fewer than maxSegmentsPerCell segment slots; when all are full, the
    column's segment of lowest duty cycle is released and its cell returned (Cells4).  When
    the model holds ``P_MAXTOT`` live segments, the same release is made first, so the count
    never exceeds it: in this column, or, if it holds none, in the column holding the most."""
    cpc = ip[P_CPC]
    base = col * cpc
    if ip[P_MAXTOT] > 0 and ctr[C_HW] - ctr[C_NFREE] >= ip[P_MAXTOT]:
        cell = _free_lowest_dc(col, ip, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data,
                               blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi,
                               upd_src)
        if cell >= 0:
            return cell
        other = _fullest_column(ip, ctr, segi, cand_buf)
        _free_lowest_dc(other, ip, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                        prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src)
    nc = 0
    for i in range(1, cpc):
        if cell_nslots[base + i] < ip[P_MAXSEG]:
            cand_buf[nc] = base + i
            nc += 1
    if nc > 0:
        return cand_buf[draw_below(rng, nc)]
    cell = _free_lowest_dc(col, ip, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                           prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src)
    # every slot of every cell is a hole (no live segment): the first cell takes one
    return cell if cell >= 0 else base + 1


# ---------------------------------------------------------------------------------------------
# Learning state
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def _best_t1_with_ghosts(c, s_fwd, lrn_row, ip, segi, syn_src, syn_loc, act_all, cell_slots,
                         cell_nslots):
    """The best matching segment of column ``c`` for learnPhase1 when some of its segments
    hold ghost synapses: NuPIC counts this activity on the segments themselves, ghosts
    included (forward propagation, ``act_all``, misses them).  ``s_fwd``: the answer
    without ghosts, returned when the column has none."""
    cpc = ip[P_CPC]
    M = ip[P_M]
    base = c * cpc
    any_ghost = False
    for i in range(cpc):
        for j in range(cell_nslots[base + i]):
            sj = cell_slots[base + i, j]
            if sj >= 0 and segi[sj, SG_GHOST] > 0:
                any_ghost = True
    if not any_ghost:
        return s_fwd
    best = -1
    best_act = 0
    for i in range(cpc):
        cell = base + i
        for j in range(cell_nslots[cell]):
            sj = cell_slots[cell, j]
            if sj < 0 or segi[sj, SG_N] == 0:
                continue
            a = act_all[sj]
            if segi[sj, SG_GHOST] > 0:
                for k in range(segi[sj, SG_N]):
                    node = sj * M + k
                    if syn_loc[node] < 0:
                        src = syn_src[node]
                        if lrn_row[src // cpc] == src:
                            a += 1
            if a < ip[P_MIN]:
                continue
            if best < 0 or _better(a, cell, j, best_act, segi[best, SG_CELL],
                                   segi[best, SG_SLOT]):
                best = sj
                best_act = a
    return best


@njit(**FLAGS)
def learn_phase1(cols, read_only, ip, fp, ctr, rng, lrn, segi, segdc, syn_src, syn_perm, syn_loc,
                 blk_data, blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src,
                 mark, tmp_f, tmp_i, act_all, act_conn, touched, col_seg, col_act, cols_hit,
                 cells_buf, cand_buf):
    """Learning cells of the active ``cols`` from the learning prediction of t-1: the
    predicted cell where there is one; elsewhere (unless ``read_only``) the cell of the
    column's best segment with >= minThreshold synapses from the learning cells of t-1
    (reinforced now, growing synapses to them), else a new segment on
    :func:`cell_for_new_segment`'s cell.  Returns "in sequence": fewer than half
    (integer division) of the columns unpredicted."""
    cpc = ip[P_CPC]
    M = ip[P_M]
    lrn[L_ACT, :] = -1
    nh = 0
    if not read_only:
        nl = _learn_cells(lrn[L_ACT1], cells_buf)
        propagate(cells_buf, nl, fp[F_CONN], M, ctr, syn_perm, syn_loc, blk_data, blki, prei, bctr,
                  act_all, act_conn, touched)
        nh = best_segments(ip[P_MIN], cpc, ctr, segi, act_all, touched, col_seg, col_act,
                           cols_hit)
    n_unpred = 0
    for c in cols:
        p = lrn[L_PRED1, c]
        if p >= 0:
            lrn[L_ACT, c] = p
            continue
        n_unpred += 1
        if read_only:
            continue
        s = col_seg[c]
        if ctr[C_NGHOST] > 0:
            s = _best_t1_with_ghosts(c, s, lrn[L_ACT1], ip, segi, syn_src, syn_loc, act_all,
                                     cell_slots, cell_nslots)
        if s >= 0 and segi[s, SG_CELL] >= 0:
            cell = segi[s, SG_CELL]
            lrn[L_ACT, c] = cell
            ok = compute_update(cell, s, lrn[L_ACT1], True, ip, ctr, rng, segi, syn_src,
                                updi, upd_src, cells_buf, cand_buf)
            segi[s, SG_TOT] += 1
        else:
            cell = cell_for_new_segment(c, ip, ctr, rng, segi, segdc, syn_src, syn_perm, syn_loc,
                                        blk_data, blki, prei, bctr, seg_free, cell_slots,
                                        cell_nslots, updi, upd_src, cand_buf)
            lrn[L_ACT, c] = cell
            ok = compute_update(cell, -1, lrn[L_ACT1], True, ip, ctr, rng, segi, syn_src,
                                updi, upd_src, cells_buf, cand_buf)
        if ok:
            u = ctr[C_NUPD] - 1
            adapt_segment(u, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                          prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src, mark,
                          tmp_f, tmp_i)
            ctr[C_NUPD] = u
    for i in range(nh):
        col_seg[cols_hit[i]] = -1
    return n_unpred < cols.size // 2


@njit(**FLAGS)
def learn_phase2(read_only, ip, fp, ctr, rng, lrn, segi, syn_src, syn_perm, syn_loc, blk_data,
                 blki, prei, bctr, updi, upd_src, act_all, act_conn, touched, col_seg, col_act,
                 cols_hit, cells_buf, cand_buf):
    """Learning prediction for t+1: in each column the cell of the best segment with
    >= activationThreshold synapses (any permanence) from the learning cells; unless
    ``read_only`` that segment's update (growing synapses to the learning cells) is queued,
    to be applied if its column turns on next."""
    cpc = ip[P_CPC]
    lrn[L_PRED, :] = -1
    nl = _learn_cells(lrn[L_ACT], cells_buf)
    propagate(cells_buf, nl, fp[F_CONN], ip[P_M], ctr, syn_perm, syn_loc, blk_data, blki, prei,
              bctr, act_all, act_conn, touched)
    nh = best_segments(ip[P_ACT], cpc, ctr, segi, act_all, touched, col_seg, col_act,
                       cols_hit)
    # columns in ascending order, as NuPIC queues them
    hits = np.sort(cols_hit[:nh])
    for i in range(nh):
        c = hits[i]
        s = col_seg[c]
        cell = segi[s, SG_CELL]
        lrn[L_PRED, c] = cell
        if not read_only:
            compute_update(cell, s, lrn[L_ACT], True, ip, ctr, rng, segi, syn_src, updi,
                           upd_src, cells_buf, cand_buf)
            segi[s, SG_TOT] += 1
    for i in range(nh):
        col_seg[cols_hit[i]] = -1


@njit(**FLAGS)
def learn_backtrack_from(start, read_only, hist, hist_n, nh, ip, fp, ctr, rng, lrn, col_on, segi,
                         segdc, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr, seg_free,
                         cell_slots, cell_nslots, updi, upd_src, mark, tmp_f, tmp_i, act_all,
                         act_conn, touched, col_seg, col_act, cols_hit, cells_buf, cand_buf):
    """Replay the learning history ``hist[start:nh]`` from start cells (cell 0 of each
    column) at ``start``; True if it stays in sequence up to the present (the last entry).
    With ``read_only`` nothing is learned; otherwise the queued updates are applied as the
    replayed inputs arrive and missing learning cells get segments."""
    if not read_only:
        ctr[C_NUPD] = 0
    cpc = ip[P_CPC]
    in_seq = True
    for off in range(start, nh):
        lrn[L_ACT1, :] = lrn[L_ACT]
        lrn[L_PRED1, :] = lrn[L_PRED]
        cols = hist[off, :hist_n[off]]
        if not read_only:
            col_on[:] = False
            for c in cols:
                col_on[c] = True
            process_updates(col_on, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc,
                            blk_data, blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi,
                            upd_src, mark, tmp_f, tmp_i)
        if off == start:
            lrn[L_ACT, :] = -1
            for c in cols:
                lrn[L_ACT, c] = c * cpc
            in_seq = True
        else:
            in_seq = learn_phase1(cols, read_only, ip, fp, ctr, rng, lrn, segi, segdc,
                                  syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr, seg_free,
                                  cell_slots, cell_nslots, updi, upd_src, mark, tmp_f, tmp_i,
                                  act_all, act_conn, touched, col_seg, col_act, cols_hit,
                                  cells_buf, cand_buf)
        if not in_seq or off == nh - 1:
            break
        learn_phase2(read_only, ip, fp, ctr, rng, lrn, segi, syn_src, syn_perm, syn_loc, blk_data,
                     blki, prei, bctr, updi, upd_src, act_all, act_conn, touched, col_seg, col_act,
                     cols_hit, cells_buf, cand_buf)
    return in_seq


@njit(**FLAGS)
def _pop_front(hist, hist_n, nh, k):
    """Drop the first k entries of a history; returns the new length."""
    for i in range(k, nh):
        hist[i - k] = hist[i]
        hist_n[i - k] = hist_n[i]
    return nh - k


@njit(**FLAGS)
def learn_backtrack(hist, hist_n, ip, fp, ctr, rng, lrn, col_on, segi, segdc, syn_src, syn_perm,
                    syn_loc, blk_data, blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi,
                    upd_src, mark, tmp_f, tmp_i, act_all, act_conn, touched, col_seg, col_act,
                    cols_hit, cells_buf, cand_buf):
    """Find the farthest earlier input from whose start cells the history replays in
    sequence up to the present, relearn along that path, and drop the history up to it.
    Returns the number of steps backtracked (0: no such start; the history is cleared)."""
    nh = ctr[C_NLRNH]
    n_prev = nh - 1
    if n_prev <= 0:
        return 0
    start = -1
    for st in range(n_prev):
        if learn_backtrack_from(st, True, hist, hist_n, nh, ip, fp, ctr, rng, lrn, col_on, segi,
                                segdc, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr,
                                seg_free, cell_slots, cell_nslots, updi, upd_src, mark, tmp_f,
                                tmp_i, act_all, act_conn, touched, col_seg, col_act, cols_hit,
                                cells_buf, cand_buf):
            start = st
            break
    if start < 0:
        ctr[C_NLRNH] = 0
        return 0
    learn_backtrack_from(start, False, hist, hist_n, nh, ip, fp, ctr, rng, lrn, col_on, segi,
                         segdc, syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr, seg_free,
                         cell_slots, cell_nslots, updi, upd_src, mark, tmp_f, tmp_i, act_all,
                         act_conn, touched, col_seg, col_act, cols_hit, cells_buf, cand_buf)
    ctr[C_NLRNH] = _pop_front(hist, hist_n, nh, start + 1)
    ctr[C_NLBT] += 1
    return n_prev - start


# ---------------------------------------------------------------------------------------------
# Inference state
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def infer_phase1(cols, use_start, cpc, ctr, inf_act, inf_pred1):
    """Inference active cells: the start cell of each active column (``use_start``), else
    its predicted cells, or all its cells when none was predicted.  Returns "in sequence":
    at least half the columns were predicted (always True with start cells)."""
    n = 0
    n_pred_cols = 0
    for c in cols:
        base = c * cpc
        if use_start:
            inf_act[n] = base
            n += 1
            continue
        k = 0
        for i in range(cpc):
            if inf_pred1[base + i]:
                inf_act[n] = base + i
                n += 1
                k += 1
        if k > 0:
            n_pred_cols += 1
        else:
            for i in range(cpc):
                inf_act[n] = base + i
                n += 1
    ctr[C_NIACT] = n
    return use_start or n_pred_cols >= 0.5 * cols.size


@njit(**FLAGS)
def infer_phase2(avg_density, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki, prei,
                 bctr, inf_act, inf_pred, pred_list, conf, conf_list, act_all, act_conn, touched):
    """Inference prediction from the inference active cells: a cell is predicted when one
    of its segments has >= activationThreshold active *connected* synapses; a column is
    confident (non-zero column confidence) when one of its segments has
    >= activationThreshold active synapses of any permanence.  Returns "in sequence": at
    least half the average input density of columns predicted."""
    cpc = ip[P_CPC]
    thr = ip[P_ACT]
    for i in range(ctr[C_NPRED]):
        inf_pred[pred_list[i]] = False
    for i in range(conf_list[0]):
        conf[conf_list[1 + i]] = False
    propagate(inf_act, ctr[C_NIACT], fp[F_CONN], ip[P_M], ctr, syn_perm, syn_loc, blk_data, blki,
              prei, bctr, act_all, act_conn, touched)
    n_pred = 0
    n_conf = 0
    n_pred_cols = 0
    for i in range(ctr[C_NTOUCH]):
        s = touched[i]
        if act_all[s] < thr:
            continue
        cell = segi[s, SG_CELL]
        col = cell // cpc
        if not conf[col]:
            conf[col] = True
            conf_list[1 + n_conf] = col
            n_conf += 1
        n_conn = act_conn[s]
        if n_conn < thr and segi[s, SG_GHOST] > 0:
            # NuPIC tests the prediction on the segment itself: its ghosts count too
            M = ip[P_M]
            conn = fp[F_CONN]
            for k in range(segi[s, SG_N]):
                node = s * M + k
                if syn_loc[node] < 0 and syn_perm[node] >= conn:
                    src = syn_src[node]
                    for q in range(ctr[C_NIACT]):
                        if inf_act[q] == src:
                            n_conn += 1
                            break
        if n_conn >= thr and not inf_pred[cell]:
            inf_pred[cell] = True
            pred_list[n_pred] = cell
            n_pred += 1
    ctr[C_NPRED] = n_pred
    conf_list[0] = n_conf
    # predicted columns
    if n_pred > 0:
        cols_p = np.empty(n_pred, np.int64)
        for i in range(n_pred):
            cols_p[i] = pred_list[i] // cpc
        cols_p.sort()
        n_pred_cols = 1
        for i in range(1, n_pred):
            if cols_p[i] != cols_p[i - 1]:
                n_pred_cols += 1
    return n_pred_cols >= 0.5 * avg_density


@njit(**FLAGS)
def _copy_pred(src_mask, src_list, n_src, dst_mask, dst_list, n_dst):
    for i in range(n_dst):
        dst_mask[dst_list[i]] = False
    for i in range(n_src):
        c = src_list[i]
        dst_mask[c] = True
        dst_list[i] = c
    return n_src


@njit(**FLAGS)
def infer_backtrack(avg_density, hist, hist_n, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc,
                    blk_data, blki, prei, bctr, inf_act, inf_pred, pred_list, inf_pred1,
                    pred1_list, conf, conf_list, act_all, act_conn, touched, bak_act, bak_pred1,
                    bak_pred1_list):
    """Replay the inference history from start cells at the farthest input first; the
    first start that stays in sequence to the present gives the inference state, and the
    history drops every input up to it.  If none does, the active cells of entry stay and
    the whole history is dropped.  The predicted cells of t-1 are restored at the end."""
    nh = ctr[C_NINFH]
    if nh == 0:
        return
    cpc = ip[P_CPC]
    n_act0 = ctr[C_NIACT]
    bak_act[:n_act0] = inf_act[:n_act0]
    n_bp = _copy_pred(inf_pred1, pred1_list, ctr[C_NPRED1], bak_pred1, bak_pred1_list, 0)
    cand = -1
    for st in range(nh):
        in_seq = False
        for off in range(st, nh):
            ctr[C_NPRED1] = _copy_pred(inf_pred, pred_list, ctr[C_NPRED], inf_pred1,
                                       pred1_list, ctr[C_NPRED1])
            in_seq = infer_phase1(hist[off, :hist_n[off]], off == st, cpc, ctr, inf_act,
                                  inf_pred1)
            if not in_seq:
                break
            in_seq = infer_phase2(avg_density, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc,
                                  blk_data, blki, prei, bctr, inf_act, inf_pred, pred_list,
                                  conf, conf_list, act_all, act_conn, touched)
            if not in_seq:
                break
        if in_seq:
            cand = st
            break
    if cand < 0:
        inf_act[:n_act0] = bak_act[:n_act0]
        ctr[C_NIACT] = n_act0
        infer_phase2(avg_density, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                     prei, bctr, inf_act, inf_pred, pred_list, conf, conf_list, act_all,
                     act_conn, touched)
        ctr[C_NINFH] = 0
    else:
        ctr[C_NINFH] = _pop_front(hist, hist_n, nh, cand + 1)
        ctr[C_NBT] += 1
    ctr[C_NPRED1] = _copy_pred(bak_pred1, bak_pred1_list, n_bp, inf_pred1, pred1_list,
                               ctr[C_NPRED1])
    for i in range(n_bp):
        bak_pred1[bak_pred1_list[i]] = False


# ---------------------------------------------------------------------------------------------
# One step
# ---------------------------------------------------------------------------------------------
@njit(**FLAGS)
def _push_hist(hist, hist_n, nh, limit, cols):
    if nh > limit:
        nh = _pop_front(hist, hist_n, nh, 1)
    hist[nh, :cols.size] = cols
    hist_n[nh] = cols.size
    return nh + 1


@njit(**FLAGS)
def bt_compute(cols, learn, ip, fp, ctr, dens, rng, lrn, col_on, segi, segdc, syn_src, syn_perm,
               syn_loc, blk_data, blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi,
               upd_src, mark, tmp_f, tmp_i, act_all, act_conn, touched, col_seg, col_act, cols_hit,
               cells_buf, cand_buf, inf_act, inf_pred, pred_list, inf_pred1, pred1_list, conf,
               conf_list, bak_act, bak_pred1, bak_pred1_list, inf_hist, inf_hist_n, lrn_hist,
               lrn_hist_n):
    """One step of the backtracking TM on the sorted active columns ``cols``: inference
    (with inference backtracking), then, with ``learn``, learning (with learning
    backtracking and the pamLength grace period)."""
    cpc = ip[P_CPC]
    if learn:
        ctr[C_IT] += 1
        it = ctr[C_IT]
        for t in range(DC_TIERS.size):
            if it == DC_TIERS[t]:
                for s in range(ctr[C_HW]):
                    if segi[s, SG_CELL] >= 0:
                        duty_cycle(s, it, False, False, segi, segdc)
    if dens[0] == 0.0:
        dens[0] = cols.size
    else:
        dens[0] = 0.99 * dens[0] + 0.01 * cols.size
    avg = dens[0]
    # ---- inference
    ctr[C_NPRED1] = _copy_pred(inf_pred, pred_list, ctr[C_NPRED], inf_pred1, pred1_list,
                               ctr[C_NPRED1])
    ctr[C_NINFH] = _push_hist(inf_hist, inf_hist_n, ctr[C_NINFH], ip[P_INFBT], cols)
    in_seq = infer_phase1(cols, False, cpc, ctr, inf_act, inf_pred1)
    if in_seq:
        in_seq = infer_phase2(avg, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                              prei, bctr, inf_act, inf_pred, pred_list, conf, conf_list, act_all,
                              act_conn, touched)
    if not in_seq:
        infer_backtrack(avg, inf_hist, inf_hist_n, ip, fp, ctr, segi, syn_src, syn_perm, syn_loc,
                        blk_data, blki, prei, bctr, inf_act, inf_pred, pred_list, inf_pred1,
                        pred1_list, conf, conf_list, act_all, act_conn, touched, bak_act,
                        bak_pred1, bak_pred1_list)
    if not learn:
        return
    # ---- learning
    lrn[L_ACT1, :] = lrn[L_ACT]
    lrn[L_PRED1, :] = lrn[L_PRED]
    ctr[C_NLRNH] = _push_hist(lrn_hist, lrn_hist_n, ctr[C_NLRNH], ip[P_LRNBT], cols)
    col_on[:] = False
    for c in cols:
        col_on[c] = True
    process_updates(col_on, ip, fp, ctr, segi, segdc, syn_src, syn_perm, syn_loc, blk_data, blki,
                    prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src, mark, tmp_f,
                    tmp_i)
    if ctr[C_PAM] > 0:
        ctr[C_PAM] -= 1
    ctr[C_SEQLEN] += 1
    if learn_phase1(cols, False, ip, fp, ctr, rng, lrn, segi, segdc, syn_src, syn_perm, syn_loc,
                    blk_data, blki, prei, bctr, seg_free, cell_slots, cell_nslots, updi, upd_src,
                    mark, tmp_f, tmp_i, act_all, act_conn, touched, col_seg, col_act,
                    cols_hit, cells_buf, cand_buf):
        ctr[C_PAM] = ip[P_PAM]
    if ctr[C_PAM] == 0 or (ip[P_MAXSEQ] != 0 and ctr[C_SEQLEN] >= ip[P_MAXSEQ]):
        back = learn_backtrack(lrn_hist, lrn_hist_n, ip, fp, ctr, rng, lrn, col_on, segi, segdc,
                               syn_src, syn_perm, syn_loc, blk_data, blki, prei, bctr, seg_free,
                               cell_slots, cell_nslots, updi, upd_src, mark, tmp_f, tmp_i, act_all,
                               act_conn, touched, col_seg, col_act, cols_hit, cells_buf, cand_buf)
        if back == 0:
            lrn[L_ACT, :] = -1
            for c in cols:
                lrn[L_ACT, c] = c * cpc
            ctr[C_NLRNH] = 0
        ctr[C_PAM] = ip[P_PAM]
        ctr[C_SEQLEN] = back
        ctr[C_NUPD] = 0
    learn_phase2(False, ip, fp, ctr, rng, lrn, segi, syn_src, syn_perm, syn_loc, blk_data, blki,
                 prei, bctr, updi, upd_src, act_all, act_conn, touched, col_seg, col_act, cols_hit,
                 cells_buf, cand_buf)
