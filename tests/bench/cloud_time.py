#!/usr/bin/env python3
# cloud_time.py ROUNDS label=cmd ...: interleaved runs of `CMD cloud -o DIR --force --quiet` (48 default frames);
# wall and user+sys CPU seconds, medians.
# Each label=command is run in turn, ROUNDS times (interleaved, so that a slower spell of the
# machine hits every command alike); VAR=value words before the command set its environment.
import os, sys, time, subprocess, statistics, resource, shlex
rounds = int(sys.argv[1]); specs = [a.split('=', 1) for a in sys.argv[2:]]
res = {k: ([], []) for k, _ in specs}
for r in range(rounds):
    for label, cmd in specs:
        env = dict(os.environ)
        parts = shlex.split(cmd)
        while parts and '=' in parts[0] and not parts[0].startswith('/'):
            k, v = parts.pop(0).split('=', 1); env[k] = v
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(parts + ['cloud', '-o', os.path.join(os.environ.get('TMPDIR', '/tmp'), 'cloud_time_' + label), '--force', '--quiet'], env=env, check=True)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        res[label][0].append(wall); res[label][1].append(cpu)
for label, (w, c) in res.items():
    print(f"{label:8s} wall median {statistics.median(w):.3f} s (min {min(w):.3f})  cpu median {statistics.median(c):.3f} s (min {min(c):.3f})  n={len(w)}")
