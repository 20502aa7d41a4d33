"""``bag_info``: what a rosbag2 MCAP bag holds; ``--recover OUT`` writes a repaired copy.

    bag_info BAG                     duration, start / end, per topic: type, count, frequency
    bag_info BAG --json              the same as JSON (stable keys, see bags.bag_summary)
    bag_info BAG --recover OUT       salvage a killed / truncated bag into a clean bag OUT

Every chunk's CRC is checked.  A bag whose recorder was killed is reported as not closed
cleanly, with how many messages are readable up to the last complete chunk; a damaged chunk
(CRC mismatch, undecodable compression) is named, and ``--recover`` copies the sound chunks
and says how many it dropped.  Exit codes: 0 a readable bag (killed recordings included) or a
recovery that salvaged messages; 1 a bag with damaged chunks, or a recovery that salvaged
nothing; 2 not a bag (a missing path, a file that is not MCAP), or a recovery onto its own
bag; the rest as every executable (:mod:`sensorimotor_common.cli`: 130 Ctrl-C, 141 a closed
pipe).
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from sensorimotor_common.bags import BagError, bag_summary, RecoveryStats, salvage
from sensorimotor_common.cli import entry_point, EXIT_FAILED, EXIT_OK, EXIT_USAGE


def _stamp(ns: int) -> str:
    sec, frac = divmod(int(ns), 1_000_000_000)
    return (time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(sec))
            + f'.{frac:09d} UTC ({sec}.{frac:09d})')


def format_summary(s: dict) -> str:
    """The human-readable report of :func:`bag_summary`'s dict, like ``ros2 bag info``."""
    lines = [
        f"Files:             {', '.join(s['files'])}",
        f"Bag size:          {s['size_bytes'] / 1e6:.3f} MB",
        'Storage id:        mcap'
        + (f" (chunk compression: {', '.join(s['compression'])})" if s['compression'] else ''),
        f"Closed cleanly:    {'yes' if s['clean'] else 'NO (recorder killed or file cut)'}",
        f"Duration:          {s['duration_s']:.3f} s",
        f"Start:             {_stamp(s['start_ns'])}",
        f"End:               {_stamp(s['end_ns'])}",
        f"Messages:          {s['message_count']}",
    ]
    if not s['clean']:
        lines.append(f"Salvageable:       {s['salvageable']} messages"
                     + (f" (file cut: {s['truncation'][0]})" if s['truncation'] else ''))
    damaged = s.get('damaged_chunks') or []
    if damaged or s.get('dropped'):
        lines.append(f"Damaged chunks:    {len(damaged)} ({s.get('dropped', 0)} messages "
                     'unreadable; --recover copies the sound chunks)')
        for d in damaged:
            held = '?' if d['messages'] is None else d['messages']
            lines.append(f"  chunk {d['chunk']} of {d['file']} (ends at byte {d['offset']}, "
                         f"log time {d['start_ns']}..{d['end_ns']} ns, {held} messages): "
                         f"{d['reason']}")
    names = list(s['topics'])
    width = max([len(n) for n in names] + [5])
    lines.append(f"Topic information: {len(names)} topics")
    for name in names:
        t = s['topics'][name]
        rel = ','.join(sorted({q.get('reliability', '?') for q in t['offered_qos_profiles']}))
        lines.append(f"  {name:<{width}}  {t['type']:<32} {t['count']:>8} msgs "
                     f"{t['frequency_hz']:>9.2f} Hz  {rel}")
    return '\n'.join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='bag_info', description='Describe a rosbag2 MCAP bag.')
    p.add_argument('bag', help='bag directory (or .mcap file)')
    p.add_argument('--json', action='store_true', help='print the summary as JSON')
    p.add_argument('--recover', metavar='OUT', default=None,
                   help='write the readable messages into a new, clean bag OUT')
    p.add_argument('--overwrite', action='store_true', help='with --recover, replace OUT')
    return p


@entry_point('bag_info')
def main(args=None):
    argv = sys.argv[1:] if args is None else list(args)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    opts = build_parser().parse_args(argv)
    try:
        if opts.recover:
            stats = RecoveryStats()
            n = salvage(opts.bag, opts.recover, overwrite=opts.overwrite, stats=stats)
            for note in stats.notes:
                print(f'bag_info: warning: {note}', file=sys.stderr)
            text = (f'bag_info: salvaged {n} messages from {opts.bag} into {opts.recover}'
                    if n else f'bag_info: no readable message in {opts.bag}; nothing written')
            extra = [t for t in (stats.describe_damage(),
                                 f'file cut: {stats.errors[0]}' if stats.errors else '') if t]
            print(text + ('; ' + '; '.join(extra) if extra else ''))
            return EXIT_OK if n > 0 else EXIT_FAILED
        summary = bag_summary(opts.bag, recover=True)
    except (BagError, ValueError) as exc:
        print(f'bag_info: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    for note in summary.get('notes', []):
        print(f'bag_info: warning: {note}', file=sys.stderr)
    if opts.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        print(format_summary(summary))
    return EXIT_OK if summary['sound'] else EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
