#!/usr/bin/python3
"""A/B timing of two builds of optivol in one run, taking turns (issue 12's
"no slower than the commit before" check):

  python3 bench/ab.py BASE_BUILD NEW_BUILD

Each round runs the Google Benchmark cases (medians of 3 repetitions) and CLI renders
(ch2better unshaded and shaded, disk_out_ref) (medians of --repeat 5) on the base build, then
on the new one; the ratio base-time / new-time is taken per round, and its
median over the three rounds is reported. Build BASE_BUILD from a git worktree
of the earlier commit (`cmake --preset release`, targets optivol and
optivol_bench), with its data/cache linked to this checkout's.
"""
import json
import os
import statistics
import subprocess
import sys

base, new = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
os.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
def gbench(build, filt):
    out = subprocess.run([build + '/bench/optivol_bench', '--benchmark_filter=' + filt, '--benchmark_repetitions=3',
                          '--benchmark_report_aggregates_only=true', '--benchmark_format=json'],
                         capture_output=True, text=True, check=True).stdout
    res = {}
    for b in json.loads(out)['benchmarks']:
        if b.get('aggregate_name') == 'median': res[b['run_name']] = b['real_time']
    return res
def cli(build, args):
    out = subprocess.run([build + '/apps/optivol/optivol', 'render', *args, '--repeat', '5', '--stats', '--quiet', '-o', '/tmp/ab.pfm'],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])['seconds']
filt = 'BM_MeshBlobs65/linear/|BM_Blobs128/exact/|BM_Mri/ch2better_post'
cases = {'ch2better unshaded 512^2': ['scenes/mri-ch2better.json'],
         'disk_out_ref 512^2': ['scenes/disk_out_ref.json'],
         'ch2better blinn-phong 512^2': ['scenes/mri-ch2better.json', '--shading', 'blinn-phong'],
         'ch2better hg 512^2': ['scenes/mri-ch2better.json', '--shading', 'hg']}
ratios = {}
for r in range(3):
    for which in (0, 1):
        b = base if which == 0 else new
        g = gbench(b, filt)
        for k, v in g.items(): ratios.setdefault(k, [[], []])[which].append(v)
        for k, a in cases.items(): ratios.setdefault(k, [[], []])[which].append(cli(b, a))
    print('round', r, flush=True)
print('| case | before (median) | after (median) | speed after / before, median of rounds |')
print('|---|---|---|---|')
for k, (a, b) in ratios.items():
    rr = [x / y for x, y in zip(a, b)]
    unit = 'ms' if k.startswith('BM') else 's'
    print('| %s | %.4g %s | %.4g %s | %.3f (%s) |' % (k, statistics.median(a), unit, statistics.median(b), unit,
          statistics.median(rr), ' '.join('%.3f' % x for x in rr)))
